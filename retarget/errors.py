"""The exception tree of :mod:`retarget`: every error names the input and the fix."""

from __future__ import annotations

__all__ = ["PlanningError"]


class PlanningError(Exception):
    """Base of every error raised by :mod:`retarget`."""
