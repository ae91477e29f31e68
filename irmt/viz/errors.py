"""The errors of :mod:`irmt.viz`: each names the plan file (or robot) and the fix."""

from __future__ import annotations

from retarget.errors import PlanningError

__all__ = ["PlanInputError", "PlanRobotError", "StudyInputError", "VizError"]


class VizError(PlanningError):
    """Base of every error raised by :mod:`irmt.viz`."""


class PlanInputError(VizError):
    """A plan file that cannot be read, is not JSON, or is not an ``irmt.plan/1`` plan."""


class PlanRobotError(VizError):
    """The robot a plan names cannot be loaded (URDF gone, wrong tool frame, ...)."""


class StudyInputError(VizError):
    """A study folder without ``results.csv``, or a CSV that is not a study's results."""
