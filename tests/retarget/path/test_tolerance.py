"""The tool on its path (retarget.path.tolerance) and the joint-limit margins.

The deviation is recomputed here independently (Pinocchio FK on the trajectory sampled at
1 kHz, each sample against the straight segment of the waypoints it lies between), never read
from the planner's own report alone."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import robots
from predictor.templates import template_prediction
from retarget.errors import PlanningError
from retarget.ik import IkOptions, build_ik_problem
from retarget.path.tolerance import PathTolerance, segment_deviation
from retarget.place.scene import Scene
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda")


@pytest.fixture(scope="module")
def ur5():
    return robots.load_robot("ur5")


def independent_deviation(plan, rate_hz: float = 1000.0) -> tuple[float, float]:
    """Worst position [m] and constrained-axis angle [rad] of the tool from the reference,
    by a plain loop: FK per sample, distance to the segment between the waypoints whose times
    bracket the sample, angle to the nearest of 41 slerp points."""
    robot, path, tr = plan.robot, plan.path, plan.trajectory
    s = tr.sample(rate_hz)
    wt = np.asarray(tr.waypoint_times)
    data = robot.model.createData()
    free = np.asarray(path.free_axes, bool)
    worst_p = worst_r = 0.0
    for t, q in zip(s.t, s.q, strict=True):
        k = min(max(int(np.searchsorted(wt, t, side="right")) - 1, 0), len(wt) - 2)
        A, B = path.poses[k], path.poses[k + 1]
        pin.framesForwardKinematics(robot.model, data, q)
        M = data.oMf[robot.tool_frame_id]
        a, b, p = A.translation, B.translation, M.translation
        ab = b - a
        u = 0.0 if ab @ ab < 1e-18 else float(np.clip((p - a) @ ab / (ab @ ab), 0, 1))
        worst_p = max(worst_p, float(np.linalg.norm(p - (a + u * ab))))
        rel = pin.log3(A.rotation.T @ B.rotation)
        best = min(
            float(np.linalg.norm(pin.log3((A.rotation @ pin.exp3(f * rel)).T @ M.rotation)[~free]))
            for f in np.linspace(0, 1, 41)
        )
        worst_r = max(worst_r, best)
    return worst_p, worst_r


def test_segment_deviation_known_values():
    P = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    Rw = np.repeat(np.eye(3)[None], 3, axis=0)
    p = np.array([[0.5, 0.003, 0.0], [1.02, 0.0, 0.0], [1.0, 0.5, -0.004], [-0.01, 0, 0]])
    R = np.repeat(np.eye(3)[None], 4, axis=0)
    R[0] = pin.exp3(np.array([0.0, 0.0, 0.05]))  # a turn about z
    seg = np.array([0, 0, 1, 0])
    dp, da = segment_deviation(p, R, seg, P, Rw, None)
    # Off the segment sideways, past its end (an overshoot at the corner), before its start.
    assert dp == pytest.approx([0.003, 0.02, 0.004, 0.01], abs=1e-12)
    assert da[0] == pytest.approx(0.05, abs=1e-12) and np.all(da[1:] < 1e-12)
    # A turn about a free axis is no deviation.
    _, da_free = segment_deviation(p, R, seg, P, Rw, np.array([False, False, True]))
    assert da_free[0] < 1e-12


def test_slerp_reference_is_matched():
    P = np.zeros((2, 3))
    Rw = np.array([np.eye(3), pin.exp3(np.array([0.0, 0.6, 0.0]))])
    R = np.array([pin.exp3(np.array([0.0, f * 0.6, 0.0])) for f in (0.1, 0.37, 0.9)])
    _, da = segment_deviation(np.zeros((3, 3)), R, np.zeros(3, int), P, Rw, None)
    assert np.all(da < 1e-9)  # on the slerp, whatever the parameter
    R2 = R @ pin.exp3(np.array([0.02, 0.0, 0.0]))
    _, da2 = segment_deviation(np.zeros((3, 3)), R2, np.zeros(3, int), P, Rw, None)
    assert np.allclose(da2, 0.02, atol=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("arm", "command", "distance", "points"),
    [
        ("panda", "mix bowl", 0.8, 4),  # 27 mm off without densification
        ("panda", "take cup", 0.8, 32),  # 8 mm
        ("ur5", "mix bowl", 0.6, 16),  # 6.5 mm
    ],
)
def test_tool_keeps_its_path(arm, command, distance, points, panda, ur5):
    robot = {"panda": panda, "ur5": ur5}[arm]
    pred = template_prediction(command)
    base = PlanOptions(points=points, collisions=False)
    from dataclasses import replace

    raw = plan_interaction(robot, pred, Placement(distance), replace(base, path_tolerance=None))
    kept = plan_interaction(robot, pred, Placement(distance), base)
    assert raw.success and kept.success
    raw_p, _ = independent_deviation(raw)
    p, r = independent_deviation(kept)
    assert raw_p > 2.5e-3  # the timed spline between the IK's points leaves the segment
    assert p <= 2e-3 and r <= math.radians(2)
    q = kept.quality
    assert q.rows_added > 0 and q.ok
    assert q.deviation.position == pytest.approx(p, abs=5e-6)  # the report agrees
    # The waypoints are unchanged; the densified joint path still passes every one of them.
    assert len(kept.joint_path.q_dense) == len(raw.joint_path.q_dense) + q.rows_added
    np.testing.assert_allclose(kept.joint_path.q, raw.joint_path.q)


def test_plan_json_reports_tolerance_deviation_margin(panda):
    plan = plan_interaction(panda, template_prediction("pull open drawer"), Placement(0.6))
    d = plan.to_json()
    assert d["path_tolerance"]["position_m"] == 0.002
    assert d["path_tolerance"]["angle_deg"] == pytest.approx(2.0)
    dev = d["path_deviation"]
    assert dev["within"] and 0 < dev["position_m"] <= 0.002 and dev["angle_rad"] <= 0.035
    assert dev["samples"] >= 1000 * plan.trajectory.duration
    m = d["joint_margin"]
    assert m["default_fraction"] == 0.03 and m["smallest_fraction"] >= 0.03
    assert d["accelerations"]["profile"] == "piecewise constant"
    assert "piecewise constant" in d["accelerations"]["note"]


def test_a_plan_that_cannot_keep_the_tolerance_says_so(panda):
    tight = PathTolerance(position=1e-5, max_rounds=0)
    plan = plan_interaction(
        panda,
        template_prediction("take cup"),
        Placement(0.6),
        PlanOptions(points=8, path_tolerance=tight, collisions=False),
    )
    assert plan.joint_path.success and plan.trajectory is not None
    assert not plan.success
    f = plan.failure
    assert f["reason"] == "path_tolerance" and "mm" in f["detail"]
    assert 1 <= f["waypoint"] < len(plan.path.poses)
    assert plan.to_json()["path_deviation"]["within"] is False


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf")])
def test_bad_tolerance_is_refused(bad):
    with pytest.raises(PlanningError, match="PathTolerance.position"):
        PathTolerance(position=bad)
    with pytest.raises(PlanningError, match="path_tolerance"):
        PlanOptions(path_tolerance=0.002)


def test_demo_does_not_end_on_a_limit(panda):
    """The demo (Panda, "pull open drawer", the camera scene at 0.6 m) ended with
    panda_joint4 and panda_joint5 on their limits (margin 0) before the 3 % margin."""
    plan = plan_interaction(panda, template_prediction("pull open drawer"), Scene.standard(0.6))
    assert plan.success
    lo, hi = panda.angle_limits()
    X = plan.trajectory.sample(1000.0).positions_nv()
    frac = (np.minimum(X - lo, hi - X) / (hi - lo)).min(axis=0)
    assert frac.min() >= 0.03
    end = panda.angles(plan.joint_path.q[-1])
    assert ((np.minimum(end - lo, hi - end) / (hi - lo)) >= 0.03).all()
    # Without the margin it ends on a limit.
    old = plan_interaction(
        panda,
        template_prediction("pull open drawer"),
        Scene.standard(0.6),
        PlanOptions(ik=IkOptions(limit_margin_fraction=0.0), path_tolerance=None),
    )
    assert old.joint_path.joint_margin.min() < 1e-6


def test_margin_tightens_the_qp_bounds(panda):
    rng = np.random.default_rng(3)
    q = panda.mid_configuration()
    target = panda.tool_pose(q) * pin.exp6(pin.Motion(rng.normal(size=6) * 0.01))
    span = panda.q_max - panda.q_min
    for frac in (0.0, 0.03, 0.1):
        o = IkOptions(limit_margin_fraction=frac, dt=10.0)  # velocity bounds out of the way
        qp = build_ik_problem(panda, q, target, o)
        m = (frac + 1e-4 if frac else 0.0) * span
        np.testing.assert_allclose(qp.lb, np.maximum(-panda.v_max * 10, panda.q_min + m - q))
        np.testing.assert_allclose(qp.ub, np.minimum(panda.v_max * 10, panda.q_max - m - q))
    with pytest.raises(PlanningError, match="limit_margin_fraction"):
        IkOptions(limit_margin_fraction=0.6)
