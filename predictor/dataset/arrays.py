"""Loading one sample's data as numpy arrays, with their checks, and verifying a data set."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, UnidentifiedImageError

from predictor.dataset.reading import load_samples
from predictor.dataset.schema import FRAME_SUFFIXES, TRAJECTORY_POINTS, TRAJECTORY_START_TOL, Sample
from predictor.errors import DatasetError, DatasetFormatError, MissingDataError

__all__ = [
    "check_fixations",
    "check_heatmap",
    "check_trajectory",
    "fixation_map",
    "load_clip",
    "load_fixations",
    "load_heatmap",
    "load_image",
    "load_negative",
    "load_positive",
    "load_trajectory",
    "read_npy",
    "read_png",
    "verify_dataset",
]


def _require(sample: Sample, key: str) -> str:
    rel = getattr(sample, key)
    if rel is None:
        raise MissingDataError(
            f"sample {sample.id!r} has no {key} (it is a "
            f"{'trajectory-only' if sample.positive is None else 'partial'} sample); check "
            f"sample.{key} is not None before loading it"
        )
    return rel


def read_png(root: Path, rel: str, sample: Sample, key: str) -> np.ndarray:
    path = root / rel
    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
    except FileNotFoundError as exc:
        raise MissingDataError(f"sample {sample.id!r}: {key} {rel!r} not found in {root}") from exc
    except (OSError, UnidentifiedImageError) as exc:
        raise MissingDataError(
            f"sample {sample.id!r}: {key} {rel!r} in {root} is not a readable image ({exc})"
        ) from exc


def read_npy(root: Path, rel: str, sample: Sample, key: str) -> np.ndarray:
    path = root / rel
    try:
        return np.load(path, allow_pickle=False)
    except FileNotFoundError as exc:
        raise MissingDataError(f"sample {sample.id!r}: {key} {rel!r} not found in {root}") from exc
    except (OSError, ValueError) as exc:
        raise MissingDataError(
            f"sample {sample.id!r}: {key} {rel!r} in {root} is not a readable .npy ({exc})"
        ) from exc


def load_trajectory(folder: str | os.PathLike[str], sample: Sample) -> np.ndarray:
    """The sample's trajectory J, (31, 3) float64 [m], interaction frame, J[0] = 0.

    Raises:
        MissingDataError: The sample has no trajectory or its file is absent/unreadable.
        DatasetFormatError: Wrong shape, non-finite values, or J[0] is not the origin.
    """
    root = Path(folder)
    rel = _require(sample, "trajectory")
    arr = read_npy(root, rel, sample, "trajectory")
    return check_trajectory(arr, f"sample {sample.id!r}: trajectory {rel!r}")


def check_trajectory(arr: Any, where: str) -> np.ndarray:
    traj = np.asarray(arr)
    if traj.shape != (TRAJECTORY_POINTS, 3) or not np.issubdtype(traj.dtype, np.number):
        raise DatasetFormatError(
            f"{where}: expected a ({TRAJECTORY_POINTS}, 3) numeric array [m], got shape "
            f"{traj.shape} dtype {traj.dtype}"
        )
    traj = traj.astype(np.float64)
    if not np.all(np.isfinite(traj)):
        raise DatasetFormatError(f"{where}: holds NaN or inf")
    if np.max(np.abs(traj[0])) > TRAJECTORY_START_TOL:
        raise DatasetFormatError(
            f"{where}: first point is {traj[0].tolist()}, expected [0, 0, 0]; store the "
            "trajectory relative to its first point (J - J[0])"
        )
    return traj


def load_image(folder: str | os.PathLike[str], sample: Sample, which: str) -> np.ndarray:
    """The sample's ``"positive"`` or ``"negative"`` static image, (H, W, 3) uint8 RGB."""
    if which not in ("positive", "negative"):
        raise DatasetError(f"which must be 'positive' or 'negative', got {which!r}")
    return read_png(Path(folder), _require(sample, which), sample, which)


def load_positive(folder: str | os.PathLike[str], sample: Sample) -> np.ndarray:
    """The positive static image, (H, W, 3) uint8 RGB."""
    return load_image(folder, sample, "positive")


def load_negative(folder: str | os.PathLike[str], sample: Sample) -> np.ndarray:
    """The negative static image (object ``sample.negative_object``), (H, W, 3) uint8 RGB."""
    return load_image(folder, sample, "negative")


