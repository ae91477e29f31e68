"""Output rates: low rates keep every waypoint, high rates are capped, and the output samples lie
within the position limits exactly."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import robots
from irmt.cli import app
from predictor.templates import template_prediction
from retarget.errors import InvalidTimingOptionError, PlanningError
from retarget.ik import IkOptions
from retarget.path.tolerance import PathTolerance
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from retarget.timing import (
    MAX_RATE_HZ,
    TimingOptions,
    check_limits,
    check_rate,
    time_parameterize,
)


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda")


@pytest.mark.parametrize("rate", [1.0, 1e-6, 7.3])
def test_low_rates_keep_every_waypoint(panda, rate):
    plan = plan_interaction(
        panda,
        template_prediction("pull open drawer"),
        Placement(0.6),
        PlanOptions(points=8, rate_hz=rate, collisions=False),
    )
    assert plan.success
    tr = plan.trajectory
    wt = tr.waypoint_times
    assert len(wt) == len(plan.path.poses)
    assert np.isin(wt, tr.t).all()  # every waypoint's time is a sample
    data = panda.new_data()
    idx = np.searchsorted(tr.t, wt)
    for k, i in enumerate(idx):
        M = panda.tool_pose(tr.q[i], data)
        err = np.linalg.norm(M.translation - plan.path.poses[k].translation)
        assert err < 1e-5, (k, err)  # the sample IS the waypoint, not 100 mm off
    assert tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(tr.duration)
    # Between them the samples keep the rate.
    if rate > 1.0:
        grid = np.arange(0.0, tr.duration, 1.0 / rate)
        assert len(tr.t) <= len(grid) + len(wt) + 1


@pytest.mark.parametrize("rate", [1e5, MAX_RATE_HZ * 1.01, 0.0, -1.0, float("nan"), "100"])
def test_bad_or_excessive_rates_are_refused(rate):
    with pytest.raises(PlanningError, match="rate_hz"):
        PlanOptions(rate_hz=rate)
    with pytest.raises(InvalidTimingOptionError, match="rate_hz"):
        TimingOptions(rate_hz=rate)
    assert check_rate(MAX_RATE_HZ) == MAX_RATE_HZ


def test_cli_rate_cap_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "o"
    res = CliRunner().invoke(
        app, ["plan", "--robot", "panda", "--command", "pull open drawer", "--rate", "1e5",
              "--out", str(out)],
    )  # fmt: skip
    assert res.exit_code == 2, res.output
    assert "cap" in res.output and not out.exists()


def _exactly_within(robot, plan) -> float:
    """The largest excess [rad] of a written sample over a position limit (≤ 0: within)."""
    d = plan.to_json()
    q = np.asarray(d["trajectory"]["q"], float)
    lo, hi = robot.angle_limits()
    finite = np.isfinite(lo)
    q1k = plan.trajectory.sample(1000.0).positions_nv()
    worst = -np.inf
    for X in (q, q1k):
        worst = max(worst, float(np.max(np.maximum(lo[finite] - X[:, finite], X[:, finite] -
                                                   hi[finite]))))  # fmt: skip
    return worst


@pytest.mark.parametrize("margin", [0.0, 0.03])
def test_issue_case_within_limits_exactly(panda, margin):
    """`irmt plan --robot panda --command "peel sausage" --distance 0.262738 --height
    0.391361 --bearing 11.97088 --points 4` broke panda limits by 1.2-2.4 µrad (with no
    limit margin, as then: 2.3 µrad without the clip after interpolation)."""
    plan = plan_interaction(
        panda,
        template_prediction("peel sausage"),
        Placement(0.262738, 0.391361, np.radians(11.97088)),
        PlanOptions(
            points=4, collisions=False, ik=IkOptions(limit_margin_fraction=margin),
            path_tolerance=None if margin == 0 else PathTolerance(),
        ),
    )  # fmt: skip
    assert plan.trajectory is not None
    assert _exactly_within(panda, plan) <= 0.0


def test_a_path_along_a_limit_is_clipped_onto_it(panda):
    """A joint that touches its upper limit at every other point: the cubic bulges past it by
    2e-8 rad between them (within the timing's tolerance); the samples must not."""
    _, hi = panda.angle_limits()
    Q = np.repeat(panda.mid_configuration()[None], 9, axis=0)
    Q[:, 0] = np.linspace(-0.5, 0.5, 9)
    Q[:, 3] = hi[3] - 2e-6 * (np.arange(9) % 2)
    tr = time_parameterize(panda, Q, TimingOptions(rate_hz=1000.0))
    for X in (tr.positions_nv(), tr.sample(977.0).positions_nv()):
        assert X[:, 3].max() <= hi[3]
        assert np.isclose(X[:, 3].max(), hi[3], atol=1e-12)
    assert check_limits(panda, tr).position <= 0.0


def test_random_plans_within_limits_exactly(panda):
    rng = np.random.default_rng(12)
    commands = ["peel sausage", "pull open drawer", "mix bowl", "take cup", "shake bottle"]
    done = 0
    for i in range(12):
        plan = plan_interaction(
            panda,
            template_prediction(commands[i % len(commands)]),
            Placement(rng.uniform(0.25, 0.8), rng.uniform(0.0, 0.5), rng.uniform(-1.0, 1.0)),
            PlanOptions(points=int(rng.choice([32, 16, 8, 4])), collisions=False),
        )
        if plan.trajectory is None:
            continue
        done += 1
        assert _exactly_within(panda, plan) <= 0.0
        json.dumps(plan.to_json())  # serialisable
    assert done >= 6
