"""The exception tree of :mod:`retarget`: every error names the input and the fix."""

from __future__ import annotations

import numbers
from typing import Any

__all__ = [
    "ApiArgumentError",
    "GraspAxesError",
    "GraspPresetError",
    "IkInputError",
    "InvalidCameraPoseError",
    "InvalidIkOptionError",
    "InvalidTimingOptionError",
    "MissingWristPoseError",
    "NoDepthAtStartError",
    "PlanningError",
    "QpSolverError",
    "SceneError",
    "SceneFileError",
    "TimingError",
    "TimingInfeasibleError",
    "TrajectoryLimitError",
    "UnknownMotionError",
    "WaypointError",
    "check_number",
]


class PlanningError(Exception):
    """Base of every error raised by :mod:`retarget`."""


# --- arguments of the public API (retarget.plan.validate) ----------------------------------


class ApiArgumentError(PlanningError, TypeError):
    """A public function or type got an argument of the wrong type (the message names it)."""


def check_number(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a float, or :class:`ApiArgumentError` naming ``name`` (bools and strings
    are refused: ``"0.6"`` is not a distance)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        u = f" [{unit}]" if unit else ""
        raise ApiArgumentError(
            f"{name}: expected a number{u}, got {type(value).__name__} {value!r}"
        )
    return float(value)


# --- scenes (retarget.place.scene) -----------------------------------------------------------


class SceneError(PlanningError):
    """A scene (camera, pose, depth, image) is malformed or lacks what a step needs."""


class InvalidCameraPoseError(SceneError):
    """A camera pose whose rotation is not a rotation (not orthonormal, or det != +1)."""


class SceneFileError(SceneError):
    """A scene file, or an array file it refers to, is missing or malformed."""


class MissingWristPoseError(SceneError):
    """A wrist-mounted camera's pose was asked for without the wrist's pose."""


class NoDepthAtStartError(SceneError):
    """The scene has no valid depth at the region centre (or no depth image)."""


# --- grasp presets and waypoints (retarget.path.grasp, retarget.path.waypoints) --------------


class GraspPresetError(PlanningError):
    """A grasp preset (built-in file, user override file or dict) is malformed."""


class UnknownMotionError(GraspPresetError):
    """A preset override names a motion that is not in the vocabulary; lists the closest."""


class GraspAxesError(PlanningError):
    """A robot's tool approach / closing axes are not unit, orthogonal (3,) vectors."""


class WaypointError(PlanningError):
    """Waypoints cannot be built from the inputs given (start, trajectory, point count)."""


# --- IK along the path and time-parameterization (retarget.ik, retarget.timing.toppra) -------


class InvalidIkOptionError(PlanningError, ValueError):
    """An ``IkOptions`` field out of its range; the message names the field and the range."""

    def __init__(self, name: str, value: object, expected: str):
        self.name, self.value = name, value
        super().__init__(f"IkOptions.{name}={value!r} is invalid: expected {expected}")


class IkInputError(PlanningError, ValueError):
    """A path, pose or start configuration given to the IK has the wrong shape or type,
    is not finite, or does not fit the robot (the message says which and what was received)."""


class QpSolverError(PlanningError):
    """The QP back end failed on a step (the message names the back end and its exit code)."""


class TimingError(PlanningError):
    """Base of the time-parameterization errors (``retarget.timing.toppra``)."""


class InvalidTimingOptionError(TimingError, ValueError):
    """A ``TimingOptions`` field, or a joint path / limit array given to the timing, is
    malformed (the message names the field, what was received and the expected range)."""


class TimingInfeasibleError(TimingError):
    """TOPP-RA found no time-parameterization within the limits; ``joint`` names the binding
    joint (the one whose velocity or acceleration limit allows the least path speed)."""

    def __init__(self, message: str, joint: str | None = None):
        self.joint = joint
        super().__init__(message)


class TrajectoryLimitError(TimingError):
    """A time-parameterized trajectory broke a limit when resampled (it is never returned);
    the message names the joint, the quantity, the value and the limit."""
