"""One synthetic sample: the scene, the hand moving along J, the negative scene, the labels."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from predictor.errors import DatasetError
from predictor.metrics import gaussian_blur
from predictor.synthetic.canvas import Canvas, jitter, shade
from predictor.synthetic.objects import BUILDERS, SPANS, Built
from predictor.synthetic.trajectories import POINTS, smooth_noise
from predictor.vocabulary import MOTIONS, OBJECTS, TABLE_I

__all__ = ["SyntheticSample", "generate_sample", "motion_objects"]


def _table_pairs() -> dict[tuple[str, str], str]:
    return {(spec.name, obj): spec.action for spec in TABLE_I for obj in spec.objects}


_PAIRS = _table_pairs()


def motion_objects() -> dict[str, tuple[str, ...]]:
    """The objects each Table I motion is drawn with: ``{motion: (object, ...)}``."""
    return {spec.name: tuple(spec.objects) for spec in TABLE_I}


@dataclass(frozen=True)
class SyntheticSample:
    """One generated sample, in memory.

    Attributes:
        action, object, motion: Table I names.
        trajectory: (31, 3) [m], interaction frame, J[0] = 0.
        clip: (T, H, W, 3) uint8, the scene with the hand moving along J.
        positive: (H, W, 3) uint8, the scene without the hand.
        negative: (H, W, 3) uint8, a scene of ``negative_object``.
        negative_object: Another category than ``object``.
        heatmap: (H, W) float32 in [0, 1], the region part's mask blurred (peak 1).
        fixations: (K, 2) int64 (row, col) pixels of the part.
        region_pixel: (row, col) [px] where the hand starts (projection of the start point).
        params: What was drawn (sizes [m], sides, angles [rad], targets [m]).
    """

    action: str
    object: str
    motion: str
    trajectory: np.ndarray
    clip: np.ndarray
    positive: np.ndarray
    negative: np.ndarray
    negative_object: str
    heatmap: np.ndarray
    fixations: np.ndarray
    region_pixel: tuple[float, float]
    params: dict[str, Any]


def _render(
    obj: str, motion: str, rng: np.random.Generator, hw: tuple[int, int], with_path: bool
) -> tuple[Canvas, Built]:
    """Draw ``obj`` for ``motion``. With ``with_path`` the scene is drawn twice from the same
    generator state: once to learn the hand's path, then placed so that the path stays in view
    (the draws, hence the geometry and the trajectory, are identical)."""
    builder = BUILDERS[obj]
    extra = None
    if with_path:
        state = rng.bit_generator.state
        dry = Canvas(hw[0], hw[1], SPANS[obj])
        built = builder(dry, rng, motion)
        extra = built.anchor[None, :] + built.traj
        rng.bit_generator.state = state
    cv = Canvas(hw[0], hw[1], SPANS[obj])
    cv.extra = extra
    return cv, builder(cv, rng, motion)


def _hand_frames(
    scene: Image.Image,
    cv: Canvas,
    span: float,
    built: Built,
    traj: np.ndarray,
    frames: int,
    skin: tuple[int, ...],
) -> np.ndarray:
    pts = built.anchor[None, :] + traj
    uv = cv.uv(pts)
    base_r = 0.055 * cv.h
    out = np.empty((frames, cv.h, cv.w, 3), dtype=np.uint8)
    idx = np.linspace(0, POINTS - 1, frames).round().astype(int)
    dark = shade(skin, 0.7)
    for t, i in enumerate(idx):
        im = scene.copy()
        d = ImageDraw.Draw(im)
        u, v = uv[i]
        scale = float(np.clip(1.0 - 0.8 * traj[i, 0] / span, 0.6, 1.6))
        r = base_r * scale
        arm_w = max(1, round(1.1 * r))
        d.line([(u + 0.4 * r, v + 0.6 * r), (u + 1.4 * r, cv.h + 2 * r)], fill=dark, width=arm_w)
        d.ellipse([u - r, v - 0.85 * r, u + r, v + 0.85 * r], fill=skin, outline=dark)
        out[t] = np.asarray(im)
    return out


def _choose(
    rng: np.random.Generator,
    pairs: dict[str, tuple[str, ...]],
    motion: str | None,
    obj: str | None,
    motions: Sequence[str] | None,
) -> tuple[str, str]:
    """The motion and object given, checked against Table I, or drawn (motion first)."""
    pool = list(MOTIONS if motions is None else motions)
    for m in pool:
        if m not in pairs:
            raise DatasetError(f"motion {m!r} is not a Table I motion; choose from {list(MOTIONS)}")
    if motion is None:
        motion = pool[int(rng.integers(len(pool)))]
    elif motion not in pairs:
        raise DatasetError(
            f"motion {motion!r} is not a Table I motion; choose from {list(MOTIONS)}"
        )
    if obj is None:
        obj = pairs[motion][int(rng.integers(len(pairs[motion])))]
    elif obj not in pairs[motion]:
        raise DatasetError(
            f"object {obj!r} is not listed for motion {motion!r} in Table I; use one of "
            f"{list(pairs[motion])}"
        )
    return motion, obj


def _region(
    rng: np.random.Generator, cv: Canvas, built: Built, fixations: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The region heatmap (the part's mask blurred, peak 1), K fixation pixels of the part and
    the start point's pixel (u, v)."""
    h, w = cv.h, cv.w
    mask = cv.part_mask(built.part)
    start_uv = cv.uv(built.anchor)[0]
    if not mask.any():  # a part too small for this resolution: mark its pixel
        rr = int(np.clip(round(start_uv[1]), 0, h - 1))
        cc = int(np.clip(round(start_uv[0]), 0, w - 1))
        mask[rr, cc] = True
    heat = gaussian_blur(mask.astype(np.float64), 0.02 * min(h, w))
    heat = (heat / heat.max()).astype(np.float32)
    rows, cols = np.nonzero(mask)
    k = min(fixations, rows.size)
    # a child generator, so that the draws after this do not depend on the part's pixel count
    pick = np.random.default_rng(rng.integers(2**63)).choice(rows.size, size=k, replace=False)
    fix = np.stack([rows[pick], cols[pick]], 1).astype(np.int64)
    return heat, fix, start_uv


