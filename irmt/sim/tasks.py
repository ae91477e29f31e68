"""Task completion, measured from the object's state alone (never from the arm's).

One rule per fixture kind and motion (:data:`RULES` states each in words, the same words
written into ``sim.json`` as ``task_rule``):

- drawer (pull open, push close, any motion on a drawer cabinet): the slide's travel in the
  commanded direction ≥ 80 % of the commanded travel [m]. The commanded travel is the planned
  tool path's own travel along the slide (first to last interaction waypoint, projected on the
  slide by the fixture's ``joint_from_grasp``).
- door (revolute open / close) and tap: the hinge's turn in the commanded direction ≥ 80 % of
  the commanded angle [rad] (the planned path's angle about the hinge).
- cup (take, and any lift of a free body): the body's rise at the end of the interaction
  ≥ min(5 cm, 90 % of the commanded rise) [m] (the template lifts exactly 5 cm), *and* still held:
  in contact with the gripper (or attached), having slipped < 2 cm in the hand.
- bottle (shake): the body's vertical oscillation during the interaction (half its
  peak-to-peak height) ≥ 50 % of the commanded amplitude [m], the commanded amplitude being half
  the peak-to-peak height of the prediction's full 32-point trajectory (so a path too sparse to
  carry the up and down cycles fails).
- bowl (mix): the tool stays inside the rim (horizontal distance to the bowl's axis below the
  rim's inner radius) throughout the interaction, and its turns about the planned circle's centre
  ≥ 90 % of the planned path's turns [turns].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RULES", "TaskOutcome", "commanded_points", "measure_task", "task_rule_for"]

RULES = {
    "drawer_travel": "drawer travel in the commanded direction >= 80 % of the commanded travel [m]",
    "door_angle": "hinge angle in the commanded direction >= 80 % of the commanded angle [rad]",
    "lift_held": "object lifted >= min(5 cm, 90 % of the commanded lift) and still held at the"
    " end of the interaction [m]",
    "oscillation": "vertical oscillation (half peak-to-peak) >= 50 % of the commanded amplitude,"
    " still held at the end [m]",
    "mix_turns": "tool inside the bowl's rim throughout and turns >= 90 % of the commanded turns"
    " [turns]",
}
TRAVEL_FRACTION = 0.8
ANGLE_FRACTION = 0.8
LIFT_REQUIRED = 0.05
LIFT_FRACTION = 0.9
HELD_SLIP = 0.02
OSC_FRACTION = 0.5
TURN_FRACTION = 0.9


@dataclass(frozen=True)
class TaskOutcome:
    """The task's verdict. ``rule``: a key of :data:`RULES`; ``measure`` and ``required`` in
    the rule's ``unit``; ``commanded``: what the plan asked for (same unit); ``detail``: why."""

    completed: bool
    rule: str
    measure: float
    required: float
    commanded: float
    unit: str
    detail: str

    def to_json(self) -> dict:
        return {
            "task_completed": bool(self.completed),
            "task_rule": RULES[self.rule],
            "task_rule_id": self.rule,
            "task_measure": float(self.measure),
            "task_required": float(self.required),
            "task_commanded": float(self.commanded),
            "task_unit": self.unit,
            "task_detail": self.detail,
        }


def task_rule_for(fixture: Any, motion: str) -> str:
    """The rule (key of :data:`RULES`) that judges ``motion`` on ``fixture``."""
    if fixture.kind == "drawer_cabinet":
        return "drawer_travel"
    if fixture.kind in ("door_cupboard", "tap"):
        return "door_angle"
    if fixture.kind == "bowl":
        return "mix_turns"
    if fixture.kind == "bottle" or motion == "shake":
        return "oscillation"
    return "lift_held"


def commanded_points(plan: Mapping[str, Any]) -> np.ndarray:
    """(k, 3) [m] base frame: the planned interaction waypoints (grasp and motion), in order."""
    pts = [w["position"] for w in plan.get("waypoints", ()) if w.get("label") != "pregrasp"]
    return np.asarray(pts, float).reshape(-1, 3)


