"""The ``irmt.dataset/1`` schema: file names, splits, ``dataset.json`` and a sample's line."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import PurePosixPath
from types import MappingProxyType
from typing import Any

import numpy as np

from predictor.errors import DatasetFormatError

__all__ = [
    "DATASET_FILE",
    "FRAME_SUFFIXES",
    "LOCK_FILE",
    "PATH_FIELDS",
    "SAMPLES_FILE",
    "SAMPLE_KEYS",
    "SCHEMA",
    "SPLITS",
    "TRAJECTORY_POINTS",
    "TRAJECTORY_START_TOL",
    "DatasetInfo",
    "Sample",
]

SCHEMA = "irmt.dataset/1"
DATASET_FILE = "dataset.json"
SAMPLES_FILE = "samples.jsonl"
LOCK_FILE = ".lock"
SPLITS = ("train", "val", "test")
TRAJECTORY_POINTS = 31
TRAJECTORY_START_TOL = 1e-3  # [m]; J[0] must be the origin (as predictor.prediction)
ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,127}$")
FRAME_SUFFIXES = (".png", ".jpg", ".jpeg")
PATH_FIELDS = ("trajectory", "clip", "positive", "negative", "heatmap", "fixations")
SAMPLE_KEYS = (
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
        if not isinstance(self.id, str) or not ID_RE.match(self.id):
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
        for key in PATH_FIELDS:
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
        out: dict[str, Any] = {k: getattr(self, k) for k in SAMPLE_KEYS}
        out["meta"] = dict(self.meta)
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any], where: str = "sample") -> Sample:
        """Parse one line's object; ``where`` (file and line) prefixes error messages."""
        if not isinstance(data, Mapping):
            raise DatasetFormatError(f"{where}: expected a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(SAMPLE_KEYS))
        if unknown:
            raise DatasetFormatError(
                f"{where}: unknown keys {unknown}; schema {SCHEMA} knows {list(SAMPLE_KEYS)} "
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
