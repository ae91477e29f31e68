"""The exception tree of :mod:`predictor`: every error names the input and the fix."""

from __future__ import annotations

__all__ = ["PredictionError"]


class PredictionError(Exception):
    """Base of every error raised by :mod:`predictor`."""