def generate_sample(
    rng: np.random.Generator,
    *,
    motion: str | None = None,
    obj: str | None = None,
    image_size: tuple[int, int] = (112, 112),
    frames: int = 16,
    noise: float = 0.002,
    fixations: int = 12,
    motions: Sequence[str] | None = None,
) -> SyntheticSample:
    """Draw one sample with ``rng``.

    Args:
        rng: The only source of randomness.
        motion: Table I motion; ``None`` draws one uniformly from ``motions`` (default: all 26).
        obj: Object category, one of Table I's objects for that motion; ``None`` draws one.
        image_size: (height, width) [px].
        frames: T, frames of the clip.
        noise: Scale [m] of the smooth, invisible perturbation added to J.
        fixations: Number K of region pixels sampled as fixations (fewer if the part is
            smaller).
    """
    pairs = motion_objects()
    motion, obj = _choose(rng, pairs, motion, obj, motions)
    h, w = (int(v) for v in image_size)
    if h < 8 or w < 8 or frames < 1:
        raise DatasetError(
            f"image_size must be at least (8, 8) and frames >= 1, got {image_size}, {frames}"
        )
    action = _PAIRS[(motion, obj)]
    cv, built = _render(obj, motion, rng, (h, w), with_path=True)
    traj = built.traj + smooth_noise(rng, noise)
    traj = traj - traj[0]
    scene = cv.img
    positive = np.asarray(scene).copy()
    heat, fix, start_uv = _region(rng, cv, built, fixations)
    skin = jitter(rng, (224, 172, 140), 25)
    clip = _hand_frames(scene, cv, SPANS[obj], built, traj, frames, skin)
    others = [o for o in OBJECTS if o != obj]
    neg_obj = others[int(rng.integers(len(others)))]
    neg_motions = [m for m, objs in pairs.items() if neg_obj in objs]
    neg_motion = neg_motions[int(rng.integers(len(neg_motions)))]
    ncv, _ = _render(neg_obj, neg_motion, rng, (h, w), with_path=False)
    negative = np.asarray(ncv.img).copy()
    params = {k2: v for k2, v in built.params.items()}
    params.update({"part": built.part, "anchor_m": [round(float(v), 6) for v in built.anchor]})
    return SyntheticSample(
        action=action,
        object=obj,
        motion=motion,
        trajectory=traj,
        clip=clip,
        positive=positive,
        negative=negative,
        negative_object=neg_obj,
        heatmap=heat,
        fixations=fix,
        region_pixel=(float(start_uv[1]), float(start_uv[0])),
        params=params,
    )
