"""``irmt robots`` and ``irmt robots inspect`` print what is described."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from irmt.cli import app
from robots import builtin_arms

runner = CliRunner()


def test_robots_lists_every_builtin_with_dof():
    res = runner.invoke(app, ["robots", "--json"])
    assert res.exit_code == 0, res.output
    rows = {r["name"]: r for r in json.loads(res.output)}
    assert set(rows) == set(builtin_arms())
    assert rows["panda"]["dof"] == 7 and rows["ur5"]["dof"] == 6
    assert rows["panda"]["tool_frame"] == "panda_hand_tcp"
    # one reach definition, the planner's bound (855 mm published reach + hand < it)
    assert 0.95 < rows["panda"]["reach_bound"] < 1.2
    table = runner.invoke(app, ["robots"])
    assert table.exit_code == 0 and "panda_hand_tcp" in table.output


def test_inspect_panda_json():
    res = runner.invoke(app, ["robots", "inspect", "panda", "--json"])
    assert res.exit_code == 0, res.output
    info = json.loads(res.output)
    assert info["dof"] == 7 and len(info["joints"]) == 7
    j4 = info["joints"][3]
    assert j4["name"] == "panda_joint4" and abs(j4["lower"] + 3.0718) < 1e-4
    assert abs(j4["velocity"] - 2.175) < 1e-9 and j4["acceleration"] == 12.5
    assert info["approach_axis"] == [0.0, 0.0, 1.0]


def test_inspect_plain_text_shows_warnings(tmp_path):
    from urdf_factory import write_urdf

    p = write_urdf(tmp_path / "arm.urdf")
    res = runner.invoke(app, ["robots", "inspect", str(p)])
    assert res.exit_code == 0, res.output
    assert "forearm_roll" in res.output and "continuous" in res.output
    assert "mimics" in res.output and "note:" in res.output


def test_inspect_bad_input_exits_2_with_message(tmp_path):
    res = runner.invoke(app, ["robots", "inspect", str(tmp_path / "missing.urdf")])
    assert res.exit_code == 2
    assert "missing.urdf" in res.output
