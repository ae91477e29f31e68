"""The exception tree of :mod:`predictor`: every error names the input and the fix."""

from __future__ import annotations

__all__ = [
    "AmbiguousCommandError",
    "DatasetError",
    "DatasetFormatError",
    "DuplicateSampleError",
    "EmptyHeatmapError",
    "ExtractionError",
    "HandBoxesError",
    "HandDetectorUnavailableError",
    "IntrinsicsMismatchError",
    "InvalidBoxError",
    "InvalidIntrinsicsError",
    "InvalidPixelError",
    "InvalidPredictionError",
    "MetricInputError",
    "MissingDataError",
    "MotionFileError",
    "NoValidCentresError",
    "NoValidDepthError",
    "NonPositiveFocalLengthError",
    "PredictionError",
    "PredictionFileError",
    "RecordingError",
    "TemplateParameterError",
    "UndistortionError",
    "UnknownWordError",
    "VocabularyError",
]


class PredictionError(Exception):
    """Base of every error raised by :mod:`predictor`."""


# --- data set (predictor.dataset, predictor.synthetic) ---------------------------------------


class DatasetError(PredictionError):
    """A data set folder, one of its samples or one of its files is wrong (see the message)."""


class DatasetFormatError(DatasetError):
    """``dataset.json`` or a ``samples.jsonl`` line breaks the ``irmt.dataset/1`` schema."""


class MissingDataError(DatasetError):
    """A file a sample refers to is absent or unreadable; the message names the sample and path."""


class DuplicateSampleError(DatasetError):
    """A sample id that the data set already holds was appended again."""


# --- metrics (predictor.metrics) --------------------------------------------------------------


class MetricInputError(PredictionError):
    """A metric received maps or trajectories of the wrong shape, or values it cannot score."""


# --- camera, region, extraction (predictor.camera, .region, .extraction, .recordings) ------------


class InvalidIntrinsicsError(PredictionError):
    """Camera intrinsics are malformed: a size, a distortion model or its coefficients."""


class NonPositiveFocalLengthError(InvalidIntrinsicsError):
    """A focal length (fx or fy) is zero or negative; the message names the value."""


class InvalidPixelError(PredictionError):
    """A pixel, a point or a depth given to the camera model has the wrong shape or value."""


class UndistortionError(PredictionError):
    """A distortion polynomial cannot be inverted at a pixel (beyond its fold)."""


class NoValidDepthError(PredictionError):
    """No valid depth in the window around a pixel; the message names the pixel and window."""


class EmptyHeatmapError(PredictionError):
    """A heatmap has no positive value (all zero), or holds NaN, so it marks no region."""


class InvalidBoxError(PredictionError):
    """A detection or crop box is malformed (x2 <= x1, non-finite, wrong shape)."""


class ExtractionError(PredictionError):
    """Trajectory extraction from a recording failed (see the subclasses)."""


class RecordingError(ExtractionError):
    """A recording (folder of PNGs or .npz) is missing, unreadable or inconsistent."""


class HandBoxesError(ExtractionError):
    """A hand-box file is malformed, or names frames the recording does not have."""


class IntrinsicsMismatchError(ExtractionError):
    """The intrinsics' image size does not match the recording's frames."""


class NoValidCentresError(ExtractionError):
    """Too few box centres survive the noise removal for the filter and resampling."""


class HandDetectorUnavailableError(ExtractionError):
    """No hand detector is installed here; the message says how to give boxes instead."""


# --- commands, predictions, templates (predictor.command, .prediction, .templates) ---------


class UnknownWordError(PredictionError):
    """A command word (or motion / object name) is not in the vocabulary.

    Attributes: ``word`` (the offending word), ``suggestions`` (closest known words, best
    first, possibly empty), ``kind`` ("word", "motion", "object", ...).
    """

    def __init__(
        self,
        word: str,
        suggestions: list[str] | tuple[str, ...] = (),
        *,
        kind: str = "word",
        text: str | None = None,
        hint: str = "",
    ) -> None:
        self.word = word
        self.suggestions = tuple(suggestions)
        self.kind = kind
        where = f" in {text!r}" if text is not None and text != word else ""
        close = (
            f"; closest known: {', '.join(repr(s) for s in self.suggestions)}"
            if self.suggestions
            else "; no known word is close"
        )
        super().__init__(f"unknown {kind} {word!r}{where}{close}{hint}")


class AmbiguousCommandError(PredictionError):
    """A command names no object, several motions, or an action/object pair no motion covers."""


class InvalidPredictionError(PredictionError):
    """A prediction's trajectory, heatmap, crop box or image size is malformed (see message)."""


class PredictionFileError(PredictionError):
    """A prediction file is unreadable, not JSON, or of another schema version."""


class TemplateParameterError(PredictionError):
    """A motion template parameter is unknown for that motion or out of its range."""


class VocabularyError(PredictionError):
    """A motion definition is malformed or clashes with one the vocabulary already has."""


class MotionFileError(VocabularyError):
    """A user motion file is unreadable or breaks the ``irmt.motion/1`` schema."""
