"""ROS 2 export (retarget.planfile.ros2, ``irmt export --format ros2 | rosbag``) round-trips a
plan's trajectory exactly."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from irmt.cli import app
from retarget.planfile.ros2 import (
    DEFAULT_TOPIC,
    PHASE_TOPIC,
    ExportError,
    joint_trajectory_yaml,
    read_rosbag,
    ros_trajectory,
    write_rosbag,
)

runner = CliRunner()


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    res = runner.invoke(
        app, ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    return out


def _plan(plan_dir):
    return json.loads((plan_dir / "plan.json").read_text())


def _times(points):
    return np.array(
        [p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points]
    )


def test_yaml_message_and_goal_round_trip(plan_dir, tmp_path):
    res = runner.invoke(app, ["export", str(plan_dir / "plan.json"), "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    plan = _plan(plan_dir)
    msg = yaml.safe_load((tmp_path / "joint_trajectory.yaml").read_text())
    goal = yaml.safe_load((tmp_path / "follow_joint_trajectory_goal.yaml").read_text())
    assert goal == {"trajectory": msg}
    assert msg["joint_names"] == plan["joint_names"]
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    pts = msg["points"]
    traj = plan["trajectory"]
    assert len(pts) == len(traj["t"]) > 10
    np.testing.assert_array_equal([p["positions"] for p in pts], traj["q"])  # exact floats
    np.testing.assert_array_equal([p["velocities"] for p in pts], traj["qd"])
    np.testing.assert_array_equal([p["accelerations"] for p in pts], traj["qdd"])
    np.testing.assert_allclose(_times(pts), traj["t"], atol=1e-9)
    assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in pts)
    assert "# phase: interaction" in (tmp_path / "joint_trajectory.yaml").read_text()


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_rosbag_round_trips_through_rosbags_reader(plan_dir, tmp_path, storage):
    plan = _plan(plan_dir)
    tr = ros_trajectory(plan, stamp_ns=1_700_000_000_250_000_000, frame_id="panda_link0")
    bag = write_rosbag(tr, tmp_path / "bag", storage=storage)
    files = {p.suffix for p in bag.iterdir()}
    assert (".mcap" if storage == "mcap" else ".db3") in files and ".yaml" in files
    msgs = read_rosbag(bag)
    topics = [m[0] for m in msgs]
    assert topics.count(DEFAULT_TOPIC) == 1 and topics.count(PHASE_TOPIC) == len(tr.phases)
    ((_, stamp, traj),) = [m for m in msgs if m[0] == DEFAULT_TOPIC]
    assert stamp == 1_700_000_000_250_000_000
    assert (traj.header.stamp.sec, traj.header.stamp.nanosec) == (1_700_000_000, 250_000_000)
    assert traj.header.frame_id == "panda_link0"
    assert list(traj.joint_names) == plan["joint_names"]
    np.testing.assert_array_equal([p.positions for p in traj.points], plan["trajectory"]["q"])
    np.testing.assert_array_equal([p.accelerations for p in traj.points], plan["trajectory"]["qdd"])
    t = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in traj.points]
    np.testing.assert_allclose(t, plan["trajectory"]["t"], atol=1e-9)
    phase = [m for m in msgs if m[0] == PHASE_TOPIC]
    assert phase[0][2].data == "interaction" and phase[0][1] == stamp


def test_phases_from_the_plan_mark_points_and_bag_messages(plan_dir, tmp_path):
    plan = _plan(plan_dir)
    n = len(plan["trajectory"]["t"])
    plan["trajectory"]["phase"] = ["approach"] * 10 + ["interaction"] * (n - 10)
    tr = ros_trajectory(plan)
    t10 = plan["trajectory"]["t"][10]
    assert tr.phases == (("approach", 0.0), ("interaction", t10))
    text = joint_trajectory_yaml(tr)
    lines = text.splitlines()
    k = lines.index("# phase: interaction")
    assert lines[k + 5] == f"  time_from_start: {{sec: 0, nanosec: {round(t10 * 1e9)}}}"
    assert lines[k + 1].startswith("- positions: ")
    msgs = read_rosbag(write_rosbag(tr, tmp_path / "b"))
    marks = [(m[2].data, m[1]) for m in msgs if m[0] == PHASE_TOPIC]
    assert marks == [("approach", 0), ("interaction", round(t10 * 1e9))]


def test_failed_plan_is_refused_unless_partial_and_then_named_so(tmp_path):
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "pull open drawer",
            "--distance",
            "1.3",
            "--out",
            str(tmp_path / "far"),
        ],
    )
    assert res.exit_code == 1, res.output
    plan_json = tmp_path / "far" / "plan.json"
    has_traj = json.loads(plan_json.read_text())["trajectory"] is not None
    res = runner.invoke(app, ["export", str(plan_json), "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and ("--partial" in res.output or "no trajectory" in res.output)
    assert not (tmp_path / "x" / "joint_trajectory.yaml").exists()
    if has_traj:
        res = runner.invoke(
            app, ["export", str(plan_json), "--partial", "--out", str(tmp_path / "x")]
        )
        assert res.exit_code == 0, res.output
        text = (tmp_path / "x" / "joint_trajectory.partial.yaml").read_text()
        assert text.startswith(
            "# trajectory_msgs/msg/JointTrajectory written by irmt export (PARTIAL"
        )


def test_bad_options_name_the_flag(plan_dir, tmp_path):
    res = runner.invoke(app, ["export", str(plan_dir / "plan.json"), "--format", "bag"])
    assert res.exit_code == 2 and "--format 'bag'" in res.output
    tr = ros_trajectory(_plan(plan_dir))
    with pytest.raises(ExportError, match="--topic"):
        write_rosbag(tr, tmp_path / "b", topic="no_slash")
    with pytest.raises(ExportError, match="--storage"):
        write_rosbag(tr, tmp_path / "b", storage="zip")


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--stamp", "nan"], "--stamp nan: a stamp is a finite"),  # was ValueError, exit 3
        (["--stamp", "inf", "--format", "rosbag"], "--stamp inf"),
        # int32 seconds: a bag raised struct.error (exit 3), the YAML held an unpublishable sec
        (["--stamp", "3e9", "--format", "rosbag"], "int32 seconds"),
        (["--stamp", "1e30"], "not ns"),
        (["--topic", "/bad topic!", "--format", "rosbag"], "--topic '/bad topic!'"),
        (["--topic", "/a//b/"], "--topic '/a//b/'"),
        (["--topic", "/9lives"], "not starting with a digit"),
        (["--frame-id", "base\nlink"], "control characters"),
    ],
)
def test_hostile_export_options_exit_2_and_write_nothing(plan_dir, tmp_path, args, needle):
    out = tmp_path / "out"
    res = runner.invoke(app, ["export", str(plan_dir / "plan.json"), "--out", str(out), *args])
    assert res.exit_code == 2, res.output
    assert needle in " ".join(res.output.split()) and "Traceback" not in res.output
    assert not out.exists()


def test_library_stamp_and_topic_checks(plan_dir, tmp_path):
    with pytest.raises(ExportError, match="int32"):
        ros_trajectory(_plan(plan_dir), stamp_ns=3 * 10**18)
    with pytest.raises(ExportError, match="stamp_ns"):
        ros_trajectory(_plan(plan_dir), stamp_ns="0")
    tr = ros_trajectory(_plan(plan_dir), stamp_ns=np.int64(1_700_000_000_500_000_000))
    assert tr.message()["header"]["stamp"] == {"sec": 1_700_000_000, "nanosec": 500_000_000}
    with pytest.raises(ExportError, match="--topic"):
        write_rosbag(tr, tmp_path / "b", topic="/a b")
    assert not (tmp_path / "b").exists()


@pytest.mark.parametrize(
    "edit, needle",
    [
        # a JointTrajectory whose time_from_start goes back, written without a word
        (lambda d: d["trajectory"]["t"].__setitem__(10, -1.0), "trajectory.t[10]"),
        (lambda d: d["trajectory"]["q"][5].__setitem__(2, float("nan")), "trajectory.q[5][2]"),
        (lambda d: d.__setitem__("phases", "abc"), "phases: expected a list"),  # was exit 3
        (lambda d: d.__setitem__("phases", [{"name": "x", "t_start": "0"}]), "phases[0]"),
        (lambda d: d.__setitem__("success", "yes"), "success: expected true or false"),
    ],
)
def test_corrupt_plans_are_refused_naming_the_field(plan_dir, tmp_path, edit, needle):
    d = _plan(plan_dir)
    edit(d)
    bad = tmp_path / "corrupt.json"
    bad.write_text(json.dumps(d))
    res = runner.invoke(app, ["export", str(bad), "--out", str(tmp_path / "o")])
    out = " ".join(res.output.split())
    assert res.exit_code == 2 and needle in out and "corrupt.json" in out, res.output
    assert not (tmp_path / "o").exists()