def load_clip(folder: str | os.PathLike[str], sample: Sample) -> np.ndarray:
    """The clip's frames (PNG or JPEG) in file-name order, (T, H, W, 3) uint8 RGB.

    Raises:
        MissingDataError: No clip, folder absent, or a frame unreadable.
        DatasetFormatError: The folder holds another number of PNGs than ``num_frames``, or
            frames of different sizes.
    """
    root = Path(folder)
    rel = _require(sample, "clip")
    path = root / rel
    if not path.is_dir():
        raise MissingDataError(f"sample {sample.id!r}: clip folder {rel!r} not found in {root}")
    names = sorted(p.name for p in path.iterdir() if p.suffix.lower() in FRAME_SUFFIXES)
    if len(names) != sample.num_frames:
        raise DatasetFormatError(
            f"sample {sample.id!r}: clip folder {rel!r} holds {len(names)} PNG/JPEG frames, "
            f"num_frames says {sample.num_frames}"
        )
    frames = [read_png(root, f"{rel}/{n}", sample, "clip frame") for n in names]
    shapes = {f.shape for f in frames}
    if len(shapes) != 1:
        raise DatasetFormatError(
            f"sample {sample.id!r}: clip {rel!r} mixes frame sizes {sorted(shapes)}"
        )
    return np.stack(frames)


def load_heatmap(folder: str | os.PathLike[str], sample: Sample) -> np.ndarray:
    """The ground-truth region heatmap, (H, W) float64 >= 0 in the positive image's pixels."""
    root = Path(folder)
    rel = _require(sample, "heatmap")
    arr = read_npy(root, rel, sample, "heatmap")
    return check_heatmap(arr, f"sample {sample.id!r}: heatmap {rel!r}")


def check_heatmap(arr: Any, where: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    hm = np.asarray(arr)
    if hm.ndim != 2 or not np.issubdtype(hm.dtype, np.number) or hm.size == 0:
        raise DatasetFormatError(
            f"{where}: expected a non-empty (H, W) numeric array, got shape {hm.shape} "
            f"dtype {hm.dtype}"
        )
    hm = hm.astype(np.float64)
    if not np.all(np.isfinite(hm)) or hm.min() < 0:
        raise DatasetFormatError(f"{where}: values must be finite and >= 0")
    if shape is not None and hm.shape != tuple(shape):
        raise DatasetFormatError(
            f"{where}: shape {hm.shape} differs from the positive image's (H, W) = {shape}"
        )
    return hm


def load_fixations(folder: str | os.PathLike[str], sample: Sample) -> np.ndarray:
    """The annotated region points, (K, 2) int64 (row, col) pixels of the positive image."""
    root = Path(folder)
    rel = _require(sample, "fixations")
    arr = read_npy(root, rel, sample, "fixations")
    return check_fixations(arr, f"sample {sample.id!r}: fixations {rel!r}")


def check_fixations(arr: Any, where: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    pts = np.asarray(arr)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise DatasetFormatError(
            f"{where}: expected a (K, 2) array of (row, col) pixels with K >= 1, got shape "
            f"{pts.shape}"
        )
    if not np.issubdtype(pts.dtype, np.integer):
        if not np.all(np.isfinite(pts)) or not np.array_equal(pts, np.round(pts)):
            raise DatasetFormatError(f"{where}: (row, col) must be integer pixels")
    pts = pts.astype(np.int64)
    if pts.min() < 0 or (
        shape is not None and (pts[:, 0].max() >= shape[0] or pts[:, 1].max() >= shape[1])
    ):
        raise DatasetFormatError(
            f"{where}: points must lie inside the positive image"
            + (f" (H, W) = {shape}" if shape is not None else "")
        )
    return pts


def fixation_map(points: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """A binary (H, W) fixation map (1 at each (row, col) of ``points``), as AUC-Judd takes."""
    pts = check_fixations(points, "fixation points", tuple(shape))
    out = np.zeros(tuple(shape), dtype=np.float64)
    out[pts[:, 0], pts[:, 1]] = 1.0
    return out


def verify_dataset(folder: str | os.PathLike[str]) -> int:
    """Load every file of every sample and check shapes; return the number of samples.

    Checks, beyond :func:`load_samples`: trajectories (31, 3) with J[0] = 0, clips of
    ``num_frames`` frames of one size, heatmaps of the positive image's (H, W), fixations inside
    it. Raises the first problem found (:class:`MissingDataError` or :class:`DatasetFormatError`,
    naming the sample and the path).
    """
    root = Path(folder)
    samples = load_samples(root, check_files=True)
    for s in samples:
        if s.trajectory is not None:
            load_trajectory(root, s)
        if s.clip is not None:
            load_clip(root, s)
        if s.negative is not None:
            load_negative(root, s)
        if s.positive is not None:
            hw = load_positive(root, s).shape[:2]
            if s.heatmap is not None:
                check_heatmap(
                    read_npy(root, s.heatmap, s, "heatmap"),
                    f"sample {s.id!r}: heatmap {s.heatmap!r}",
                    hw,
                )
            if s.fixations is not None:
                check_fixations(
                    read_npy(root, s.fixations, s, "fixations"),
                    f"sample {s.id!r}: fixations {s.fixations!r}",
                    hw,
                )
    return len(samples)
