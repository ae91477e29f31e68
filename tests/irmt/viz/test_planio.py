"""Plans given to ``irmt view`` (irmt.viz.planio) on hostile content: bad fields named by path,
q columns and joint names that do not fit the URDF, NaN waypoints, huge times refused before any
allocation."""

from __future__ import annotations

import copy
import json
import time

import pytest

from irmt.cli import EXIT_BAD_INPUT, run
from irmt.viz import PlanInputError, PlanRobotError
from irmt.viz.planio import load_plan_robot, plan_motion, read_plan
from retarget.errors import PlanningError


@pytest.fixture(scope="module")
def plan_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    assert (
        run(["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]) == 0
    )
    return json.loads((out / "plan.json").read_text())


def _edit(plan, path, value):
    data = copy.deepcopy(plan)
    node = data
    for k in path[:-1]:
        node = node[k]
    if value is _DROP:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


_DROP = object()

BAD_PLANS = {
    "string time": (("trajectory", "t", 3), "2.0", "trajectory.t[3]"),
    "NaN in q": (("trajectory", "q", 5, 2), float("nan"), "trajectory.q[5][2]"),
    "NaN waypoint": (("waypoints", 4, "position", 1), float("nan"), "waypoints[4].position[1]"),
    "waypoint position text": (("waypoints", 0, "position"), "0 0 0", "waypoints[0].position"),
    "quaternion as a string": (("waypoints", 2, "quaternion"), "0,0,0,1", "waypoints[2]"),
    "waypoint not an object": (("waypoints", 1), [0, 0, 0], "waypoints[1]"),
    "huge times": (("trajectory", "t", -1), 1e18, "more than the 3600 s"),
    "times going back": (("trajectory", "t", 10), -1.0, "must not decrease"),
    "ragged q": (("trajectory", "q", 7), [0.0, 1.0], "trajectory.q[7]"),
    "joint names not text": (("joint_names", 0), 3, "joint_names"),
    "repeated joint names": (("joint_names", 1), "panda_joint1", "repeat"),
    "q width off names": (("joint_names",), ["a", "b"], "q_waypoints[0]: expected 2 entries"),
    "robot as a number": (("robot",), 5, "robot"),
    "trajectory as a list": (("trajectory",), [1, 2], "trajectory"),
    "no waypoints": (("waypoints",), _DROP, "missing key"),
    "bearing text": (("bearing",), "0.3", "bearing"),
    "q_waypoints strings": (("q_waypoints", 0, 0), "x", "q_waypoints[0][0]"),
}


@pytest.mark.parametrize("case", sorted(BAD_PLANS))
def test_bad_plan_fields_are_named(case, plan_json):
    path, value, needle = BAD_PLANS[case]
    bad = _edit(plan_json, path, value)
    t0 = time.perf_counter()
    with pytest.raises(PlanInputError) as info:
        read_plan(bad, origin="p.json")
    assert needle in str(info.value) and str(info.value).startswith("p.json"), str(info.value)
    assert time.perf_counter() - t0 < 5.0  # refused up front, not after resampling


def test_huge_times_do_not_allocate(plan_json):
    """Today's 22.6 PiB allocation: the plan is refused before plan_motion samples it."""
    bad = _edit(plan_json, ("trajectory", "t", -1), 1e15)
    with pytest.raises(PlanInputError, match="3600 s"):
        read_plan(bad)
    good = read_plan(plan_json)
    motion = plan_motion(good)
    assert motion.duration == pytest.approx(plan_json["trajectory"]["t"][-1], abs=1e-9)


def test_q_columns_or_joint_names_that_do_not_fit_the_urdf(plan_json):
    fewer = copy.deepcopy(plan_json)
    fewer.pop("joint_names")
    fewer["trajectory"]["q"] = [row[:6] for row in fewer["trajectory"]["q"]]
    fewer["trajectory"].pop("qd")
    fewer["trajectory"].pop("qdd")
    fewer["q_waypoints"] = [row[:6] for row in fewer["q_waypoints"]]
    with pytest.raises(PlanRobotError, match="6 joint values but robot 'panda' has 7"):
        load_plan_robot(read_plan(fewer))
    renamed = _edit(plan_json, ("joint_names", 6), "wrist_roll")
    with pytest.raises((PlanRobotError, PlanningError), match="wrist_roll"):
        load_plan_robot(read_plan(renamed))


def test_view_cli_exits_2_on_bad_plans(plan_json, tmp_path, capsys):
    for i, case in enumerate(("NaN waypoint", "huge times", "q width off names")):
        path, value, needle = BAD_PLANS[case]
        f = tmp_path / f"bad{i}.json"
        f.write_text(json.dumps(_edit(plan_json, path, value)))
        assert run(["view", str(f), "--html", str(tmp_path / "page.html")]) == EXIT_BAD_INPUT
        err = " ".join(capsys.readouterr().err.split())
        assert needle in err and "Traceback" not in err, err
    assert not (tmp_path / "page.html").exists()
    f = tmp_path / "latin1.json"
    f.write_bytes(json.dumps(plan_json).replace("panda", "pand\u00e9").encode("latin-1"))
    assert run(["view", str(f), "--html", str(tmp_path / "page.html")]) == EXIT_BAD_INPUT
    assert "not UTF-8" in capsys.readouterr().err


# -------------------------------------------------------------------- library readers
