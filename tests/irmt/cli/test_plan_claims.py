"""``irmt export`` and ``irmt simulate`` refuse a plan.json whose claims contradict each other
(exit 2, the message names the file and the field, nothing written); ``irmt simulate`` refuses a
plan without an object."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from irmt.cli import app

runner = CliRunner()


@pytest.fixture(scope="module")
def pull_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    res = runner.invoke(
        app, ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    return out / "plan.json"


def _contact_claimed(pull_plan, folder) -> str:
    """The plan with a contact in its collision check, still claiming success."""
    d = json.loads(pull_plan.read_text())
    d["collision_check"]["collision"] = {
        "waypoint": 5,
        "phase": "interaction",
        "bodies": ["panda_link6_0", "ball"],
        "pairs": [["panda_link6_0", "ball"]],
    }
    p = folder / "plan.json"
    p.write_text(json.dumps(d))
    return str(p)


def _single_line(text: str) -> str:
    return " ".join(text.split())


def test_export_refuses_a_success_that_names_a_contact(pull_plan, tmp_path):
    bad = _contact_claimed(pull_plan, tmp_path)
    out = tmp_path / "o"
    res = runner.invoke(app, ["export", bad, "--format", "ros2", "--out", str(out)])
    assert res.exit_code == 2, res.output
    msg = _single_line(res.output)
    assert bad in msg and "collision_check.collision" in msg and "irmt plan" in msg
    assert "Traceback" not in res.output
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_simulate_refuses_a_success_that_names_a_contact(pull_plan, tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    bad = _contact_claimed(pull_plan, tmp_path)
    out = tmp_path / "o"
    res = runner.invoke(app, ["simulate", bad, "--out", str(out)])
    assert res.exit_code == 2, res.output
    msg = _single_line(res.output)
    assert bad in msg and "collision_check.collision" in msg and "irmt plan" in msg
    assert "Traceback" not in res.output
    assert not out.exists()


def test_simulate_refuses_a_plan_without_an_object(pull_plan, tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    d = json.loads(pull_plan.read_text())
    del d["fixture"], d["object"]
    bad = tmp_path / "plan.json"
    bad.write_text(json.dumps(d))
    out = tmp_path / "o"
    res = runner.invoke(app, ["simulate", str(bad), "--out", str(out)])
    assert res.exit_code == 2, res.output
    msg = _single_line(res.output)
    assert str(bad) in msg and "no object to simulate" in msg
    assert not out.exists()