def _prediction_points(plan: Mapping[str, Any]) -> np.ndarray:
    """(32, 3) [m] base frame: the prediction's full start + J, turned by the bearing."""
    pred = plan.get("prediction") or {}
    j = np.asarray(pred.get("trajectory") or np.zeros((31, 3)), float).reshape(-1, 3)
    pts = np.vstack([np.zeros(3), j])
    b = float(plan.get("bearing", 0.0))
    c, s = math.cos(b), math.sin(b)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(plan["start_point"], float) + pts @ rot.T


def _turns(xy: np.ndarray, centre: np.ndarray) -> float:
    a = np.unwrap(np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0]))
    return float(abs(a[-1] - a[0]) / (2 * math.pi)) if len(a) > 1 else 0.0


def measure_task(
    plan: Mapping[str, Any],
    fixture: Any,
    states: Mapping[str, Any],
) -> TaskOutcome:
    """Judge the task from ``states``: a dict with ``phase`` (n,) names, ``joints`` (joint name ->
    (n,) values), ``bodies`` (free body name -> (n, 3) positions, base frame), ``tool`` (n, 3),
    ``held`` (n,) bool (gripper or attachment on the grasped body), ``slip`` (n,) [m]."""
    motion = str((plan.get("command") or {}).get("motion", ""))
    rule = task_rule_for(fixture, motion)
    phase = np.asarray(states["phase"])
    inter = np.flatnonzero(phase == "interaction")
    if inter.size == 0:
        return TaskOutcome(False, rule, 0.0, 0.0, 0.0, "-", "no interaction phase was executed")
    i0, i1 = int(inter[0]), int(inter[-1])
    if rule in ("drawer_travel", "door_angle"):
        return _joint_task(plan, fixture, states, rule, len(phase) - 1)
    if rule == "lift_held":
        return _lift_task(plan, fixture, states, rule, i1)
    if rule == "oscillation":
        return _oscillation_task(plan, fixture, states, rule, (i0, i1))
    return _mix_task(plan, fixture, states, rule, (i0, i1))


def _joint_task(
    plan: Mapping[str, Any], fixture: Any, states: Mapping[str, Any], rule: str, after: int
) -> TaskOutcome:
    """A drawer's travel [m] or a door's angle [rad] at state ``after`` against the commanded
    one (the task joint between the commanded path's ends)."""
    joint = fixture.task_joint
    pts = commanded_points(plan)
    if plan.get("start_point") is not None:
        # The tool point may sit a grasp depth past the feature
        # (retarget.path.tool.grasp_depth): the motion is measured from the feature
        # itself, where the fixture's joint is 0.
        pts = pts - pts[0] + np.asarray(plan["start_point"], float)
    a = fixture.joint_from_grasp(pts[0])
    b = fixture.joint_from_grasp(pts[-1])
    commanded = float(b - a)
    values = np.asarray(states["joints"][joint], float)
    moved = float(values[after] - values[0])
    frac = TRAVEL_FRACTION if rule == "drawer_travel" else ANGLE_FRACTION
    measure = moved * (1.0 if commanded >= 0 else -1.0)
    required = frac * abs(commanded)
    unit = "m" if rule == "drawer_travel" else "rad"
    ok = abs(commanded) > 1e-6 and measure >= required
    what = "travel" if rule == "drawer_travel" else "angle"
    return TaskOutcome(
        ok,
        rule,
        measure,
        required,
        abs(commanded),
        unit,
        f"{joint}: {what} {measure:.4f} {unit} of {abs(commanded):.4f} commanded "
        f"(needs {required:.4f})",
    )


def _held_at(states: Mapping[str, Any], i: int) -> bool:
    """Held at state ``i``: the grasp on and its slip below :data:`HELD_SLIP`."""
    return bool(np.asarray(states["held"])[i]) and float(np.asarray(states["slip"])[i]) < HELD_SLIP


