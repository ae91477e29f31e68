"""The on-disk format of an Epic-kitchens-tra-like data set (schema ``irmt.dataset/1``).

A data set is a folder::

    <folder>/
        dataset.json          # schema, name, nominal image size, clip length, label vocabulary
        samples.jsonl         # one sample a line (JSON object), see :class:`Sample`
        clips/<id>/frame_0000.png ... frame_<T-1>.png
        images/<id>_pos.png   # static image of the object the clip acts on (positive)
        images/<id>_neg.png   # static image of an object of another category (negative)
        trajectories/<id>.npy # (31, 3) float64 [m], interaction frame, relative to its first point
        regions/<id>_heatmap.npy    # (H, W) float32 >= 0, ground-truth interaction region
        regions/<id>_fixations.npy  # (K, 2) int64 (row, col) pixels of the positive image
        .lock                 # advisory lock file used by writers (may be absent)

Paths inside ``samples.jsonl`` are relative to the folder, with ``/`` separators; the layout
above is what :func:`append_sample` writes, but any relative path inside the folder is valid.
``docs/dataset-format.md`` is the full description.

Writing is atomic: every file is written to a temporary name in its own folder and moved into
place with :func:`os.replace` (a clip's frame folder is renamed whole), and only then is the
sample's line added to ``samples.jsonl``, itself by rewriting the file to a temporary name and
replacing it, under an advisory lock. A failure at any point leaves ``samples.jsonl`` as it was
and removes the files written for the failed samples. (Atomic against errors and killed
processes; nothing is fsync'ed, so a power loss may lose the last appends.)

This module is torch-free; the torch ``Dataset`` wrapper lives in ``predictor/net/``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath
from types import MappingProxyType
from typing import Any

import numpy as np

from predictor.atomic import atomic_write, atomic_write_bytes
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

__all__ = [
    "DATASET_FILE",
    "FRAME_SUFFIXES",
    "SAMPLES_FILE",
    "SCHEMA",
    "SPLITS",
    "TRAJECTORY_POINTS",
    "DatasetInfo",
    "DatasetWriter",
    "Sample",
    "append_sample",
    "create_dataset",
    "fixation_map",
    "load_clip",
    "load_fixations",
    "load_heatmap",
    "load_image",
    "load_info",
    "load_negative",
    "load_positive",
    "load_samples",
    "load_trajectory",
    "verify_dataset",
]

logger = logging.getLogger(__name__)

SCHEMA = "irmt.dataset/1"
DATASET_FILE = "dataset.json"
SAMPLES_FILE = "samples.jsonl"
LOCK_FILE = ".lock"
SPLITS = ("train", "val", "test")
TRAJECTORY_POINTS = 31
_TRAJECTORY_START_TOL = 1e-3  # [m]; J[0] must be the origin (as predictor.prediction)
_ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,127}$")
FRAME_SUFFIXES = (".png", ".jpg", ".jpeg")
_PATH_FIELDS = ("trajectory", "clip", "positive", "negative", "heatmap", "fixations")
_SAMPLE_KEYS = (
    "id",
    "split",
    "action",
    "object",
    "motion",
    "trajectory",
    "clip",
    "num_frames",
    "positive",
    "negative",
    "negative_object",
    "heatmap",
    "fixations",
    "source",
    "meta",
)


# --------------------------------------------------------------------------------------------
# types


@dataclass(frozen=True)
class DatasetInfo:
    """The contents of ``dataset.json``.

    Attributes:
        name: Free name of the data set.
        image_size: Nominal (height, width) [px] of the static images and clip frames. The
            synthetic generator writes exactly this size; real data may differ per sample and
            consumers resize.
        frames: Number of frames T of every clip [frames] (the paper: 16).
        actions, objects, motions: The label vocabulary in index order (Table I names). A
            classifier's output k means ``actions[k]`` (resp. objects, motions).
        trajectory_points: Points M of every trajectory (31).
        description: Free text.
        meta: Free JSON-able extras (the generator records its seed and version here).
        schema: Always ``"irmt.dataset/1"``.
    """

    name: str
    image_size: tuple[int, int]
    frames: int
    actions: tuple[str, ...]
    objects: tuple[str, ...]
    motions: tuple[str, ...]
    trajectory_points: int = TRAJECTORY_POINTS
    description: str = ""
    meta: Mapping[str, Any] = field(default_factory=dict, hash=False)
    schema: str = SCHEMA

    def __post_init__(self) -> None:
        size = tuple(int(v) for v in self.image_size)
        if len(size) != 2 or min(size) < 1:
            raise DatasetFormatError(
                f"image_size must be (height, width) with positive integers, got "
                f"{self.image_size!r}"
            )
        object.__setattr__(self, "image_size", size)
        if int(self.frames) < 1:
            raise DatasetFormatError(f"frames must be a positive integer, got {self.frames!r}")
        object.__setattr__(self, "frames", int(self.frames))
        if int(self.trajectory_points) != TRAJECTORY_POINTS:
            raise DatasetFormatError(
                f"trajectory_points must be {TRAJECTORY_POINTS} in schema {SCHEMA}, got "
                f"{self.trajectory_points!r}"
            )
        for key in ("actions", "objects", "motions"):
            names = tuple(getattr(self, key))
            if not names or not all(isinstance(n, str) and n for n in names):
                raise DatasetFormatError(
                    f"vocab {key!r} must be a non-empty list of non-empty strings, got {names!r}"
                )
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise DatasetFormatError(f"vocab {key!r} repeats {dup}; list each name once")
            object.__setattr__(self, key, names)
        if self.schema != SCHEMA:
            raise DatasetFormatError(
                f"unsupported schema {self.schema!r}; this reader knows {SCHEMA!r}"
            )
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    def to_json(self) -> dict[str, Any]:
        """The JSON object written to ``dataset.json``."""
        return {
            "schema": self.schema,
            "name": self.name,
            "description": self.description,
            "image_size": list(self.image_size),
            "frames": self.frames,
            "trajectory_points": self.trajectory_points,
            "vocab": {
                "actions": list(self.actions),
                "objects": list(self.objects),
                "motions": list(self.motions),
            },
            "meta": dict(self.meta),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], where: str = DATASET_FILE) -> DatasetInfo:
        """Parse the object of ``dataset.json``; ``where`` names the file in errors."""
        if not isinstance(data, Mapping):
            raise DatasetFormatError(f"{where}: expected a JSON object, got {type(data).__name__}")
        if data.get("schema") != SCHEMA:
            raise DatasetFormatError(
                f"{where}: schema is {data.get('schema')!r}, expected {SCHEMA!r}"
            )
        try:
            vocab = data["vocab"]
            return cls(
                name=str(data.get("name", "")),
                image_size=tuple(data["image_size"]),
                frames=data["frames"],
                actions=tuple(vocab["actions"]),
                objects=tuple(vocab["objects"]),
                motions=tuple(vocab["motions"]),
                trajectory_points=data.get("trajectory_points", TRAJECTORY_POINTS),
                description=str(data.get("description", "")),
                meta=dict(data.get("meta") or {}),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise DatasetFormatError(
                f"{where}: missing or malformed field ({exc!r}); required: schema, image_size "
                f"[h, w], frames, vocab {{actions, objects, motions}}"
            ) from exc
        except DatasetFormatError as exc:
            raise DatasetFormatError(f"{where}: {exc}") from exc


@dataclass(frozen=True)
class Sample:
    """One line of ``samples.jsonl``: labels and the relative paths of a sample's files.

    Every path is relative to the data set folder (``/`` separators) or ``None`` when the sample
    lacks that part. A sample holds at least a trajectory or a positive image: samples from
    demonstration extraction (Section IV.B) carry only a trajectory; samples from an
    Epic-kitchens-like region annotation may lack one.

    Attributes:
        id: Unique name, ``[A-Za-z0-9][A-Za-z0-9_.-]*`` (used in file names).
        split: ``"train"``, ``"val"`` or ``"test"``.
        action, object, motion: Table I names (verb, noun, motion category).
        trajectory: ``.npy`` of shape (31, 3) float [m] in the interaction frame (x from the
            robot towards the object, z up, y = z × x), relative to its first point (J[0] = 0).
        clip: Folder of ``num_frames`` PNG or JPEG frames (RGB), read in file-name order.
        num_frames: Frame count T of ``clip`` (``None`` when there is no clip).
        positive: PNG (RGB) of the static object the clip acts on.
        negative: PNG (RGB) of a static object of category ``negative_object``.
        negative_object: Object label of the negative image (another category than ``object``).
        heatmap: ``.npy`` (H, W) float >= 0 in the positive image's pixels: the ground-truth
            interaction region as a density (any scale; metrics normalise).
        fixations: ``.npy`` (K, 2) integer (row, col) pixels of the positive image: the points
            annotated as interaction region (AUC-Judd's fixations).
        source: Where the sample comes from (``"synthetic"``, ``"extraction"``, ...).
        meta: Free JSON-able extras (the generator records the drawn parameters here).
    """

    id: str
    split: str
    action: str
    object: str
    motion: str
    trajectory: str | None = None
    clip: str | None = None
    num_frames: int | None = None
    positive: str | None = None
    negative: str | None = None
    negative_object: str | None = None
    heatmap: str | None = None
    fixations: str | None = None
    source: str = ""
    meta: Mapping[str, Any] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not _ID_RE.match(self.id):
            raise DatasetFormatError(
                f"sample id {self.id!r} is not valid: use 1-128 characters of letters, digits, "
                "'_', '.', '-', starting with a letter or digit"
            )
        where = f"sample {self.id!r}"
        if self.split not in SPLITS:
            raise DatasetFormatError(f"{where}: split {self.split!r} is not one of {SPLITS}")
        for key in ("action", "object", "motion"):
            value = getattr(self, key)
            if not isinstance(value, str) or not value:
                raise DatasetFormatError(f"{where}: {key} must be a non-empty string")
        for key in _PATH_FIELDS:
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, _check_relpath(value, f"{where}: {key}"))
        if self.negative_object is not None and self.negative_object == self.object:
            raise DatasetFormatError(
                f"{where}: negative_object {self.negative_object!r} equals object; a negative "
                "image shows an object of another category"
            )
        if self.num_frames is not None:
            if (
                isinstance(self.num_frames, bool)
                or not isinstance(self.num_frames, (int, np.integer))
                or self.num_frames < 1
            ):
                raise DatasetFormatError(
                    f"{where}: a clip needs num_frames, a positive integer (got "
                    f"{self.num_frames!r})"
                )
            object.__setattr__(self, "num_frames", int(self.num_frames))
        object.__setattr__(self, "source", str(self.source))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    def check_complete(self) -> None:
        """Check the rules between fields that a stored sample obeys (a sample handed to
        :func:`append_sample` may omit paths that the call fills in).

        Raises:
            DatasetFormatError: No trajectory and no positive image; a negative image without
                ``negative_object`` (or the reverse); a region ground truth without a positive
                image; a clip without ``num_frames``.
        """
        where = f"sample {self.id!r}"
        if self.trajectory is None and self.positive is None:
            raise DatasetFormatError(
                f"{where}: has neither a trajectory nor a positive image; give at least one"
            )
        if (self.negative is None) != (self.negative_object is None):
            raise DatasetFormatError(
                f"{where}: negative and negative_object go together (got negative="
                f"{self.negative!r}, negative_object={self.negative_object!r})"
            )
        if (self.heatmap is not None or self.fixations is not None) and self.positive is None:
            raise DatasetFormatError(
                f"{where}: a region ground truth (heatmap/fixations) needs the positive image "
                "it is drawn on"
            )
        if (self.clip is None) != (self.num_frames is None):
            raise DatasetFormatError(
                f"{where}: clip and num_frames go together (got clip={self.clip!r}, "
                f"num_frames={self.num_frames!r})"
            )

    def to_json(self) -> dict[str, Any]:
        """The JSON object of this sample's line (keys in a fixed order)."""
        out: dict[str, Any] = {k: getattr(self, k) for k in _SAMPLE_KEYS}
        out["meta"] = dict(self.meta)
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any], where: str = "sample") -> Sample:
        """Parse one line's object; ``where`` (file and line) prefixes error messages."""
        if not isinstance(data, Mapping):
            raise DatasetFormatError(f"{where}: expected a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(_SAMPLE_KEYS))
        if unknown:
            raise DatasetFormatError(
                f"{where}: unknown keys {unknown}; schema {SCHEMA} knows {list(_SAMPLE_KEYS)} "
                "(put extras under 'meta')"
            )
        missing = [k for k in ("id", "split", "action", "object", "motion") if k not in data]
        if missing:
            raise DatasetFormatError(f"{where}: missing keys {missing}")
        kwargs = dict(data)
        kwargs["meta"] = dict(kwargs.get("meta") or {})
        kwargs["source"] = kwargs.get("source") or ""
        try:
            sample = cls(**kwargs)
            sample.check_complete()
            return sample
        except DatasetFormatError as exc:
            raise DatasetFormatError(f"{where}: {exc}") from exc

    @property
    def has_images(self) -> bool:
        """Whether the sample has a positive image (image samples vs trajectory-only ones)."""
        return self.positive is not None


def _check_relpath(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise DatasetFormatError(f"{where}: path must be a non-empty string, got {value!r}")
    p = PurePosixPath(value)
    if "\\" in value or p.is_absolute() or ".." in p.parts or value.startswith("~"):
        raise DatasetFormatError(
            f"{where}: path {value!r} must be relative to the data set folder, with '/' "
            "separators and no '..'"
        )
    return p.as_posix()


# --------------------------------------------------------------------------------------------
# creating and reading


def create_dataset(
    folder: str | os.PathLike[str],
    *,
    image_size: tuple[int, int],
    frames: int = 16,
    actions: Sequence[str] | None = None,
    objects: Sequence[str] | None = None,
    motions: Sequence[str] | None = None,
    name: str = "",
    description: str = "",
    meta: Mapping[str, Any] | None = None,
    exist_ok: bool = False,
) -> DatasetInfo:
    """Create an empty data set in ``folder`` (made if absent): ``dataset.json`` and an empty
    ``samples.jsonl``.

    Args:
        folder: The data set folder.
        image_size: Nominal (height, width) [px] of images and frames.
        frames: Frames T of every clip.
        actions, objects, motions: The vocabulary in index order; ``None`` takes Table I's
            actions and motions and the 31 objects of :data:`predictor.vocabulary.DATA_OBJECTS`.
        name, description, meta: Recorded in ``dataset.json``.
        exist_ok: If the folder already holds a data set, return its info instead of raising
            (its ``dataset.json`` is left untouched, whatever the arguments say).

    Raises:
        DatasetError: The folder already holds a data set and ``exist_ok`` is false.
    """
    root = Path(folder)
    info_path = root / DATASET_FILE
    if info_path.exists():
        if exist_ok:
            return load_info(root)
        raise DatasetError(
            f"{info_path} already exists; append to it with append_sample, pick another folder, "
            "or pass exist_ok=True"
        )
    if actions is None or objects is None or motions is None:
        default = _default_vocab()
        actions = default[0] if actions is None else actions
        objects = default[1] if objects is None else objects
        motions = default[2] if motions is None else motions
    info = DatasetInfo(
        name=name,
        image_size=tuple(image_size),  # type: ignore[arg-type]
        frames=frames,
        actions=tuple(actions),
        objects=tuple(objects),
        motions=tuple(motions),
        description=description,
        meta=dict(meta or {}),
    )
    root.mkdir(parents=True, exist_ok=True)
    samples_path = root / SAMPLES_FILE
    if not samples_path.exists():
        _atomic_write_bytes(samples_path, b"")
    _atomic_write_bytes(info_path, (json.dumps(info.to_json(), indent=2) + "\n").encode())
    logger.info("created data set %s (%s)", root, SCHEMA)
    return info


def _default_vocab() -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """The Table I vocabulary (actions, objects, motions) from :mod:`predictor.vocabulary`."""
    from predictor import vocabulary

    return vocabulary.ACTIONS, vocabulary.DATA_OBJECTS, vocabulary.MOTIONS


def load_info(folder: str | os.PathLike[str]) -> DatasetInfo:
    """Read ``dataset.json`` of the data set in ``folder``.

    Raises:
        MissingDataError: No ``dataset.json`` there.
        DatasetFormatError: It is not valid ``irmt.dataset/1``.
    """
    path = Path(folder) / DATASET_FILE
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise MissingDataError(
            f"{path} not found: {folder} is not a data set (create one with create_dataset or "
            "predictor.synthetic.generate_dataset)"
        ) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DatasetFormatError(f"{path}: not valid JSON ({exc})") from exc
    return DatasetInfo.from_json(data, where=str(path))


def load_samples(
    folder: str | os.PathLike[str],
    split: str | None = None,
    *,
    check_labels: bool = True,
    check_files: bool = False,
) -> list[Sample]:
    """Read the samples of the data set in ``folder``, in file order.

    Args:
        folder: The data set folder.
        split: Keep only this split (``"train"``, ``"val"``, ``"test"``); ``None`` keeps all.
        check_labels: Check labels against the vocabulary of ``dataset.json``.
        check_files: Check that every referenced file (and clip folder) exists. Shapes are
            checked when loading, or all at once by :func:`verify_dataset`.

    Raises:
        MissingDataError: No ``samples.jsonl``, or (``check_files``) a referenced file is absent;
            the message names the sample and the path.
        DatasetFormatError: A line is not a valid sample (the message gives the line number),
            or two lines share an id.
    """
    if split is not None and split not in SPLITS:
        raise DatasetError(f"split {split!r} is not one of {SPLITS}")
    root = Path(folder)
    info = load_info(root) if check_labels else None
    samples = list(_iter_samples(root))
    seen: dict[str, int] = {}
    for lineno, sample in samples:
        if sample.id in seen:
            raise DatasetFormatError(
                f"{root / SAMPLES_FILE}:{lineno}: id {sample.id!r} already used on line "
                f"{seen[sample.id]}"
            )
        seen[sample.id] = lineno
        if info is not None:
            _check_labels(sample, info, f"{root / SAMPLES_FILE}:{lineno}")
        if check_files:
            _check_files_exist(root, sample)
    return [s for _, s in samples if split is None or s.split == split]


def _iter_samples(root: Path) -> Iterator[tuple[int, Sample]]:
    path = root / SAMPLES_FILE
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise MissingDataError(
            f"{path} not found: {root} is not a data set (create one with create_dataset)"
        ) from exc
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{path}:{lineno}"
        try:
            data = json.loads(line)
        except json.JSONDecodeError as exc:
            raise DatasetFormatError(f"{where}: not valid JSON ({exc})") from exc
        yield lineno, Sample.from_json(data, where=where)


def _check_labels(sample: Sample, info: DatasetInfo, where: str) -> None:
    for key, names in (
        ("action", info.actions),
        ("object", info.objects),
        ("motion", info.motions),
        ("negative_object", info.objects),
    ):
        value = getattr(sample, key)
        if value is not None and value not in names:
            raise DatasetFormatError(
                f"{where}: sample {sample.id!r} has {key} {value!r}, which is not in the data "
                f"set's vocabulary (dataset.json vocab: {list(names)})"
            )
    if sample.num_frames is not None and sample.num_frames != info.frames:
        raise DatasetFormatError(
            f"{where}: sample {sample.id!r} has a clip of {sample.num_frames} frames; the data "
            f"set's clips have {info.frames} (dataset.json 'frames')"
        )


def _check_files_exist(root: Path, sample: Sample) -> None:
    for key in _PATH_FIELDS:
        rel = getattr(sample, key)
        if rel is None:
            continue
        path = root / rel
        ok = path.is_dir() if key == "clip" else path.is_file()
        if not ok:
            raise MissingDataError(
                f"sample {sample.id!r}: {key} {rel!r} not found in {root} (expected a "
                f"{'folder of PNG frames' if key == 'clip' else 'file'})"
            )


# --------------------------------------------------------------------------------------------
# loading one sample's data (numpy arrays)


def _require(sample: Sample, key: str) -> str:
    rel = getattr(sample, key)
    if rel is None:
        raise MissingDataError(
            f"sample {sample.id!r} has no {key} (it is a "
            f"{'trajectory-only' if sample.positive is None else 'partial'} sample); check "
            f"sample.{key} is not None before loading it"
        )
    return rel


def _read_png(root: Path, rel: str, sample: Sample, key: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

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


def _read_npy(root: Path, rel: str, sample: Sample, key: str) -> np.ndarray:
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
    arr = _read_npy(root, rel, sample, "trajectory")
    return _check_trajectory(arr, f"sample {sample.id!r}: trajectory {rel!r}")


def _check_trajectory(arr: Any, where: str) -> np.ndarray:
    traj = np.asarray(arr)
    if traj.shape != (TRAJECTORY_POINTS, 3) or not np.issubdtype(traj.dtype, np.number):
        raise DatasetFormatError(
            f"{where}: expected a ({TRAJECTORY_POINTS}, 3) numeric array [m], got shape "
            f"{traj.shape} dtype {traj.dtype}"
        )
    traj = traj.astype(np.float64)
    if not np.all(np.isfinite(traj)):
        raise DatasetFormatError(f"{where}: holds NaN or inf")
    if np.max(np.abs(traj[0])) > _TRAJECTORY_START_TOL:
        raise DatasetFormatError(
            f"{where}: first point is {traj[0].tolist()}, expected [0, 0, 0]; store the "
            "trajectory relative to its first point (J - J[0])"
        )
    return traj


def load_image(folder: str | os.PathLike[str], sample: Sample, which: str) -> np.ndarray:
    """The sample's ``"positive"`` or ``"negative"`` static image, (H, W, 3) uint8 RGB."""
    if which not in ("positive", "negative"):
        raise DatasetError(f"which must be 'positive' or 'negative', got {which!r}")
    return _read_png(Path(folder), _require(sample, which), sample, which)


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
    frames = [_read_png(root, f"{rel}/{n}", sample, "clip frame") for n in names]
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
    arr = _read_npy(root, rel, sample, "heatmap")
    return _check_heatmap(arr, f"sample {sample.id!r}: heatmap {rel!r}")


def _check_heatmap(arr: Any, where: str, shape: tuple[int, int] | None = None) -> np.ndarray:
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
    arr = _read_npy(root, rel, sample, "fixations")
    return _check_fixations(arr, f"sample {sample.id!r}: fixations {rel!r}")


def _check_fixations(arr: Any, where: str, shape: tuple[int, int] | None = None) -> np.ndarray:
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
    pts = _check_fixations(points, "fixation points", tuple(shape))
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
                _check_heatmap(
                    _read_npy(root, s.heatmap, s, "heatmap"),
                    f"sample {s.id!r}: heatmap {s.heatmap!r}",
                    hw,
                )
            if s.fixations is not None:
                _check_fixations(
                    _read_npy(root, s.fixations, s, "fixations"),
                    f"sample {s.id!r}: fixations {s.fixations!r}",
                    hw,
                )
    return len(samples)


# --------------------------------------------------------------------------------------------
# writing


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
    from PIL import Image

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
            existing = [s for _, s in _iter_samples(self.root)]
            self._ids = {s.id for s in existing}
            self._used = {getattr(s, k) for s in existing for k in _PATH_FIELDS} - {None}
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
        jobs: list[tuple[str, Path, Any]] = []
        traj = None if trajectory is None else _check_trajectory(trajectory, f"{where}: trajectory")
        pos = None if positive is None else _as_rgb(positive, f"{where}: positive")
        neg = None if negative is None else _as_rgb(negative, f"{where}: negative")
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
        pos_hw = pos.shape[:2] if pos is not None else None
        if (
            pos_hw is None
            and sample.positive is not None
            and (heatmap is not None or fixations is not None)
        ):
            pos_hw = _read_png(self.root, sample.positive, sample, "positive").shape[:2]
        hm = None if heatmap is None else _check_heatmap(heatmap, f"{where}: heatmap", pos_hw)
        fx = (
            None
            if fixations is None
            else _check_fixations(fixations, f"{where}: fixations", pos_hw)
        )
        defaults = {
            "trajectory": f"trajectories/{sid}.npy",
            "clip": f"clips/{sid}",
            "positive": f"images/{sid}_pos.png",
            "negative": f"images/{sid}_neg.png",
            "heatmap": f"regions/{sid}_heatmap.npy",
            "fixations": f"regions/{sid}_fixations.npy",
        }
        for key, data in (
            ("trajectory", traj),
            ("clip", frames),
            ("positive", pos),
            ("negative", neg),
            ("heatmap", None if hm is None else hm.astype(np.float32)),
            ("fixations", fx),
        ):
            if data is not None:
                rel = getattr(sample, key) or defaults[key]
                updates[key] = rel
                jobs.append((key, self.root / rel, data))
        stored = replace(sample, **updates) if updates else sample
        stored.check_complete()
        _check_labels(stored, self.info, where)
        written_keys = {k for k, _, _ in jobs}
        for key, path, _ in jobs:
            rel = path.relative_to(self.root).as_posix()
            if rel in self._used:
                raise DatasetError(
                    f"{where}: {key} path {rel!r} already belongs to another sample; leave "
                    f"sample.{key} None (the writer picks a path from the id) or choose a new one"
                )
        for key in _PATH_FIELDS:
            rel = getattr(stored, key)
            if rel is None or key in written_keys:
                continue
            path = self.root / rel
            if not (path.is_dir() if key == "clip" else path.is_file()):
                raise MissingDataError(
                    f"{where}: {key} {rel!r} was given without data and is not in {self.root}; "
                    f"pass {key}=... to write it, or copy the file there first"
                )
        # write (on failure, remove this sample's files; queued samples stay queued)
        written: list[Path] = []
        try:
            for key, path, data in jobs:
                if key == "clip" and clip_files is not None:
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
        self._pending_files.extend(written)
        self._used.update(getattr(stored, k) for k in _PATH_FIELDS if getattr(stored, k))
        self._pending.append(stored)
        self._ids.add(sid)
        if len(self._pending) >= self.commit_every:
            self.commit()
        return stored

    def _write_clip(self, path: Path, frames: list[np.ndarray]) -> None:
        from PIL import Image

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
            self._used.difference_update(getattr(s, k) for k in _PATH_FIELDS)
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
