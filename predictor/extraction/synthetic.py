"""Synthetic demonstration recordings with a known hand trajectory (for tests and examples).

A hand (a disc facing the camera) follows a known path in the robot base frame in front of a
wall; each frame is rendered as a 16-bit depth image (millimetres) through known intrinsics and
camera pose, with the sensor's faults: per-pixel depth noise, speckle (isolated zero pixels),
frames where the hand's depth drops out (zero) or saturates (out of range), frames where it
jumps by a relative ``spike`` (15 % by default), and pixel noise on the hand boxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from predictor.camera.intrinsics import Intrinsics
from predictor.extraction.steps import resample, subtract_first, to_interaction_frame
from predictor.recordings.frames import Recording
from predictor.recordings.hand_boxes import HandBoxes

__all__ = [
    "SyntheticDemonstration",
    "look_at_matrix",
    "pull_path",
    "synthetic_demonstration",
]


def look_at_matrix(eye: Any, target: Any, up: Any = (0.0, 0.0, 1.0)) -> np.ndarray:
    """4×4 pose of a camera (x right, y down, z forward) at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([x, y, z])
    m[:3, 3] = eye
    return m


def pull_path(
    frames: int = 90,
    start: Any = (0.6, 0.08, 0.3),
    length: float = 0.25,
    rise: float = 0.02,
    rest: int = 10,
) -> np.ndarray:
    """``(frames, 3)`` [m] base-frame hand path of a "pull open": ``rest`` still frames, a
    minimum-jerk pull of ``length`` towards the base (along minus the start's bearing) rising
    by ``rise``, then ``rest`` still frames."""
    s = np.asarray(start, dtype=float)
    towards = -np.array([s[0], s[1], 0.0]) / math.hypot(s[0], s[1])
    n_move = frames - 2 * rest
    tau = np.clip((np.arange(frames) - rest) / max(n_move - 1, 1), 0.0, 1.0)
    prog = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    return s + prog[:, None] * (length * towards + np.array([0.0, 0.0, rise]))


@dataclass(frozen=True, eq=False)
class SyntheticDemonstration:
    """A synthetic recording, its hand boxes and the truth.

    Attributes:
        recording: the depth frames (uint16 mm), intrinsics, camera pose.
        boxes: one noisy hand box per frame.
        hand_base: ``(T, 3)`` [m] the true hand point per frame, base frame.
        truth: ``(31, 3)`` [m] the true trajectory in the interaction frame (J[0] = 0).
        truth_start: ``(3,)`` [m] the true start point, base frame.
        dropout_frames, saturated_frames, spiked_frames: frames with those faults.
    """

    recording: Recording
    boxes: HandBoxes
    hand_base: np.ndarray
    truth: np.ndarray
    truth_start: np.ndarray
    dropout_frames: np.ndarray
    saturated_frames: np.ndarray
    spiked_frames: np.ndarray


def _wall_depth(cam: Intrinsics, pose: np.ndarray, wall: float) -> np.ndarray:
    """``(H, W)`` depth [m] of the wall at base x = ``wall`` seen by each pixel (0: none)."""
    h, w = cam.shape
    rot, eye = pose[:3, :3], pose[:3, 3]
    vv, uu = np.mgrid[0:h, 0:w]
    pix = np.column_stack([uu.ravel(), vv.ravel()]).astype(float)
    rays = np.column_stack([cam.undistort_normalised(pix), np.ones(len(pix))]) @ rot.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t_wall = (wall - eye[0]) / rays[:, 0]  # camera z of the wall point, rays have z_cam = 1
    return np.where(np.isfinite(t_wall) & (t_wall > 0), t_wall, 0.0).reshape(h, w)


@dataclass(frozen=True)
class _Faults:
    """Frames whose hand region drops out, saturates or jumps, and each jump's sign."""

    dropout: np.ndarray
    saturate: np.ndarray
    spike: np.ndarray
    signs: np.ndarray


def _faults(
    rng: np.random.Generator, t_frames: int, dropout: float, saturate: float, spikes: float
) -> _Faults:
    kinds = rng.random(t_frames)
    dropout_f = np.flatnonzero(kinds < dropout)
    saturate_f = np.flatnonzero((kinds >= dropout) & (kinds < dropout + saturate))
    spike_f = np.flatnonzero((kinds >= dropout + saturate) & (kinds < dropout + saturate + spikes))
    signs = rng.choice([-1.0, 1.0], size=t_frames)
    return _Faults(dropout_f, saturate_f, spike_f, signs)