def _lift_task(
    plan: Mapping[str, Any], fixture: Any, states: Mapping[str, Any], rule: str, i1: int
) -> TaskOutcome:
    """The grasped body's rise [m] by the interaction's end, held there."""
    body = fixture.grasp.body
    z = np.asarray(states["bodies"][body], float)[:, 2]
    pts = commanded_points(plan)
    commanded = float(pts[-1, 2] - pts[0, 2])
    required = max(min(LIFT_REQUIRED, LIFT_FRACTION * commanded), 1e-3)
    rise = float(z[i1] - z[0])
    held = _held_at(states, i1)
    ok = rise >= required and held
    detail = f"{body}: lifted {100 * rise:.1f} cm (needs {100 * required:.1f} cm)" + (
        ", held at the end" if held else ", NOT held at the end of the interaction"
    )
    return TaskOutcome(ok, rule, rise, required, commanded, "m", detail)


def _oscillation_task(
    plan: Mapping[str, Any],
    fixture: Any,
    states: Mapping[str, Any],
    rule: str,
    span: tuple[int, int],
) -> TaskOutcome:
    """The grasped body's vertical half-amplitude [m] over the interaction (``span``: its first
    and last state) against the prediction's, held at the end."""
    i0, i1 = span
    body = fixture.grasp.body
    z = np.asarray(states["bodies"][body], float)[i0 : i1 + 1, 2]
    cz = _prediction_points(plan)[:, 2]
    commanded = 0.5 * float(cz.max() - cz.min())
    measure = 0.5 * float(z.max() - z.min())
    required = OSC_FRACTION * commanded
    held = _held_at(states, i1)
    ok = commanded > 1e-6 and measure >= required and held
    return TaskOutcome(
        ok,
        rule,
        measure,
        required,
        commanded,
        "m",
        f"{body}: oscillation {100 * measure:.2f} cm of {100 * commanded:.2f} cm commanded "
        f"(needs {100 * required:.2f})"
        + ("" if held else ", NOT held at the end of the interaction"),
    )


def _mix_task(
    plan: Mapping[str, Any],
    fixture: Any,
    states: Mapping[str, Any],
    rule: str,
    span: tuple[int, int],
) -> TaskOutcome:
    """The tool's turns about the prediction's centre over the interaction (``span``: its first
    and last state) against the prediction's, the tool inside the bowl's rim throughout."""
    i0, i1 = span
    body = fixture.grasp.body
    tool = np.asarray(states["tool"], float)[i0 : i1 + 1]
    cp = _prediction_points(plan)
    centre = cp[:, :2].mean(axis=0)
    commanded = _turns(cp[:, :2], centre)
    measure = _turns(tool[:, :2], centre)
    poses = fixture.body_poses()
    bowl = poses[body][:3, 3] if body in poses else np.asarray(fixture.pose)[:3, 3]
    rims = [poses[b.name] @ s.origin for b in fixture.bodies for s in b.shapes if s.role == "rim"]
    if rims:
        bowl = np.mean([r[:3, 3] for r in rims], axis=0)
    radius = float(fixture.params.get("radius", 0.09))
    mount = np.asarray(states.get("mount", np.eye(4)), float)
    bowl_xy = (mount[:3, :3] @ bowl + mount[:3, 3])[:2]
    dist = np.linalg.norm(tool[:, :2] - bowl_xy, axis=1)
    inside = bool(np.all(dist < radius))
    required = TURN_FRACTION * commanded
    ok = inside and commanded > 0.1 and measure >= required
    detail = f"tool turned {measure:.2f} of {commanded:.2f} turns (needs {required:.2f})" + (
        ""
        if inside
        else f"; left the rim (reached {100 * dist.max():.1f} cm > {100 * radius:.1f} cm)"
    )
    return TaskOutcome(ok, rule, measure, required, commanded, "turns", detail)
