"""``--jerk-limit``: a jerk-bounded trajectory through the same waypoints and tolerance, within
every limit at 1 kHz; without it, plan.json says the accelerations are piecewise constant."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import robots
from irmt.cli import app
from predictor.templates import template_prediction
from retarget.errors import TrajectoryLimitError
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from retarget.timing import TimingOptions, time_parameterize
from retarget.timing.jerk import sampled_jerk

FRANKA_JERK = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda")


def test_jerk_limits_per_arm():
    panda = robots.load_robot("panda", geometry="none")
    assert panda.jerk_limits().tolist() == FRANKA_JERK  # Franka's datasheet
    ur5 = robots.load_robot("ur5", geometry="none")
    assert ur5.j_max is None
    np.testing.assert_allclose(ur5.jerk_limits(), 10.0 * ur5.a_max)  # the stated default


def _check_all_limits(robot, tr, tol=1e-9):
    s = tr.sample(1000.0)
    X = s.positions_nv()
    lo, hi = robot.angle_limits()
    assert np.all(X >= lo) and np.all(X <= hi)
    assert np.all(np.abs(s.qd) <= robot.v_max * (1 + tol))
    assert np.all(np.abs(s.qdd) <= robot.a_max * (1 + tol))
    jerk = np.abs(np.diff(s.qdd, axis=0) / np.diff(s.t)[:, None])
    assert np.all(jerk <= robot.jerk_limits() * (1 + tol))
    # Velocities and accelerations are the derivatives of the positions (checked at 20 kHz:
    # at 1 kHz the jerk, up to 10⁴ rad/s³, changes the accelerations too much within a step).
    f = tr.sample(20000.0)
    dt = np.diff(f.t)[:, None]
    Xf = f.positions_nv()
    np.testing.assert_allclose(np.diff(Xf, axis=0) / dt, 0.5 * (f.qd[1:] + f.qd[:-1]), atol=1e-4)
    np.testing.assert_allclose(
        np.diff(f.qd, axis=0) / dt, 0.5 * (f.qdd[1:] + f.qdd[:-1]), atol=5e-2
    )
    return jerk


@pytest.mark.parametrize(("command", "points"), [("pull open drawer", 32), ("mix bowl", 4)])
def test_jerk_limited_plan_on_panda(panda, command, points):
    pred = template_prediction(command)
    base = plan_interaction(panda, pred, Placement(0.6), PlanOptions(points=points))
    plan = plan_interaction(
        panda, pred, Placement(0.6), PlanOptions(points=points, jerk_limit=True)
    )
    assert base.success and plan.success
    tr = plan.trajectory
    assert tr.profile == "jerk limited"
    _check_all_limits(panda, tr)
    # TOPP-RA's own profile jumps in acceleration: at 1 kHz its jerk exceeds the limits.
    raw = np.abs(sampled_jerk(base.trajectory)) / panda.jerk_limits()
    assert raw.max() > 2.0
    # At rest at both ends, with zero acceleration.
    s = tr.sample(1000.0)
    for i in (0, -1):
        assert np.abs(s.qd[i]).max() < 1e-9 and np.abs(s.qdd[i]).max() < 1e-6
    # The same waypoints, passed in order, and the same tolerance.
    data = panda.new_data()
    idx = np.searchsorted(tr.t, tr.waypoint_times)
    assert np.all(np.diff(tr.waypoint_times) >= 0)
    for k, i in enumerate(idx):
        p = panda.tool_pose(tr.q[i], data).translation
        assert np.linalg.norm(p - plan.path.poses[k].translation) < 1e-5
    assert plan.quality.ok and plan.quality.deviation.position <= 2e-3
    # Not much slower than the time-optimal profile.
    assert base.trajectory.duration < tr.duration < 1.3 * base.trajectory.duration


def test_plan_json_states_the_profile(panda, tmp_path):
    res = CliRunner().invoke(
        app,
        ["plan", "--robot", "panda", "--command", "pull open drawer", "--points", "8",
         "--jerk-limit", "--out", str(tmp_path / "j")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    d = json.loads((tmp_path / "j" / "plan.json").read_text())
    assert d["accelerations"]["profile"] == "jerk limited"
    assert d["accelerations"]["jerk_limits"] == FRANKA_JERK
    assert d["options"]["jerk_limit"] is True
    plain = plan_interaction(
        panda, template_prediction("pull open drawer"), Placement(0.6), PlanOptions(points=8)
    ).to_json()
    assert plain["accelerations"]["profile"] == "piecewise constant"
    assert plain["accelerations"]["jerk_limits"] is None


def test_speed_scales_the_jerk_limit(panda):
    jp_plan = plan_interaction(
        panda, template_prediction("pull open drawer"), Placement(0.6), PlanOptions(points=8)
    )
    tr = time_parameterize(panda, jp_plan.joint_path, TimingOptions(speed=0.5, jerk_limit=True))
    jerk = np.abs(sampled_jerk(tr)) / (panda.jerk_limits() * 0.5**3)
    assert jerk.max() <= 1.0 + 1e-9


def test_a_pchip_path_cannot_be_jerk_limited(panda):
    # A path whose cubic spline overshoots a position limit is timed on PCHIP (C¹ only).
    _, hi = panda.angle_limits()
    Q = np.repeat(panda.mid_configuration()[None], 5, axis=0)
    Q[:, 0] = np.linspace(-0.5, 0.5, 5)
    Q[:, 3] = hi[3] - np.array([0.3, 0.0, 0.3, 0.0, 0.3])
    time_parameterize(panda, Q)  # fine without a jerk limit
    with pytest.raises(TrajectoryLimitError, match="C²"):
        time_parameterize(panda, Q, TimingOptions(jerk_limit=True))
