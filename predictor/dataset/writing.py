"""Writing a data set: creating it, and appending samples atomically under its lock."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from predictor.atomic import atomic_write, atomic_write_bytes
from predictor.dataset.arrays import check_fixations, check_heatmap, check_trajectory, read_png
from predictor.dataset.reading import check_sample_labels, iter_samples, load_info
from predictor.dataset.schema import (
    FRAME_SUFFIXES,
    LOCK_FILE,
    PATH_FIELDS,
    SAMPLES_FILE,
    Sample,
)
from predictor.errors import (
    DatasetError,
    DatasetFormatError,
    DuplicateSampleError,
    MissingDataError,
)

try:  # POSIX advisory locks; on other systems writers are not serialised between processes.
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["DatasetWriter", "append_sample"]

logger = logging.getLogger(__package__)


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    atomic_write_bytes(path, data)


def _atomic_write(path: Path, writer: Any) -> None:
    """Write through ``writer(file_object)`` to a temp file next to ``path``, then replace."""

    def through_file(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            writer(fh)

    atomic_write(path, through_file)


def _as_rgb(image: Any, where: str) -> np.ndarray:
    """An (H, W, 3) uint8 array from an array or a PIL image."""
    if hasattr(image, "convert") and hasattr(image, "size"):  # PIL image
        image = np.asarray(image.convert("RGB"))
    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise DatasetFormatError(f"{where}: expected an (H, W, 3) RGB image, got {arr.shape}")
    if arr.dtype != np.uint8:
        if not np.issubdtype(arr.dtype, np.integer) or arr.min() < 0 or arr.max() > 255:
            raise DatasetFormatError(
                f"{where}: expected uint8 values 0-255, got dtype {arr.dtype}; convert with "
                "(img * 255).round().astype(np.uint8) if it is a float image in [0, 1]"
            )
        arr = arr.astype(np.uint8)
    return arr


def _save_png(path: Path, rgb: np.ndarray, compress_level: int) -> None:
    img = Image.fromarray(rgb)
    _atomic_write(path, lambda fh: img.save(fh, format="PNG", compress_level=compress_level))


def _save_npy(path: Path, arr: np.ndarray) -> None:
    _atomic_write(path, lambda fh: np.save(fh, arr, allow_pickle=False))


@contextlib.contextmanager
def _locked(root: Path) -> Iterator[None]:
    if fcntl is None:  # pragma: no cover
        yield
        return
    fd = os.open(root / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


class DatasetWriter:
    """Appends many samples to a data set, atomically in groups (bulk form of
    :func:`append_sample`).

    Use as a context manager; it holds the data set's lock while open. :meth:`add` writes a
    sample's files at once; the samples' lines go into ``samples.jsonl`` together at
    :meth:`commit`, called every ``commit_every`` samples and on a clean exit. If the block
    raises, the files of the uncommitted samples are removed and ``samples.jsonl`` keeps what
    was committed before.

    Example::

        with DatasetWriter(folder) as w:
            for ...:
                w.add(sample, trajectory=J, positive=img, ...)
    """

    def __init__(
        self,
        folder: str | os.PathLike[str],
        *,
        commit_every: int = 256,
        png_compress_level: int = 1,
    ) -> None:
        self.root = Path(folder)
        self.info = load_info(self.root)
        self.commit_every = max(1, int(commit_every))
        self.png_compress_level = int(png_compress_level)
        self._pending: list[Sample] = []
        self._pending_files: list[Path] = []
        self._ids: set[str] = set()
        self._used: set[str] = set()  # relative paths the stored and queued samples refer to
        self._lock: contextlib.AbstractContextManager[None] | None = None
        self.committed = 0

    def __enter__(self) -> DatasetWriter:
        self._lock = _locked(self.root)
        self._lock.__enter__()
        try:
            existing = [s for _, s in iter_samples(self.root)]
            self._ids = {s.id for s in existing}
            self._used = {getattr(s, k) for s in existing for k in PATH_FIELDS} - {None}
        except BaseException:
            self._release()
            raise
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        try:
            if exc_type is None:
                self.commit()
            else:
                self._rollback()
        finally:
            self._release()

    def _release(self) -> None:
        if self._lock is not None:
            lock, self._lock = self._lock, None
            lock.__exit__(None, None, None)

    def add(
        self,
        sample: Sample,
        *,
        trajectory: np.ndarray | None = None,
        clip: np.ndarray | Sequence[Any] | None = None,
        positive: Any = None,
        negative: Any = None,
        heatmap: np.ndarray | None = None,
        fixations: np.ndarray | None = None,
        clip_files: Sequence[str | os.PathLike[str]] | None = None,
    ) -> Sample:
        """Write the given data for ``sample`` and queue its line; return the sample as stored.

        Each data argument, when given, is written to the sample's path for it (or, when that
        path is ``None``, to the default layout ``trajectories/<id>.npy``, ``clips/<id>/``,
        ``images/<id>_pos.png``, ``images/<id>_neg.png``, ``regions/<id>_heatmap.npy``,
        ``regions/<id>_fixations.npy``). A path set in ``sample`` without data must name a
        file already in the folder.

        Args:
            sample: Labels, split, id (and optionally paths). ``num_frames`` is set from
                ``clip``.
            trajectory: (31, 3) [m], interaction frame, J[0] = 0.
            clip: (T, H, W, 3) uint8, or a sequence of T RGB arrays / PIL images;
                T must equal the data set's ``frames``.
            positive, negative: (H, W, 3) uint8 arrays or PIL images.
            heatmap: (H, W) float >= 0, the positive image's size.
            fixations: (K, 2) int (row, col) inside the positive image.
            clip_files: Instead of ``clip``, T encoded PNG / JPEG frame files, copied
                byte for byte (no re-encoding) as ``frame_0000.jpg`` ... in this order.

        Raises:
            DuplicateSampleError: The id is already in the data set (or queued).
            DatasetFormatError: Wrong shapes, or labels outside the vocabulary.
            MissingDataError: A path given without data names no file.
        """
        if self._lock is None:
            raise DatasetError("DatasetWriter.add called outside its 'with' block")
        sid = sample.id
        where = f"sample {sid!r}"
        if sid in self._ids:
            raise DuplicateSampleError(
                f"{where} is already in {self.root / SAMPLES_FILE}; choose a new id"
            )
        # validate everything before writing anything
        updates: dict[str, Any] = {}
        traj = None if trajectory is None else check_trajectory(trajectory, f"{where}: trajectory")
        pos = None if positive is None else _as_rgb(positive, f"{where}: positive")
        neg = None if negative is None else _as_rgb(negative, f"{where}: negative")
        frames = self._checked_clip(clip, clip_files, where, updates)
        hm, fx = self._checked_region(sample, pos, heatmap, fixations, where)
        jobs = self._jobs(
            sample,
            (
                ("trajectory", traj),
                ("clip", frames),
                ("positive", pos),
                ("negative", neg),
                ("heatmap", None if hm is None else hm.astype(np.float32)),
                ("fixations", fx),
            ),
            updates,
        )
        stored = replace(sample, **updates) if updates else sample
        stored.check_complete()
        check_sample_labels(stored, self.info, where)
        self._check_paths(stored, jobs, where)
        # write (on failure, remove this sample's files; queued samples stay queued)
        written = self._write(jobs, clip_files is not None)
        self._pending_files.extend(written)
        self._used.update(getattr(stored, k) for k in PATH_FIELDS if getattr(stored, k))
        self._pending.append(stored)
        self._ids.add(sid)
        if len(self._pending) >= self.commit_every:
            self.commit()
        return stored

    def _checked_clip(
        self,
        clip: np.ndarray | Sequence[Any] | None,
        clip_files: Sequence[str | os.PathLike[str]] | None,
        where: str,
        updates: dict[str, Any],
    ) -> Any:
        """The clip's checked frames (arrays, or the files to copy); sets ``num_frames``."""
        frames: Any = None
        if clip is not None and clip_files is not None:
            raise DatasetError(f"{where}: give clip or clip_files, not both")
        if clip_files is not None:
            files = [Path(f) for f in clip_files]
            if len(files) != self.info.frames:
                raise DatasetFormatError(
                    f"{where}: clip_files has {len(files)} frames, the data set's clips have "
                    f"{self.info.frames} (dataset.json 'frames')"
                )
            bad = [str(f) for f in files if f.suffix.lower() not in FRAME_SUFFIXES]
            absent = [str(f) for f in files if not f.is_file()]
            if bad or absent:
                raise MissingDataError(
                    f"{where}: clip_files must be existing PNG/JPEG files; not an image name: "
                    f"{bad[:3]}, missing: {absent[:3]}"
                )
            frames = files
            updates["num_frames"] = len(files)
        if clip is not None:
            frames = [_as_rgb(f, f"{where}: clip frame {i}") for i, f in enumerate(clip)]
            if len(frames) != self.info.frames:
                raise DatasetFormatError(
                    f"{where}: clip has {len(frames)} frames, the data set's clips have "
                    f"{self.info.frames} (dataset.json 'frames')"
                )
            if len({f.shape for f in frames}) != 1:
                raise DatasetFormatError(f"{where}: clip frames differ in size")
            updates["num_frames"] = len(frames)
        return frames

    def _checked_region(
        self,
        sample: Sample,
        pos: np.ndarray | None,
        heatmap: np.ndarray | None,
        fixations: np.ndarray | None,
        where: str,
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The heatmap and fixations, checked against the positive image's (H, W)."""
        pos_hw = pos.shape[:2] if pos is not None else None
        if (
            pos_hw is None
            and sample.positive is not None
            and (heatmap is not None or fixations is not None)
        ):
            pos_hw = read_png(self.root, sample.positive, sample, "positive").shape[:2]
        hm = None if heatmap is None else check_heatmap(heatmap, f"{where}: heatmap", pos_hw)
        fx = (
            None if fixations is None else check_fixations(fixations, f"{where}: fixations", pos_hw)
        )
        return hm, fx

    def _jobs(
        self, sample: Sample, data: Sequence[tuple[str, Any]], updates: dict[str, Any]
    ) -> list[tuple[str, Path, Any]]:
        """(key, path, data) of each file to write: the sample's path for it, or the default
        layout's; the chosen relative paths go into ``updates``."""
        sid = sample.id
        defaults = {
            "trajectory": f"trajectories/{sid}.npy",
            "clip": f"clips/{sid}",
            "positive": f"images/{sid}_pos.png",
            "negative": f"images/{sid}_neg.png",
            "heatmap": f"regions/{sid}_heatmap.npy",
            "fixations": f"regions/{sid}_fixations.npy",
        }
        jobs: list[tuple[str, Path, Any]] = []
        for key, value in data:
            if value is not None:
                rel = getattr(sample, key) or defaults[key]
                updates[key] = rel
                jobs.append((key, self.root / rel, value))
        return jobs

    def _check_paths(self, stored: Sample, jobs: list[tuple[str, Path, Any]], where: str) -> None:
        """No file to write belongs to another sample; every path given without data exists."""
        written_keys = {k for k, _, _ in jobs}
        for key, path, _ in jobs:
            rel = path.relative_to(self.root).as_posix()
            if rel in self._used:
                raise DatasetError(
                    f"{where}: {key} path {rel!r} already belongs to another sample; leave "
                    f"sample.{key} None (the writer picks a path from the id) or choose a new one"
                )
        for key in PATH_FIELDS:
            rel = getattr(stored, key)
            if rel is None or key in written_keys:
                continue
            path = self.root / rel
            if not (path.is_dir() if key == "clip" else path.is_file()):
                raise MissingDataError(
                    f"{where}: {key} {rel!r} was given without data and is not in {self.root}; "
                    f"pass {key}=... to write it, or copy the file there first"
                )

    def _write(self, jobs: list[tuple[str, Path, Any]], copy_clip: bool) -> list[Path]:
        """Write the files; on failure remove those written and raise."""
        written: list[Path] = []
        try:
            for key, path, data in jobs:
                if key == "clip" and copy_clip:
                    self._copy_clip(path, data)
                elif key == "clip":
                    self._write_clip(path, data)
                elif key in ("positive", "negative"):
                    _save_png(path, data, self.png_compress_level)
                else:
                    _save_npy(path, data)
                written.append(path)
        except BaseException:
            _remove(written)
            raise
        return written

    def _write_clip(self, path: Path, frames: list[np.ndarray]) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".tmp-{path.name}-"))
        try:
            for i, f in enumerate(frames):
                Image.fromarray(f).save(
                    tmp / f"frame_{i:04d}.png", format="PNG", compress_level=self.png_compress_level
                )
            if path.exists():  # an orphan left by an earlier failed run (no line refers to it)
                logger.debug("replacing orphan clip folder %s", path)
                shutil.rmtree(path)
            os.replace(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _copy_clip(self, path: Path, files: list[Path]) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".tmp-{path.name}-"))
        try:
            for i, f in enumerate(files):
                suffix = ".png" if f.suffix.lower() == ".png" else ".jpg"
                shutil.copyfile(f, tmp / f"frame_{i:04d}{suffix}")
            if path.exists():
                shutil.rmtree(path)
            os.replace(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def commit(self) -> None:
        """Append the queued samples' lines to ``samples.jsonl`` (one atomic replace)."""
        if not self._pending:
            return
        path = self.root / SAMPLES_FILE
        try:
            old = path.read_bytes() if path.exists() else b""
            if old and not old.endswith(b"\n"):
                old += b"\n"
            new = "".join(
                json.dumps(s.to_json(), separators=(",", ":")) + "\n" for s in self._pending
            ).encode()
            _atomic_write_bytes(path, old + new)
        except BaseException:
            self._rollback()
            raise
        self.committed += len(self._pending)
        self._pending.clear()
        self._pending_files.clear()

    def _rollback(self) -> None:
        for s in self._pending:
            self._ids.discard(s.id)
            self._used.difference_update(getattr(s, k) for k in PATH_FIELDS)
        _remove(self._pending_files)
        if self._pending:
            logger.info("rolled back %d uncommitted samples in %s", len(self._pending), self.root)
        self._pending.clear()
        self._pending_files.clear()


def _remove(paths: list[Path]) -> None:
    for p in paths:
        try:
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink()
        except OSError:
            logger.warning("could not remove %s after a failed append", p)


def append_sample(
    folder: str | os.PathLike[str],
    sample: Sample,
    *,
    trajectory: np.ndarray | None = None,
    clip: np.ndarray | Sequence[Any] | None = None,
    positive: Any = None,
    negative: Any = None,
    heatmap: np.ndarray | None = None,
    fixations: np.ndarray | None = None,
    clip_files: Sequence[str | os.PathLike[str]] | None = None,
) -> Sample:
    """Write one sample's files and append its line to ``samples.jsonl``, atomically.

    The arguments are those of :meth:`DatasetWriter.add`. Either the sample is fully stored
    (files and line) or, on any error, nothing of it is (files written are removed,
    ``samples.jsonl`` is unchanged). Rewrites ``samples.jsonl`` once: for thousands of samples
    use :class:`DatasetWriter`.

    Returns:
        The sample as stored (paths and ``num_frames`` filled in).
    """
    with DatasetWriter(folder, commit_every=1) as writer:
        return writer.add(
            sample,
            trajectory=trajectory,
            clip=clip,
            positive=positive,
            negative=negative,
            heatmap=heatmap,
            fixations=fixations,
            clip_files=clip_files,
        )
