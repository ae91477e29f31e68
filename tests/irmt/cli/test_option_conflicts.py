"""An option that does not apply with the others given is refused (exit 2, naming both options
and the fix) before anything is written; a harmless one gets a printed note."""

from __future__ import annotations

import json

from irmt.cli import EXIT_BAD_INPUT, EXIT_OK, run
from irmt.viz.synthetic import synthetic_plan
from robots import load_robot
from tests.retarget.planfile.test_ros2 import plan_dir  # noqa: F401 (a fixture)


def _flat(text: str) -> str:
    return " ".join(text.split())


def _refused(args: list[str], capsys, *names: str) -> str:
    assert run(args) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    for name in names:
        assert name in err, err
    assert "Traceback" not in err
    return err


def test_plan_transit_budget_without_start_q(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    err = _refused([*args, "--transit-budget", "2"], capsys, "--transit-budget", "--start-q")
    assert "add --start-q home or drop --transit-budget" in err
    assert not out.exists()


def test_plan_transit_budget_at_its_default_value_is_still_refused(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    _refused([*args, "--transit-budget", "1.0"], capsys, "--transit-budget", "--start-q")
    assert not out.exists()


def _reach(out, *extra: str) -> list[str]:
    base = ["reach", "--robot", "ur5", "--command", "shake bottle", "--distances", "0.6"]
    return [*base, "--backend", "serial", "--out", str(out), *extra]


def test_reach_trials_without_physics(tmp_path, capsys):
    out = tmp_path / "study"
    err = _refused(_reach(out, "--trials", "5"), capsys, "--trials", "--physics")
    assert "add --physics or drop --trials" in err
    assert not out.exists()


def test_reach_address_without_ray_backend(tmp_path, capsys):
    out = tmp_path / "study"
    _refused(_reach(out, "--address", "auto"), capsys, "--address", "--backend ray")
    assert not out.exists()


def test_export_storage_with_ros2_format(plan_dir, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "ros"
    args = ["export", str(plan_dir / "plan.json"), "--format", "ros2", "--out", str(out)]
    err = _refused([*args, "--storage", "sqlite3"], capsys, "--storage", "--format ros2")
    assert "--format rosbag" in err
    assert not out.exists()


def test_export_storage_with_default_format_is_refused_too(plan_dir, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "ros"
    args = ["export", str(plan_dir / "plan.json"), "--out", str(out), "--storage", "mcap"]
    _refused(args, capsys, "--storage", "--format ros2")
    assert not out.exists()


def test_export_partial_on_a_successful_plan_is_a_note(plan_dir, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "ros"
    args = ["export", str(plan_dir / "plan.json"), "--format", "ros2", "--out", str(out)]
    assert run([*args, "--partial"]) == EXIT_OK
    text = _flat(capsys.readouterr().out)
    assert "note: --partial" in text and "succeeded" in text
    assert (out / "joint_trajectory.yaml").is_file()  # the whole trajectory, not a .partial


def test_view_live_only_options_with_html(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(synthetic_plan(load_robot("xarm7", geometry="none"))))
    page = tmp_path / "page.html"
    for extra, name in (
        (["--port", "7001"], "--port"),
        (["--host", "0.0.0.0"], "--host"),
        (["--serve-seconds", "3"], "--serve-seconds"),
    ):
        _refused(["view", str(plan), "--html", str(page), *extra], capsys, name, "--html")
        assert not page.exists()


def test_extract_info_topic_with_intrinsics(tmp_path, capsys):
    out = tmp_path / "dataset"
    intrinsics = tmp_path / "intrinsics.json"
    intrinsics.write_text("{}")
    args = ["extract", str(tmp_path / "bag"), "--boxes", str(tmp_path / "boxes.csv")]
    args += ["--motion", "pull open", "--out", str(out), "--intrinsics", str(intrinsics)]
    err = _refused([*args, "--info-topic", "/camera/info"], capsys, "--info-topic", "--intrinsics")
    assert "drop --info-topic" in err
    assert not out.exists()