def _render(
    rng: np.random.Generator,
    cam: Intrinsics,
    background: np.ndarray,
    hand_cam: np.ndarray,
    faults: _Faults,
    *,
    hand_size: float,
    box_noise_px: float,
    depth_noise: float,
    speckle: float,
    spike: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``(T, H, W)`` uint16 depth [mm] of the hand disc before the wall, with the sensor's
    faults, and ``(T, 4)`` noisy hand boxes [px, edge coordinates]."""
    h, w = cam.shape
    vv, uu = np.mgrid[0:h, 0:w]
    t_frames = len(hand_cam)
    centre_px = cam.project(hand_cam)
    depth = np.empty((t_frames, h, w), dtype=np.uint16)
    boxes = np.empty((t_frames, 4))
    # The background's noise and speckle are drawn once; around the hand (its box and 8 px
    # more, all that the extraction reads) they are drawn afresh every frame.
    still = background + rng.normal(0.0, depth_noise, (h, w))
    still_mm = np.clip(np.rint(still * 1000.0), 0, 65535).astype(np.uint16)
    still_mm[rng.random((h, w)) < speckle] = 0
    for i in range(t_frames):
        z = hand_cam[i, 2]
        radius = 0.5 * hand_size * cam.fx / z
        u0, v0 = centre_px[i]
        r0, r1 = max(int(v0 - radius) - 8, 0), min(int(v0 + radius) + 9, h)
        c0, c1 = max(int(u0 - radius) - 8, 0), min(int(u0 + radius) + 9, w)
        sub_v, sub_u = vv[r0:r1, c0:c1], uu[r0:r1, c0:c1]
        patch = background[r0:r1, c0:c1].astype(float)
        disc = (sub_u - u0) ** 2 + (sub_v - v0) ** 2 <= radius**2
        patch[disc] = z
        patch = patch + rng.normal(0.0, depth_noise, patch.shape)
        if i in faults.spike:
            patch[disc] *= 1.0 + faults.signs[i] * spike
        mm_patch = np.clip(np.rint(patch * 1000.0), 0, 65535).astype(np.uint16)
        if i in faults.dropout:
            mm_patch[disc] = 0
        if i in faults.saturate:
            mm_patch[disc] = 65535
        mm_patch[rng.random(patch.shape) < speckle] = 0
        depth[i] = still_mm
        depth[i, r0:r1, c0:c1] = mm_patch
        # Box in edge coordinates: pixel-centre u0 is edge u0 + 0.5.
        box = np.array([u0 + 0.5 - radius, v0 + 0.5 - radius, u0 + 0.5 + radius, v0 + 0.5 + radius])
        boxes[i] = box + rng.normal(0.0, box_noise_px, 4)
    return depth, boxes


def _truth(hand: np.ndarray, points: int) -> tuple[np.ndarray, np.ndarray]:
    """The true start point [m] (base frame) and the true ``(points, 3)`` trajectory [m] in the
    interaction frame of the hand path, one point a frame."""
    truth_points = resample(hand, np.arange(len(hand), dtype=float), points)
    truth = to_interaction_frame(subtract_first(truth_points), truth_points[0])
    truth[0] = 0.0
    return truth_points[0], truth


def synthetic_demonstration(
    rng: np.random.Generator,
    path: Any | None = None,
    *,
    intrinsics: Intrinsics | None = None,
    camera_pose: Any | None = None,
    hand_size: float = 0.08,
    wall: float = 1.1,
    box_noise_px: float = 2.0,
    depth_noise: float = 0.002,
    speckle: float = 0.03,
    dropout: float = 0.08,
    saturate: float = 0.03,
    spikes: float = 0.10,
    spike: float = 0.15,
    points: int = 31,
) -> SyntheticDemonstration:
    """Render a demonstration of the hand ``path`` (default :func:`pull_path`).

    Args:
        rng: the random generator (all noise comes from it).
        path: ``(T, 3)`` [m] hand points in the base frame.
        intrinsics: default :meth:`Intrinsics.standard` (640×480, 615 px).
        camera_pose: 4×4 camera in base frame; default 0.1 m behind and 0.7 m above the base,
            looking at the path's first point.
        hand_size: the hand disc's diameter [m] (and the box side).
        wall: distance [m] along base x of the wall behind the hand.
        box_noise_px: standard deviation [px] of each box corner.
        depth_noise: standard deviation [m] of each depth pixel.
        speckle: fraction of pixels reading 0 in every frame.
        dropout, saturate, spikes: fractions of frames whose hand region reads 0, reads 65535
            (out of range), or reads ``(1 ± spike)`` times its depth.
    """
    hand = pull_path() if path is None else np.asarray(path, dtype=float)
    cam = intrinsics if intrinsics is not None else Intrinsics.standard()
    pose = (
        look_at_matrix([-0.1, 0.0, 0.7], hand[0])
        if camera_pose is None
        else np.asarray(camera_pose)
    )
    t_frames = len(hand)
    rot, eye = pose[:3, :3], pose[:3, 3]
    background = _wall_depth(cam, pose, wall)
    hand_cam = (hand - eye) @ rot  # rows: R^T (p - eye)
    faults = _faults(rng, t_frames, dropout, saturate, spikes)
    depth, boxes = _render(
        rng,
        cam,
        background,
        hand_cam,
        faults,
        hand_size=hand_size,
        box_noise_px=box_noise_px,
        depth_noise=depth_noise,
        speckle=speckle,
        spike=spike,
    )
    recording = Recording(
        depth=depth,
        depth_scale=0.001,
        intrinsics=cam,
        camera_pose=pose,
        source="<synthetic>",
    )
    hand_boxes = HandBoxes(np.arange(t_frames), boxes, np.ones(t_frames))
    truth_start, truth = _truth(hand, points)
    return SyntheticDemonstration(
        recording=recording,
        boxes=hand_boxes,
        hand_base=hand,
        truth=truth,
        truth_start=truth_start,
        dropout_frames=faults.dropout,
        saturated_frames=faults.saturate,
        spiked_frames=faults.spike,
    )
