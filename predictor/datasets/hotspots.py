"""Import the EPIC-KITCHENS layout of the interaction-hotspots code into ``irmt.dataset/1``.

The layout is the one the public ``Tushar-N/interaction-hotspots`` repository reads
(``data/epic.py``, ``data/hotspot_dataset.py``), which the paper's Epic-kitchens-tra extends::

    <root>/annotations.json
    <root>/frames_rgb_flow/rgb/train/Pxx/Pxx_yy/frame_%010d.jpg      # clip frames
    <root>/object_detection_images/train/Pxx/Pxx_yy/%010d.jpg        # inactive object frames
    <root>/images/<name>                                             # region images

``annotations.json`` holds:

- ``verbs``, ``nouns``: the class names (20 verbs, 31 nouns in EPIC);
- ``train_clips`` / ``test_clips``: ``{"v_id": "P01_01", "start": f0, "stop": f1, "verb": i,
  "noun": j}``; the clip's frames are ``range(start, stop + 1, sample_rate)`` (10: 6 fps);
- ``inactive_images``: noun name -> ``[{"v_id", "f_id", "box": [x1, y1, x2, y2]}, ...]``,
  boxes [px] in the detection frame: the static ("inactive") object images;
- ``train_images`` / ``test_images``: ``{"image": name or [name, ...], "verb": i, "points":
  [[x, y], ...], "shape": [a, b]}``: the images with annotated interaction points.

Verb and noun fields may be indices into ``verbs`` / ``nouns`` or the names themselves. A region
image entry may carry a ``noun`` (Epic-kitchens-tra's images have an object); without one, its
object is looked up among the inactive images whose ``v_id``/``f_id``/box its name spells
(``Pxx_yy_<f_id>_<x1>_<y1>_<x2>_<y2>``), else the entry is reported and not imported.

What each entry becomes:

- a clip -> a sample (split ``train`` / ``test``) with T frames sampled uniformly over the clip's
  frames (:func:`predictor.net.data.frame_indices`' rule), copied as JPEG without re-encoding;
  the positive image is the box crop of an inactive image of the clip's noun, the negative one
  of another noun (both drawn with ``numpy.random.default_rng([seed, k])``, where Hotspots draws
  them per batch); its motion is the Table I motion of (verb, noun) (:func:`predictor.vocabulary.
  motion_for`) and its trajectory a demonstration of that motion (the trajectory attachment:
  the paper attaches its 67 demonstrations to the 9,236 clips by motion);
- a region image -> a sample with the image as positive, the heatmap made from the points by
  :func:`hotspots_heatmap` (the repository's ``compute_heatmap`` with ``kernel_size=3.0``,
  ``transpose=True``) and the points as fixations, plus a demonstration of its motion.

Nothing is dropped silently: entries with no motion for their (verb, noun), clips with missing
frames (listed), images or crops that cannot be read, are counted in the :class:`ImportReport`
(written to ``<out>/import_report.json``); with ``strict`` the first one stops the import.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from predictor.atomic import atomic_write_text
from predictor.datasets.demonstrations import Demonstrations
from predictor.errors import DatasetError, DatasetFormatError, MissingDataError

__all__ = [
    "ANNOTATIONS_FILE",
    "AnnotationFormatError",
    "HotspotsAnnotations",
    "ImportReport",
    "MissingFramesError",
    "clip_frame_ids",
    "detection_path",
    "frame_path",
    "hotspots_heatmap",
    "import_hotspots",
    "opencv_gaussian_kernel",
    "read_annotations",
]

log = logging.getLogger(__name__)

ANNOTATIONS_FILE = "annotations.json"
REPORT_FILE = "import_report.json"
KERNEL_RATIO = 3.0  # data/epic.py: generate_heatmaps(annots, kernel_size=3.0, ...)
SAMPLE_RATE = 10  # data/epic.py: every 10th frame, 6 fps
MAX_FRAMES = 1024
"""Largest T (frames per stored clip) an import writes (the paper: 16)."""
MAX_CLIP_FRAMES = 100_000
"""Largest number of frames a clip may read (``(stop - start) // sample_rate + 1``): EPIC's
longest actions, every frame read, stay far below; more is a broken start / stop."""
_TOP_KEYS = (
    "verbs",
    "nouns",
    "train_clips",
    "test_clips",
    "inactive_images",
    "train_images",
    "test_images",
)
_CLIP_KEYS = ("v_id", "start", "stop", "verb", "noun")
_INACTIVE_KEYS = ("v_id", "f_id", "box")
_IMAGE_KEYS = ("image", "verb", "points", "shape")
# OpenCV's fixed kernels for sigma <= 0 and odd ksize <= 7 (getGaussianKernel).
_SMALL_GAUSSIAN = {
    1: (1.0,),
    3: (0.25, 0.5, 0.25),
    5: (0.0625, 0.25, 0.375, 0.25, 0.0625),
    7: (0.03125, 0.109375, 0.21875, 0.28125, 0.21875, 0.109375, 0.03125),
}


class AnnotationFormatError(DatasetFormatError):
    """``annotations.json`` is of another layout: the message names the missing key and the
    first entry that lacks it."""


class MissingFramesError(MissingDataError):
    """Frames of a clip are missing (raised in strict mode; the message lists them)."""


# --------------------------------------------------------------------------------------------
# the Gaussian heatmap rule


def opencv_gaussian_kernel(ksize: int) -> np.ndarray:
    """``cv2.getGaussianKernel(ksize, 0)`` in numpy: (ksize,) float64, sums to 1.

    For odd ``ksize`` <= 7 OpenCV uses fixed binomial-like kernels; otherwise
    sigma = 0.3 ((ksize - 1) / 2 - 1) + 0.8 and exp(-x² / 2σ²) normalised.
    """
    k = int(ksize)
    if k < 1 or k % 2 == 0:
        raise DatasetError(f"a Gaussian kernel size must be odd and >= 1, got {ksize!r}")
    if k in _SMALL_GAUSSIAN:
        return np.array(_SMALL_GAUSSIAN[k], dtype=np.float64)
    sigma = 0.3 * ((k - 1) * 0.5 - 1.0) + 0.8
    x = np.arange(k, dtype=np.float64) - (k - 1) / 2.0
    w = np.exp(-(x**2) / (2.0 * sigma**2))
    return w / w.sum()


def hotspots_heatmap(
    points: Any,
    shape: Sequence[int],
    k_ratio: float = KERNEL_RATIO,
    transpose: bool = True,
) -> np.ndarray:
    """The ground-truth heatmap of the interaction-hotspots code (``compute_heatmap``).

    A zero map of ``shape`` = (a, b) gets +1 at ``[int(p[0]), int(p[1])]`` for each point
    (clamped into the map); it is blurred by ``cv2.GaussianBlur`` with the odd kernel size
    ``int(sqrt(a b) / k_ratio)`` (+1 when even) and sigma 0 (OpenCV's rule, borders
    reflect-101), divided by its sum, and transposed when ``transpose`` (EPIC: yes). With EPIC's
    points (x, y) [px] and shape (width, height), the result is (height, width) with the mass at
    row y, column x.

    Returns:
        float32 map of shape (b, a) (transposed) or (a, b), summing to 1 (all zero without
        points).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a, b = (int(v) for v in shape)
    if a < 1 or b < 1:
        raise DatasetError(f"a heatmap shape must be two positive integers, got {list(shape)}")
    heat = np.zeros((a, b), dtype=np.float64)
    for x, y in pts:
        row = min(max(int(x), 0), a - 1)
        col = min(max(int(y), 0), b - 1)
        heat[row, col] += 1.0
    k = int(math.sqrt(a * b) / k_ratio)
    if k % 2 == 0:
        k += 1
    if k > 1:
        from predictor.metrics import _separable

        heat = _separable(heat, opencv_gaussian_kernel(k))
    total = heat.sum()
    if total > 0:
        heat = heat / total
    if transpose:
        heat = heat.T
    return np.ascontiguousarray(heat, dtype=np.float32)


# --------------------------------------------------------------------------------------------
# reading the annotations


@dataclass(frozen=True)
class HotspotsAnnotations:
    """The parsed ``annotations.json`` (see the module docstring); entries are the file's
    dicts, with ``verb`` / ``noun`` resolved to names under ``verb_name`` / ``noun_name``."""

    verbs: tuple[str, ...]
    nouns: tuple[str, ...]
    train_clips: tuple[Mapping[str, Any], ...]
    test_clips: tuple[Mapping[str, Any], ...]
    inactive_images: Mapping[str, tuple[Mapping[str, Any], ...]]
    train_images: tuple[Mapping[str, Any], ...]
    test_images: tuple[Mapping[str, Any], ...]
    path: str = ""


def _name(value: Any, names: tuple[str, ...], where: str, kind: str) -> str:
    if isinstance(value, bool):
        raise AnnotationFormatError(f"{where}: {kind} {value!r} is neither an index nor a name")
    if isinstance(value, (int, np.integer)):
        if not 0 <= int(value) < len(names):
            raise AnnotationFormatError(
                f"{where}: {kind} index {value} is outside the {len(names)} {kind}s"
            )
        return names[int(value)]
    if isinstance(value, str) and value in names:
        return value
    raise AnnotationFormatError(f"{where}: {kind} {value!r} is not one of the file's {kind}s")


def _entries(data: Mapping[str, Any], key: str, need: tuple[str, ...], where: str) -> list[dict]:
    items = data[key]
    if not isinstance(items, list):
        raise AnnotationFormatError(f"{where}: {key!r} must be a list, got {type(items).__name__}")
    out = []
    for i, entry in enumerate(items):
        if not isinstance(entry, Mapping):
            raise AnnotationFormatError(f"{where}: {key}[{i}] is not an object")
        missing = [k for k in need if k not in entry]
        if missing:
            raise AnnotationFormatError(
                f"{where}: {key}[{i}] lacks {missing[0]!r} (first entry without it; every "
                f"{key} entry needs {list(need)}): {dict(entry)!r}"[:400]
            )
        out.append(dict(entry))
    return out


def _int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _number(value: Any) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _safe_name(value: Any) -> bool:
    """A relative path inside the layout: no absolute path, no '..' part, no empty name."""
    if not isinstance(value, str) or not value.strip():
        return False
    parts = value.replace("\\", "/").split("/")
    return not value.startswith(("/", "\\")) and ".." not in parts and ":" not in value


MAX_HEATMAP_SIDE = 4096
"""Largest side of a region image's annotated ``shape`` (EPIC: 456 x 256)."""


def read_annotations(path: str | os.PathLike[str]) -> HotspotsAnnotations:
    """Read and check an interaction-hotspots ``annotations.json`` (a file or its folder).

    Raises:
        MissingDataError: no such file.
        AnnotationFormatError: another layout; names the missing key and the first entry
            lacking it.
    """
    p = Path(path)
    if p.is_dir():
        p = p / ANNOTATIONS_FILE
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise MissingDataError(
            f"{p} not found; give the folder holding the interaction-hotspots annotations.json "
            "(or --annotations FILE)"
        ) from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AnnotationFormatError(f"{p}: not readable JSON ({exc})") from exc
    where = str(p)
    if not isinstance(data, Mapping):
        raise AnnotationFormatError(f"{where}: expected a JSON object with keys {list(_TOP_KEYS)}")
    missing = [k for k in _TOP_KEYS if k not in data]
    if missing:
        raise AnnotationFormatError(
            f"{where}: missing key {missing[0]!r} (missing: {missing}); an interaction-hotspots "
            f"annotations.json has {list(_TOP_KEYS)}"
        )
    for key in ("verbs", "nouns"):
        names = data[key]
        if not (isinstance(names, list) and all(isinstance(n, str) and n for n in names)):
            raise AnnotationFormatError(f"{where}: {key!r} must be a list of names (strings)")
    verbs = tuple(data["verbs"])
    nouns = tuple(data["nouns"])
    clips: dict[str, tuple[Mapping[str, Any], ...]] = {}
    for key in ("train_clips", "test_clips"):
        entries = _entries(data, key, _CLIP_KEYS, where)
        for i, e in enumerate(entries):
            w = f"{where}: {key}[{i}]"
            e["verb_name"] = _name(e["verb"], verbs, w, "verb")
            e["noun_name"] = _name(e["noun"], nouns, w, "noun")
            if not (isinstance(e["start"], int) and isinstance(e["stop"], int)):
                raise AnnotationFormatError(f"{w}: start and stop must be frame numbers")
            if not 0 <= e["start"] <= e["stop"]:
                raise AnnotationFormatError(
                    f"{w}: start {e['start']} and stop {e['stop']} must be frame numbers with "
                    "0 <= start <= stop"
                )
            if not _safe_name(e["v_id"]):
                raise AnnotationFormatError(
                    f"{w}: v_id {e['v_id']!r} must be a video name like 'P01_01' (no path)"
                )
        clips[key] = tuple(entries)
    inactive_raw = data["inactive_images"]
    if not isinstance(inactive_raw, Mapping):
        raise AnnotationFormatError(f"{where}: 'inactive_images' must map nouns to lists")
    inactive: dict[str, tuple[Mapping[str, Any], ...]] = {}
    for noun, items in inactive_raw.items():
        entries = _entries({noun: items}, noun, _INACTIVE_KEYS, f"{where}: inactive_images")
        for i, e in enumerate(entries):
            box = e["box"]
            w = f"{where}: inactive_images[{noun!r}][{i}]"
            if not (isinstance(box, (list, tuple)) and len(box) == 4 and all(map(_number, box))):
                raise AnnotationFormatError(
                    f"{w} box {box!r} must be [x1, y1, x2, y2], four finite numbers [px]"[:400]
                )
            if not (_int(e["f_id"]) and e["f_id"] >= 0):
                raise AnnotationFormatError(f"{w}: f_id {e['f_id']!r} must be a frame number")
            if not _safe_name(e["v_id"]):
                raise AnnotationFormatError(
                    f"{w}: v_id {e['v_id']!r} must be a video name like 'P01_01' (no path)"
                )
        inactive[str(noun)] = tuple(entries)
    images: dict[str, tuple[Mapping[str, Any], ...]] = {}
    for key in ("train_images", "test_images"):
        entries = _entries(data, key, _IMAGE_KEYS, where)
        for i, e in enumerate(entries):
            w = f"{where}: {key}[{i}]"
            e["verb_name"] = _name(e["verb"], verbs, w, "verb")
            image = e["image"]
            first = image[0] if isinstance(image, list) and image else image
            if not _safe_name(first):
                raise AnnotationFormatError(
                    f"{w}: image {image!r} must be a file name under images/ (or a list whose "
                    "first item is one), without '..' or an absolute path"[:400]
                )
            pts = e["points"]
            if not (
                isinstance(pts, list)
                and all(isinstance(q, list) and len(q) == 2 and all(map(_number, q)) for q in pts)
            ):
                raise AnnotationFormatError(
                    f"{w}: points {pts!r} must be a list of [x, y] finite numbers [px]"[:400]
                )
            shape = e["shape"]
            if not (
                isinstance(shape, list)
                and len(shape) == 2
                and all(_number(v) and v == int(v) and 1 <= v <= MAX_HEATMAP_SIDE for v in shape)
            ):
                raise AnnotationFormatError(
                    f"{w}: shape {shape!r} must be [width, height], whole numbers of "
                    f"1..{MAX_HEATMAP_SIDE} px"[:400]
                )
            if e.get("noun") is not None:
                e["noun_name"] = _name(e["noun"], nouns, w, "noun")
        images[key] = tuple(entries)
    return HotspotsAnnotations(
        verbs=verbs,
        nouns=nouns,
        train_clips=clips["train_clips"],
        test_clips=clips["test_clips"],
        inactive_images=inactive,
        train_images=images["train_images"],
        test_images=images["test_images"],
        path=where,
    )


def frame_path(root: Path, v_id: str, f_id: int) -> Path:
    """A clip frame: ``frames_rgb_flow/rgb/train/Pxx/Pxx_yy/frame_%010d.jpg``."""
    return root / "frames_rgb_flow/rgb/train" / v_id.split("_")[0] / v_id / f"frame_{f_id:010d}.jpg"


def detection_path(root: Path, v_id: str, f_id: int) -> Path:
    """An object detection frame: ``object_detection_images/train/Pxx/Pxx_yy/%010d.jpg``."""
    return root / "object_detection_images/train" / v_id.split("_")[0] / v_id / f"{f_id:010d}.jpg"


def frame_indices(length: int, frames: int) -> np.ndarray:
    """``frames`` indices spread uniformly over ``length`` (first and last kept), the rule of
    :func:`predictor.net.data.frame_indices`."""
    return np.linspace(0, length - 1, frames).round().astype(np.int64)


def clip_frame_ids(entry: Mapping[str, Any], sample_rate: int = SAMPLE_RATE) -> list[int]:
    """``range(start, stop + 1, sample_rate)``, the frames Hotspots reads for a clip."""
    return list(range(int(entry["start"]), int(entry["stop"]) + 1, int(sample_rate)))


# --------------------------------------------------------------------------------------------
# the report


@dataclass(frozen=True)
class ImportReport:
    """What an import did, and every entry it did not import (never dropped silently).

    Attributes:
        out: the data set folder written.
        imported: ``{"train_clips": n, "test_clips": n, "train_images": n, "test_images": n}``.
        with_trajectory: samples that got a demonstration, by the same keys.
        no_motion: entries whose (verb, noun) has no Table I motion: dicts with ``entry``
            (e.g. ``"train_clips[4]"``), ``verb``, ``noun``.
        missing_frames: clips with missing frame files: ``entry`` and ``frames`` (paths).
        no_demonstration: motion -> number of samples stored without a trajectory because no
            demonstration of that motion was given.
        unreadable: entries skipped because an image or crop could not be read (``entry``,
            ``reason``).
        no_object: region images without a noun (``entry``).
        no_inactive_image: clips stored without a positive image (their noun has no inactive
            image): ``entry``, ``noun``.
        demonstrations: demonstrations available per motion.
    """

    out: str
    imported: dict[str, int]
    with_trajectory: dict[str, int]
    no_motion: list[dict[str, Any]] = field(default_factory=list)
    missing_frames: list[dict[str, Any]] = field(default_factory=list)
    no_demonstration: dict[str, int] = field(default_factory=dict)
    unreadable: list[dict[str, Any]] = field(default_factory=list)
    no_object: list[dict[str, Any]] = field(default_factory=list)
    no_inactive_image: list[dict[str, Any]] = field(default_factory=list)
    demonstrations: dict[str, int] = field(default_factory=dict)

    @property
    def total(self) -> int:
        """Samples written."""
        return int(sum(self.imported.values()))

    def counts(self) -> dict[str, int]:
        """The summary counts (what ``irmt data import`` prints)."""
        return {
            "imported": self.total,
            "with_trajectory": int(sum(self.with_trajectory.values())),
            "no_motion": len(self.no_motion),
            "missing_frames": len(self.missing_frames),
            "no_demonstration": int(sum(self.no_demonstration.values())),
            "unreadable": len(self.unreadable),
            "no_object": len(self.no_object),
            "no_inactive_image": len(self.no_inactive_image),
        }

    def to_json(self) -> dict[str, Any]:
        """JSON-able dict (what ``import_report.json`` holds)."""
        return {
            "schema": "irmt.import-report/1",
            "out": self.out,
            "counts": self.counts(),
            "imported": self.imported,
            "with_trajectory": self.with_trajectory,
            "no_motion": self.no_motion,
            "missing_frames": self.missing_frames,
            "no_demonstration": self.no_demonstration,
            "unreadable": self.unreadable,
            "no_object": self.no_object,
            "no_inactive_image": self.no_inactive_image,
            "demonstrations": self.demonstrations,
        }


# --------------------------------------------------------------------------------------------
# importing


def _open_rgb(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()


def _unreadable_frame(paths: Sequence[Path]) -> str | None:
    """Why the first of ``paths`` that is not an image file is not (its header is read, not
    its pixels: the frames are copied as they are); ``None`` when all are."""
    from PIL import Image

    for f in dict.fromkeys(paths):
        try:
            with Image.open(f) as im:
                im.size  # noqa: B018 - the header is parsed by open; size proves it
        except (OSError, Image.DecompressionBombError) as exc:
            return f"clip frame {f.name} is not a readable image ({exc})"
    return None


def _crop(root: Path, entry: Mapping[str, Any], expand: float) -> np.ndarray:
    """The box crop of an inactive image (``expand``: fraction of the box added around it,
    split evenly, clipped to the image, as Hotspots' ``expand_box``; 0: the box itself)."""
    img = _open_rgb(detection_path(root, str(entry["v_id"]), int(entry["f_id"])))
    h, w = img.shape[:2]
    x1, y1, x2, y2 = (float(v) for v in entry["box"])
    if expand > 0:
        dx, dy = int((x2 - x1) * expand) // 2, int((y2 - y1) * expand) // 2
        x1, y1, x2, y2 = x1 - dx, y1 - dy, x2 + dx, y2 + dy
    x1, y1 = max(int(x1), 0), max(int(y1), 0)
    x2, y2 = min(int(x2), w), min(int(y2), h)
    if x2 <= x1 or y2 <= y1:
        raise DatasetFormatError(
            f"box {list(entry['box'])} of {entry['v_id']}/{entry['f_id']} is empty inside the "
            f"{w}x{h} detection image"
        )
    return img[y1:y2, x1:x2].copy()


_NAME_RE = re.compile(r"^(P\d+_\d+)_(\d+)_(-?\d+)_(-?\d+)_(-?\d+)_(-?\d+)")


def _image_name(entry: Mapping[str, Any]) -> str:
    image = entry["image"]
    if isinstance(image, (list, tuple)):
        image = image[0]
    return str(image)


def _noun_from_name(name: str, inactive: Mapping[str, Sequence[Mapping[str, Any]]]) -> str | None:
    m = _NAME_RE.match(Path(name).stem)
    if m is None:
        return None
    v_id, f_id = m.group(1), int(m.group(2))
    box = [int(m.group(k)) for k in (3, 4, 5, 6)]
    for noun, items in inactive.items():
        for e in items:
            same_box = [round(float(v)) for v in e["box"]] == box
            if str(e["v_id"]) == v_id and int(e["f_id"]) == f_id and same_box:
                return noun
    return None


def _find_image(root: Path, name: str) -> Path | None:
    base = root / "images" / name
    for cand in (base, base.with_name(base.name + ".jpg"), base.with_name(base.name + ".png")):
        if cand.is_file():
            return cand
    return None


def import_hotspots(
    root: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    demonstrations: Demonstrations | None = None,
    annotations: str | os.PathLike[str] | None = None,
    frames: int = 16,
    seed: int = 0,
    sample_rate: int = SAMPLE_RATE,
    expand: float = 0.0,
    strict: bool = False,
    max_clips: int = 0,
    name: str = "epic-hotspots",
) -> ImportReport:
    """Import an interaction-hotspots EPIC layout into a new ``irmt.dataset/1`` folder.

    Args:
        root: the folder of the layout (frames, detection images, images, annotations.json).
        out: the data set folder to create (absent or an empty folder); it is written in a
            hidden folder beside it and renamed at the end, so a failure leaves none.
        demonstrations: trajectories by motion to attach (``None``: samples without
            trajectories, each counted under ``no_demonstration``).
        annotations: the annotations file if not ``<root>/annotations.json``.
        frames: T, frames per stored clip.
        seed: seeds the choice of inactive images and demonstrations.
        sample_rate: every how many frames a clip is read (Hotspots: 10).
        expand: fraction of the box added around inactive crops (0: the box).
        strict: stop at the first entry that cannot be imported (missing frames, no motion,
            unreadable image) instead of reporting it.
        max_clips: import at most this many clips per split (0: all).
        name: recorded in ``dataset.json``.

    Returns:
        The :class:`ImportReport` (also written to ``<out>/import_report.json``).

    Raises:
        AnnotationFormatError: the annotations are of another layout.
        DatasetError: an option out of range, or ``out`` holds files.
        MissingFramesError: (``strict``) a clip's frames are missing; lists them.
        DatasetError: (``strict``) an entry without a motion, or unreadable.
    """
    import shutil
    import tempfile

    _check_options(
        frames=frames, seed=seed, sample_rate=sample_rate, expand=expand, max_clips=max_clips
    )
    base = Path(root)
    ann = read_annotations(annotations if annotations is not None else base)
    for key in ("train_clips", "test_clips"):
        for i, e in enumerate(getattr(ann, key)):
            n = (int(e["stop"]) - int(e["start"])) // int(sample_rate) + 1
            if n > MAX_CLIP_FRAMES:
                raise AnnotationFormatError(
                    f"{ann.path}: {key}[{i}] (start {e['start']}, stop {e['stop']}) reads {n} "
                    f"frames at sample rate {sample_rate}, more than {MAX_CLIP_FRAMES}; check "
                    "its start and stop"
                )
    target = Path(out)
    if (target / "dataset.json").exists():
        raise DatasetError(f"{target / 'dataset.json'} already exists; pick a new --out folder")
    if target.exists() and (not target.is_dir() or any(target.iterdir())):
        raise DatasetError(
            f"{target} exists and is not an empty folder; the import writes a new data set "
            "folder: pick another --out"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    # Everything goes to a hidden folder beside OUT, renamed to OUT at the end: a failure
    # (strict, a bad entry, Ctrl-C) leaves no half-written data set.
    stage = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".tmp-{target.name}-"))
    try:
        report = _import(
            base,
            stage,
            ann,
            demonstrations=demonstrations,
            frames=frames,
            seed=seed,
            sample_rate=sample_rate,
            expand=expand,
            strict=strict,
            max_clips=max_clips,
            name=name,
            out_name=str(out),
        )
        if target.exists():
            target.rmdir()
        os.replace(stage, target)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return report


def _check_options(
    *, frames: Any, seed: Any, sample_rate: Any, expand: Any, max_clips: Any
) -> None:
    def whole(value: Any) -> bool:
        return isinstance(value, (int, np.integer)) and not isinstance(value, bool)

    if not (whole(frames) and 1 <= frames <= MAX_FRAMES):
        raise DatasetError(f"frames={frames!r} must be a whole number within 1..{MAX_FRAMES}")
    if not (whole(sample_rate) and sample_rate >= 1):
        raise DatasetError(
            f"sample_rate={sample_rate!r} must be a whole number >= 1 (read every n-th clip "
            f"frame; Hotspots: {SAMPLE_RATE})"
        )
    if not (whole(seed) and seed >= 0):
        raise DatasetError(f"seed={seed!r} must be a whole number >= 0")
    if not (whole(max_clips) and max_clips >= 0):
        raise DatasetError(f"max_clips={max_clips!r} must be a whole number >= 0 (0: all)")
    try:
        ok = math.isfinite(float(expand)) and float(expand) >= 0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise DatasetError(
            f"expand={expand!r} must be a finite box fraction >= 0 (0: the box itself)"
        )


def _import(
    base: Path,
    out: Path,
    ann: HotspotsAnnotations,
    *,
    demonstrations: Demonstrations | None,
    frames: int,
    seed: int,
    sample_rate: int,
    expand: float,
    strict: bool,
    max_clips: int,
    name: str,
    out_name: str,
) -> ImportReport:
    from predictor import dataset as ds
    from predictor.vocabulary import ACTIONS, MOTIONS, motion_for

    demos = demonstrations or Demonstrations({}, source="none")
    actions = tuple(dict.fromkeys((*ann.verbs, *ACTIONS)))
    ds.create_dataset(
        out,
        image_size=(256, 456),  # EPIC-KITCHENS frames; consumers resize
        frames=frames,
        actions=actions,
        objects=ann.nouns,
        motions=MOTIONS,
        name=name,
        description="imported from the EPIC-KITCHENS interaction-hotspots layout",
        meta={
            "importer": "predictor.datasets.hotspots",
            "root": str(base),
            "annotations": ann.path,
            "seed": int(seed),
            "sample_rate": int(sample_rate),
            "expand": float(expand),
            "demonstrations": demos.source,
        },
    )
    imported = {k: 0 for k in ("train_clips", "test_clips", "train_images", "test_images")}
    with_traj = dict(imported)
    no_motion: list[dict[str, Any]] = []
    missing: list[dict[str, Any]] = []
    no_demo: dict[str, int] = {}
    unreadable: list[dict[str, Any]] = []
    no_object: list[dict[str, Any]] = []
    no_inactive: list[dict[str, Any]] = []
    nouns_with_images = [n for n in ann.inactive_images if ann.inactive_images[n]]
    stray = [n for n in nouns_with_images if n not in ann.nouns]
    if stray:
        log.warning("inactive_images of nouns outside 'nouns' are not used: %s", stray)
        nouns_with_images = [n for n in nouns_with_images if n in ann.nouns]

    def trajectory_for(motion: str, rng: np.random.Generator) -> tuple[np.ndarray | None, Any]:
        got = demos.pick(motion, rng)
        if got is None:
            no_demo[motion] = no_demo.get(motion, 0) + 1
            return None, None
        return got[1], got[0]

    def problem(kind: str, message: str) -> None:
        if strict:
            cls = MissingFramesError if kind == "frames" else DatasetError
            raise cls(message + " (run without --strict to import the rest and report this)")
        log.info("import: %s", message)

    counter = 0
    with ds.DatasetWriter(out, commit_every=256) as writer:
        for key, split in (("train_clips", "train"), ("test_clips", "test")):
            entries = getattr(ann, key)
            if max_clips:
                entries = entries[:max_clips]
            for i, e in enumerate(entries):
                counter += 1
                label = f"{key}[{i}]"
                verb, noun = e["verb_name"], e["noun_name"]
                motion = motion_for(verb, noun)
                if motion is None:
                    no_motion.append({"entry": label, "verb": verb, "noun": noun})
                    problem("motion", f"{label}: ({verb}, {noun}) has no Table I motion")
                    continue
                ids = clip_frame_ids(e, sample_rate)
                paths = [frame_path(base, str(e["v_id"]), f) for f in ids]
                absent = [str(p.relative_to(base)) for p in paths if not p.is_file()]
                if absent or not paths:
                    missing.append({"entry": label, "frames": absent})
                    problem(
                        "frames",
                        f"{label}: {len(absent)} of {len(paths)} frames missing: "
                        + ", ".join(absent[:5])
                        + (" ..." if len(absent) > 5 else ""),
                    )
                    continue
                chosen = [paths[k] for k in frame_indices(len(paths), frames)]
                bad_frame = _unreadable_frame(chosen)
                if bad_frame is not None:
                    unreadable.append({"entry": label, "reason": bad_frame})
                    problem("read", f"{label}: {bad_frame}")
                    continue
                rng = np.random.default_rng([int(seed), counter])
                positive = negative = neg_noun = None
                pos_ref: Any = None
                try:
                    if ann.inactive_images.get(noun):
                        items = ann.inactive_images[noun]
                        k = int(rng.integers(len(items)))
                        positive = _crop(base, items[k], expand)
                        pos_ref = {"v_id": items[k]["v_id"], "f_id": items[k]["f_id"]}
                        others = [n for n in nouns_with_images if n != noun]
                        if others:
                            neg_noun = others[int(rng.integers(len(others)))]
                            neg_items = ann.inactive_images[neg_noun]
                            negative = _crop(
                                base, neg_items[int(rng.integers(len(neg_items)))], expand
                            )
                    else:
                        no_inactive.append({"entry": label, "noun": noun})
                except (OSError, DatasetFormatError) as exc:
                    unreadable.append({"entry": label, "reason": str(exc)})
                    problem("read", f"{label}: inactive image unreadable ({exc})")
                    continue
                traj, demo_k = trajectory_for(motion, rng)
                if traj is None and positive is None:
                    unreadable.append(
                        {"entry": label, "reason": "no inactive image and no demonstration"}
                    )
                    problem("read", f"{label}: neither an inactive image nor a demonstration")
                    continue
                writer.add(
                    ds.Sample(
                        id=f"{split}-clip{i:05d}",
                        split=split,
                        action=verb,
                        object=noun,
                        motion=motion,
                        negative_object=neg_noun,
                        source="epic-hotspots",
                        meta={
                            "v_id": e["v_id"],
                            "start": e["start"],
                            "stop": e["stop"],
                            "frame_ids": [ids[k] for k in frame_indices(len(ids), frames)],
                            "inactive": pos_ref,
                            "demonstration": demo_k,
                        },
                    ),
                    clip_files=chosen,
                    positive=positive,
                    negative=negative,
                    trajectory=traj,
                )
                imported[key] += 1
                with_traj[key] += traj is not None
        for key, split in (("train_images", "train"), ("test_images", "test")):
            for i, e in enumerate(getattr(ann, key)):
                counter += 1
                label = f"{key}[{i}]"
                verb = e["verb_name"]
                name_ = _image_name(e)
                noun = e.get("noun_name") or _noun_from_name(name_, ann.inactive_images)
                if noun is None:
                    no_object.append({"entry": label, "image": name_})
                    problem("object", f"{label}: image {name_!r} has no noun; add 'noun'")
                    continue
                motion = motion_for(verb, noun)
                if motion is None:
                    no_motion.append({"entry": label, "verb": verb, "noun": noun})
                    problem("motion", f"{label}: ({verb}, {noun}) has no Table I motion")
                    continue
                path = _find_image(base, name_)
                try:
                    if path is None:
                        raise OSError(f"images/{name_} not found")
                    img = _open_rgb(path)
                except OSError as exc:
                    unreadable.append({"entry": label, "reason": str(exc)})
                    problem("read", f"{label}: {exc}")
                    continue
                heat = hotspots_heatmap(e["points"], e["shape"])
                h, w = img.shape[:2]
                pts = np.asarray(e["points"], dtype=np.float64).reshape(-1, 2)
                sy, sx = 1.0, 1.0
                if heat.shape != (h, w):
                    from predictor.metrics import resize_bilinear

                    sy, sx = h / heat.shape[0], w / heat.shape[1]
                    heat = resize_bilinear(heat.astype(np.float64), (h, w))
                    heat = heat / heat.sum() if heat.sum() > 0 else heat
                rows = np.clip((pts[:, 1].astype(int) * sy).astype(int), 0, h - 1)
                cols = np.clip((pts[:, 0].astype(int) * sx).astype(int), 0, w - 1)
                fix = np.unique(np.stack([rows, cols], 1), axis=0) if len(pts) else None
                rng = np.random.default_rng([int(seed), counter])
                traj, demo_k = trajectory_for(motion, rng)
                writer.add(
                    ds.Sample(
                        id=f"{split}-img{i:05d}",
                        split=split,
                        action=verb,
                        object=noun,
                        motion=motion,
                        source="epic-hotspots",
                        meta={"image": name_, "demonstration": demo_k},
                    ),
                    positive=img,
                    heatmap=heat,
                    fixations=fix,
                    trajectory=traj,
                )
                imported[key] += 1
                with_traj[key] += traj is not None
    report = ImportReport(
        out=out_name,
        imported=imported,
        with_trajectory={k: int(v) for k, v in with_traj.items()},
        no_motion=no_motion,
        missing_frames=missing,
        no_demonstration=no_demo,
        unreadable=unreadable,
        no_object=no_object,
        no_inactive_image=no_inactive,
        demonstrations={m: int(a.shape[0]) for m, a in demos.by_motion.items()},
    )
    atomic_write_text(Path(out) / REPORT_FILE, json.dumps(report.to_json(), indent=1) + "\n")
    return report
