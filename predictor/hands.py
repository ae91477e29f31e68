"""The pluggable hand-detector interface (Section IV.B: "we detect the human hand ... [26]").

A detector is any object with a ``name`` and ``detect(rgb) -> list[(x1, y1, x2, y2, score)]``
(pixel edge coordinates, one tuple per hand found in the ``(H, W, 3)`` uint8 RGB frame).
:func:`detect_hands` runs one over a recording's colour frames and returns
:class:`~predictor.recordings.HandBoxes` for :func:`predictor.extraction.extract_trajectory`.

Register one with :func:`register_detector` (a name and a zero-argument factory) and get it by
name with :func:`get_detector`.

No detector ships here: the candidate that installs from PyPI, MediaPipe's hand landmarker,
does not carry its model inside the package (the ``.task`` file is downloaded separately at
run time, which this project does not do) and pulls ``opencv-contrib-python`` beside our
``opencv-python-headless``. So :func:`get_detector` raises
:class:`~predictor.errors.HandDetectorUnavailableError` saying how to proceed: run any hand
detector you have (100DOH / hand_object_detector, MediaPipe with its model file, a labelling
tool) and give its boxes as a CSV or JSON file (:func:`predictor.recordings.load_hand_boxes`), or
register a wrapper around it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from predictor.errors import HandDetectorUnavailableError, RecordingError
from predictor.recordings import HandBoxes, Recording

__all__ = [
    "HandDetector",
    "available_detectors",
    "detect_hands",
    "get_detector",
    "register_detector",
]

logger = logging.getLogger(__name__)

Box = tuple[float, float, float, float, float]


@runtime_checkable
class HandDetector(Protocol):
    """Finds hands in one RGB frame."""

    name: str

    def detect(self, rgb: np.ndarray) -> Sequence[Box]:
        """Boxes ``(x1, y1, x2, y2, score)`` [px, edge coordinates] of the hands in ``rgb``
        (``(H, W, 3)`` uint8); an empty sequence when there is none."""
        ...


_REGISTRY: dict[str, Callable[[], HandDetector]] = {}

_NO_DETECTOR = (
    "no hand detector is installed here. MediaPipe's hand landmarker needs a model file "
    "downloaded at run time (not shipped in its package), so irmt does not bundle one. Run the "
    "hand detector of your choice on the colour frames and pass its boxes with --boxes FILE "
    "(CSV header frame,x1,y1,x2,y2,score or JSON list of such objects, pixel edge "
    "coordinates, 0-based frames), or register a wrapper with "
    "predictor.hands.register_detector(name, factory)."
)


def register_detector(name: str, factory: Callable[[], HandDetector]) -> None:
    """Make ``factory()`` available as :func:`get_detector(name) <get_detector>`."""
    if not name or not isinstance(name, str):
        raise HandDetectorUnavailableError(
            f"a detector name must be a non-empty string, got {name!r}"
        )
    _REGISTRY[name] = factory


def available_detectors() -> tuple[str, ...]:
    """The names of the registered detectors (none are built in)."""
    return tuple(sorted(_REGISTRY))


def get_detector(name: str | None = None) -> HandDetector:
    """The detector registered as ``name`` (the only one when ``None`` and there is one)."""
    if not _REGISTRY:
        raise HandDetectorUnavailableError(_NO_DETECTOR)
    if name is None:
        if len(_REGISTRY) > 1:
            raise HandDetectorUnavailableError(
                f"several hand detectors are registered ({', '.join(available_detectors())}); "
                "name one"
            )
        name = next(iter(_REGISTRY))
    if name not in _REGISTRY:
        raise HandDetectorUnavailableError(
            f"no hand detector {name!r}; registered: {', '.join(available_detectors()) or 'none'}"
        )
    detector = _REGISTRY[name]()
    if not isinstance(detector, HandDetector):
        raise HandDetectorUnavailableError(
            f"the factory of {name!r} returned {type(detector).__name__}, which has no "
            "name/detect(rgb)"
        )
    return detector


def detect_hands(recording: Recording, detector: HandDetector) -> HandBoxes:
    """Run ``detector`` on every colour frame of ``recording``; all boxes are kept (the
    extraction picks the best-scoring one per frame)."""
    if recording.color is None:
        raise RecordingError(
            f"{recording.source}: no colour frames to detect hands in; add color/*.png to the "
            "recording or give the boxes with --boxes FILE"
        )
    rows: list[list[float]] = []
    for i, frame in enumerate(recording.color):
        for box in detector.detect(np.asarray(frame)):
            if len(box) != 5:
                raise HandDetectorUnavailableError(
                    f"detector {detector.name!r} returned {box!r} on frame {i}; a box is "
                    "(x1, y1, x2, y2, score)"
                )
            rows.append([float(i), *(float(v) for v in box)])
    logger.info("%s found %d hand boxes in %d frames", detector.name, len(rows), recording.n_frames)
    return HandBoxes.from_rows(rows)
