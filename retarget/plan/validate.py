"""Argument checks of the public planning API, so that a wrong type gets a :class:`PlanningError`
naming the argument (not a ``TypeError`` from deep inside numpy), and a trajectory no arm could
follow is refused before the IK spends its time on it.

Used by :class:`retarget.plan.pipeline.Placement`, :class:`retarget.plan.pipeline.PlanOptions` and
:func:`retarget.plan.pipeline.plan_interaction`.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from retarget.errors import PlanningError, WaypointError

__all__ = [
    "ApiArgumentError",
    "TrajectoryBeyondReachError",
    "chain_length",
    "check_number",
    "check_placement",
    "check_plan_inputs",
    "check_plan_options",
]


class ApiArgumentError(PlanningError, TypeError):
    """A public function or type got an argument of the wrong type (the message names it)."""


class TrajectoryBeyondReachError(WaypointError):
    """A trajectory spans more than any posture of the arm can: refused before the IK runs."""


def check_number(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a float, or :class:`ApiArgumentError` naming ``name`` (bools and strings
    are refused: ``"0.6"`` is not a distance)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        u = f" [{unit}]" if unit else ""
        raise ApiArgumentError(
            f"{name}: expected a number{u}, got {type(value).__name__} {value!r}"
        )
    return float(value)


def check_placement(p: Any) -> None:
    """Types of a :class:`~retarget.plan.pipeline.Placement`'s fields (values are checked by it)."""
    for field, unit in (("distance", "m"), ("height", "m"), ("bearing", "rad")):
        check_number(getattr(p, field), f"Placement({field}=...)", unit)
    if not isinstance(p.anchor, str):
        raise ApiArgumentError(
            f"Placement(anchor=...): expected 'object' or 'start', got {p.anchor!r}"
        )


def check_plan_options(o: Any) -> None:
    """Types of a :class:`~retarget.plan.pipeline.PlanOptions`' fields (values are checked by it)."""
    from retarget.ik import IkOptions
    from retarget.timing.options import TimingOptions

    if isinstance(o.points, bool) or not isinstance(o.points, numbers.Integral):
        raise ApiArgumentError(
            f"PlanOptions(points=...): expected one of 32, 16, 8, 4, got {o.points!r}"
        )
    check_number(o.speed, "PlanOptions(speed=...)", "-")
    check_number(o.rate_hz, "PlanOptions(rate_hz=...)", "Hz")
    check_number(o.region_threshold, "PlanOptions(region_threshold=...)", "-")
    if not isinstance(o.approach, (bool, np.bool_)):
        raise ApiArgumentError(
            f"PlanOptions(approach=...): expected True or False, got {o.approach!r}"
        )
    if not isinstance(o.region_method, str):
        raise ApiArgumentError(
            f"PlanOptions(region_method=...): expected 'box' or 'peak', got {o.region_method!r}"
        )
    if not isinstance(o.ik, IkOptions):
        raise ApiArgumentError(
            f"PlanOptions(ik=...): expected a retarget.ik.IkOptions, got {type(o.ik).__name__}"
        )
    if o.timing is not None and not isinstance(o.timing, TimingOptions):
        raise ApiArgumentError(
            f"PlanOptions(timing=...): expected a retarget.timing.toppra.TimingOptions or None, got"
            f" {type(o.timing).__name__}"
        )


def chain_length(robot: Any) -> float:
    """[m] An upper bound of the arm's reach from its first joint: the sum of the distances
    between consecutive joint origins plus the tool frame's offset (no posture reaches
    farther; a prismatic joint adds its travel, an unbounded one makes it ``inf``). Cheap: no
    sampling."""
    model = robot.model
    total = 0.0
    for j in range(2, model.njoints):
        total += float(np.linalg.norm(model.jointPlacements[j].translation))
    for j in range(1, model.njoints):  # a prismatic joint adds its travel
        joint = model.joints[j]
        if "Prismatic" in joint.shortname() or joint.shortname().startswith("JointModelP"):
            i = joint.idx_q
            lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
            total += float(max(abs(lo), abs(hi)))
    frame = model.frames[robot.tool_frame_id]
    # the tool frame's placement in its parent joint, through any chain of fixed frames
    total += float(np.linalg.norm(frame.placement.translation))
    return total


def _trajectory_extent(trajectory: np.ndarray) -> float:
    """[m] The largest distance between two points of the 32 interaction points (0 and J)."""
    pts = np.vstack([np.zeros((1, 3)), np.asarray(trajectory, float)])
    diff = pts[:, None, :] - pts[None, :, :]
    return float(np.sqrt((diff**2).sum(axis=-1)).max())


def check_plan_inputs(robot: Any, prediction: Any, scene: Any, options: Any) -> None:
    """:func:`~retarget.plan.pipeline.plan_interaction`'s arguments: types, then the trajectory's extent
    against the arm (:class:`TrajectoryBeyondReachError`: two points of the trajectory farther
    apart than twice :func:`chain_length` can never both be reached)."""
    from predictor.prediction import Prediction
    from retarget.place.scene import Scene
    from retarget.plan.pipeline import Placement, PlanOptions
    from robots import Robot

    if not isinstance(robot, Robot):
        raise ApiArgumentError(
            f"plan_interaction(robot=...): expected a robots.Robot (robots.load_robot('panda')),"
            f" got {type(robot).__name__}"
            + (": load it first with robots.load_robot(name)" if isinstance(robot, str) else "")
        )
    if not isinstance(prediction, Prediction):
        raise ApiArgumentError(
            f"plan_interaction(prediction=...): expected a predictor.Prediction (e.g."
            f" predictor.template_prediction('pull open drawer')), got {type(prediction).__name__}"
        )
    if scene is not None and not isinstance(scene, (Scene, Placement)):
        raise ApiArgumentError(
            f"plan_interaction(scene=...): expected a retarget.Scene, a retarget.Placement or"
            f" None, got {type(scene).__name__}"
        )
    if options is not None and not isinstance(options, PlanOptions):
        raise ApiArgumentError(
            f"plan_interaction(options=...): expected a retarget.PlanOptions or None, got"
            f" {type(options).__name__}"
        )
    extent = _trajectory_extent(prediction.trajectory)
    bound = 2.0 * chain_length(robot)
    if math.isfinite(bound) and extent > bound + 1e-9:
        raise TrajectoryBeyondReachError(
            f"the prediction's trajectory spans {extent:.3g} m, more than {robot.name!r} can"
            f" cover in any posture ({bound:.3g} m, twice its chain length): no plan could"
            " follow it. Check the trajectory's units (metres) and source"
        )
