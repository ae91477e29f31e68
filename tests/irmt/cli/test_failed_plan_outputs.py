"""``irmt plan``'s outputs of a failed plan never look like a success's: the partial CSV replaces
the old one, both reached counts are shown and named, and the joint-margin warning."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from typer.testing import CliRunner

from irmt.cli import app
from irmt.cli.actions.plan import low_margin as _low_margin

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[3]


def _plan(out, distance):
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "pull open drawer",
            "--distance",
            str(distance),
            "--out",
            str(out),
        ],
        env={"COLUMNS": "200"},
    )
    return res


def test_failed_plan_writes_a_partial_csv_and_removes_the_old_success(tmp_path):
    ok = _plan(tmp_path, 0.6)
    assert ok.exit_code == 0 and (tmp_path / "trajectory.csv").is_file()
    failed = _plan(tmp_path, 1.3)  # out of reach at waypoint 0
    assert failed.exit_code == 1, failed.output
    assert json.loads((tmp_path / "plan.json").read_text())["success"] is False
    assert (tmp_path / "trajectory.partial.csv").is_file()
    assert not (tmp_path / "trajectory.csv").exists()  # the success's file went with its set
    flat = " ".join(failed.output.split())
    assert "trajectory.partial.csv" in flat
    again = _plan(tmp_path, 0.6)
    assert again.exit_code == 0 and not (tmp_path / "trajectory.partial.csv").exists()


def test_reached_counts_are_both_shown_and_named(tmp_path):
    res = _plan(tmp_path, 0.95)  # fails at waypoint 1: one waypoint reached
    data = json.loads((tmp_path / "plan.json").read_text())
    n = len(data["waypoints"])
    anywhere = sum(d["reached"] for d in data["diagnostics"])
    prefix = next((i for i, d in enumerate(data["diagnostics"]) if not d["reached"]), n)
    assert data["fraction"] == prefix / n  # the plan's fraction is the unbroken prefix
    flat = " ".join(res.output.split())
    assert f"reached in a row from the start │ {prefix}/{n}" in flat
    assert f"reached anywhere │ {anywhere}/{n}" in flat
    doc = (ROOT / "docs" / "plan-format.md").read_text()
    assert "in a row from the first" in doc  # the documented definition is the code's


def _fake(q, lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    robot = SimpleNamespace(angle_limits=lambda: (lo, hi), joint_names=("j1", "j2"))
    traj = SimpleNamespace(positions_nv=lambda: np.asarray(q, float))
    return SimpleNamespace(robot=robot, trajectory=traj)


def test_joint_margin_warning_under_three_percent_of_the_range():
    lo, hi = [-1.0, -2.0], [1.0, 2.0]
    # j2 comes within 1 % of its 4 rad range (0.04 rad), j1 stays in the middle
    low = _low_margin(_fake([[0.0, 0.0], [0.1, 1.96]], lo, hi))
    assert low is not None and low[0] == "j2"
    assert abs(low[1] - 0.01) < 1e-12 and low[2] == 0.03
    # at the planner's own margin (3 %) or beyond: no warning
    assert _low_margin(_fake([[0.0, 1.88]], lo, hi)) is None
    # a continuous joint (no limits) never warns
    assert _low_margin(_fake([[0.99, 0.0]], [-np.inf, -2.0], [np.inf, 2.0])) is None
