"""The result of IK along a path: :class:`JointPath` and its per-waypoint diagnostics."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin

__all__ = ["FailureReason", "JointPath"]


class FailureReason(str, Enum):  # noqa: UP042 (StrEnum needs Python 3.11)
    """Why a waypoint was not reached (the value is what JSON carries)."""

    #: The error settled at a local minimum away from the target (outside the workspace).
    OUT_OF_REACH = "out_of_reach"
    #: A joint on its position limit blocks the way to the target.
    JOINT_LIMIT = "joint_limit"
    #: The arm is near a singularity and the solver made no progress.
    SINGULAR = "singular"
    #: A joint moved more than ``IkOptions.max_joint_jump`` between consecutive path points.
    JOINT_JUMP = "joint_jump"
    #: The configuration puts two links of the robot in collision.
    SELF_COLLISION = "self_collision"

    def __str__(self) -> str:
        return self.value


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class JointPath:
    """Joint configurations along a Cartesian path, with what was achieved where.

    Per waypoint (W of them, in path order): ``q`` (W, nq) the configuration, ``tool_poses``
    the tool pose it reaches (base frame; where the task leaves an axis free, the orientation
    the solver settled on), ``position_error`` [m] and ``orientation_error`` [rad, the
    rotation on the constrained axes] against the target, ``manipulability`` (Yoshikawa's
    √det(J Jᵀ) of the constrained task Jacobian, [m and rad per rad]), ``joint_margin`` (the
    smallest distance of a limited joint to its limit, [rad or m]; +inf if none),
    ``reached`` (within the tolerances), and ``status`` ("ok" or a :class:`FailureReason`
    value). After a failure the solver carries on from where it stopped, so the later rows are
    its best effort; ``fraction`` = (index of the first failing waypoint) / W, 1.0 when all
    are reached in order.

    ``q_dense`` (D, nq) is the sequence for time-parameterization: the waypoints with the
    Cartesian interpolation steps between them; ``waypoint_index`` (W,) gives each waypoint's
    row in it. ``joint_travel`` [rad] is the summed joint-space distance (Euclidean) along
    ``q_dense`` up to the last waypoint of the reached prefix. ``start`` names the start of
    the kept run: "given", "home", "mid", "random 1", ... (the first pose solved from it), or
    "backward from home", ... (the last pose solved from it, the path tracked in reverse);
    ``starts_tried`` how many distinct starts were tracked; ``iterations`` the QP steps spent
    on the whole search.
    """

    joint_names: tuple[str, ...]
    q: np.ndarray
    tool_poses: tuple[pin.SE3, ...]
    position_error: np.ndarray
    orientation_error: np.ndarray
    manipulability: np.ndarray
    joint_margin: np.ndarray
    reached: np.ndarray
    status: tuple[str, ...]
    q_dense: np.ndarray
    waypoint_index: np.ndarray
    fraction: float
    first_failure: int | None
    failure_reason: FailureReason | None
    failure_detail: str
    joint_travel: float
    start: str
    starts_tried: int
    iterations: int

    def __post_init__(self) -> None:
        for name in (
            "q",
            "position_error",
            "orientation_error",
            "manipulability",
            "joint_margin",
            "reached",
            "q_dense",
            "waypoint_index",
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    @property
    def success(self) -> bool:
        """Every waypoint reached, in order, with no jump or collision."""
        return self.first_failure is None

    @property
    def n_waypoints(self) -> int:
        return int(self.q.shape[0])

    @property
    def reached_count(self) -> int:
        """How many waypoints are reached in order from the first (the executable prefix)."""
        return self.n_waypoints if self.first_failure is None else int(self.first_failure)

    def reached_dense(self) -> np.ndarray:
        """The rows of ``q_dense`` up to the last waypoint of the reached prefix (what a robot
        can execute); the whole of it on success. (D', nq)."""
        if self.first_failure is None:
            return self.q_dense
        if self.first_failure == 0:
            return self.q_dense[:0]
        return self.q_dense[: int(self.waypoint_index[self.first_failure - 1]) + 1]

    def worst_errors(self) -> tuple[float, float]:
        """The largest position [m] and orientation [rad] errors over the reached waypoints."""
        r = self.reached
        if not r.any():
            return float("nan"), float("nan")
        return float(self.position_error[r].max()), float(self.orientation_error[r].max())

    def to_dict(self) -> dict:
        """JSON-ready diagnostics (not the dense sequence). Quaternions are (x, y, z, w)."""
        waypoints = []
        for k in range(self.n_waypoints):
            T = self.tool_poses[k]
            waypoints.append(
                {
                    "q": self.q[k].tolist(),
                    "position": T.translation.tolist(),
                    "quaternion_xyzw": pin.Quaternion(T.rotation).coeffs().tolist(),
                    "position_error_m": float(self.position_error[k]),
                    "orientation_error_rad": float(self.orientation_error[k]),
                    "manipulability": float(self.manipulability[k]),
                    "joint_margin": _num(self.joint_margin[k]),
                    "reached": bool(self.reached[k]),
                    "status": self.status[k],
                }
            )
        return {
            "success": self.success,
            "fraction": self.fraction,
            "first_failure": self.first_failure,
            "failure_reason": None if self.failure_reason is None else self.failure_reason.value,
            "failure_detail": self.failure_detail,
            "joint_names": list(self.joint_names),
            "joint_travel": self.joint_travel,
            "start": self.start,
            "starts_tried": self.starts_tried,
            "iterations": self.iterations,
            "waypoints": waypoints,
        }


def _num(x: float) -> float | None:
    """A JSON-safe float (inf becomes None)."""
    x = float(x)
    return x if np.isfinite(x) else None
