"""Transit from the arm's posture to the pregrasp: straight when free, else RRT-Connect."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scenes import SHELF_AND_BOX

from predictor.templates import template_prediction
from retarget.errors import PlanningError
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from retarget.world import CollisionWorld, obstacles_from_json
from retarget.world.transit import (
    StartPostureError,
    TransitOptions,
    check_start,
    parse_start_q,
    plan_transit,
)
from robots import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def drawer(panda):
    plan = plan_interaction(
        panda, template_prediction("pull open drawer"), Placement(0.6), PlanOptions()
    )
    assert plan.success
    return plan


def test_parse_start_q_forms(panda, tmp_path):
    np.testing.assert_array_equal(parse_start_q(panda, "home"), panda.q_home)
    q = panda.q_home + 0.1
    np.testing.assert_allclose(parse_start_q(panda, q.tolist()), q)
    named = dict(zip(panda.joint_names, q.tolist(), strict=True))
    np.testing.assert_allclose(parse_start_q(panda, named), q)
    f = tmp_path / "q.json"
    f.write_text(json.dumps({"q": q.tolist()}))
    np.testing.assert_allclose(parse_start_q(panda, str(f)), q)


def test_bad_start_postures_say_what(panda, tmp_path):
    with pytest.raises(StartPostureError, match="6 values but panda has 7"):
        parse_start_q(panda, [0.0] * 6)
    bad = panda.q_home.tolist()
    bad[3] = float("nan")
    with pytest.raises(StartPostureError, match="panda_joint4"):
        parse_start_q(panda, bad)
    with pytest.raises(StartPostureError, match="no such file"):
        parse_start_q(panda, str(tmp_path / "missing.json"))
    with pytest.raises(StartPostureError, match="missing joints \\['panda_joint7'\\]"):
        parse_start_q(panda, dict(zip(panda.joint_names[:6], [0.0] * 6, strict=True)))
    out = panda.q_home.copy()
    out[1] = 2.5  # beyond panda_joint2's 1.7628
    with pytest.raises(StartPostureError, match="panda_joint2.*outside its limits"):
        check_start(panda, None, out)
    p = panda.tool_pose(panda.q_home).translation
    crate = obstacles_from_json(
        [{"name": "crate", "kind": "box", "size": [0.12, 0.12, 0.12], "position": p.tolist()}]
    )
    with pytest.raises(StartPostureError, match="in collision: .*crate"):
        check_start(panda, CollisionWorld(panda, None, crate), panda.q_home)


def test_start_postures_of_the_wrong_kind_are_refused_naming_the_file(panda, tmp_path):
    q = panda.q_home.tolist()
    f = tmp_path / "q.json"
    for value, needle in (
        ([q], "value 0 is list"),  # nested: was flattened and planned from silently
        ([True, *q[1:]], "value 0 (joint 'panda_joint1') is bool"),  # was read as 1 rad
        ([*q[:6], "x"], "joint 'panda_joint7') is str 'x'"),
        ({**dict(zip(panda.joint_names, q, strict=True)), "panda_joint3": [0.0]}, "list"),
    ):
        f.write_text(json.dumps(value))
        with pytest.raises(StartPostureError) as info:
            parse_start_q(panda, str(f))
        assert needle in str(info.value) and "q.json" in str(info.value), str(info.value)
    f.write_text("[0, 0, 0]")
    with pytest.raises(StartPostureError, match=r"--start-q .*q\.json.*3 values"):
        parse_start_q(panda, str(f))


def test_configuration_with_a_zero_cos_sin_pair_is_refused(tmp_path):
    """7 values for a 6-joint arm with a continuous joint read as a configuration; a (0, 0)
    pair has no angle (refused before the IK, whose SVD would not converge)."""
    from urdf_factory import write_urdf

    arm = load_robot(write_urdf(tmp_path / "arm.urdf"), geometry="none")
    assert arm.model.nq == len(arm.joint_names) + 1
    with pytest.raises(StartPostureError, match="continuous joint 'forearm_roll'.*norm 0"):
        parse_start_q(arm, [0.0] * arm.model.nq)
    q = arm.q_home.copy()
    i = int(np.flatnonzero(np.isclose(q, 1.0))[0])  # the continuous joint's cos
    q[i : i + 2] = [0.7071, 0.7071]  # written by hand to 4 digits: normalised
    np.testing.assert_allclose(np.hypot(*parse_start_q(arm, q.tolist())[i : i + 2]), 1.0)


def test_straight_when_free(panda, drawer):
    world = CollisionWorld(panda, drawer.fixture)
    tr = plan_transit(world, panda.q_home, drawer.joint_path.q[0])
    assert tr.success and tr.method == "straight" and len(tr.q) == 2
    assert tr.straight_hit is None
    np.testing.assert_array_equal(tr.q[0], panda.q_home)
    np.testing.assert_array_equal(tr.q[-1], drawer.joint_path.q[0])


def test_shelf_scene_goes_round_through_rrt_connect(panda, drawer):
    world = CollisionWorld(panda, drawer.fixture, obstacles_from_json(SHELF_AND_BOX))
    goal = drawer.joint_path.q[0]
    tr = plan_transit(world, panda.q_home, goal, TransitOptions(seed=1))
    assert tr.straight_hit is not None and "shelf" in tr.straight_hit.bodies
    assert tr.success and tr.method == "rrt_connect" and len(tr.q) >= 3
    np.testing.assert_allclose(tr.q[0], panda.q_home)
    np.testing.assert_allclose(tr.q[-1], goal, atol=1e-9)
    assert world.first_collision(tr.q) is None  # the 5 mm check, again
    again = plan_transit(world, panda.q_home, goal, TransitOptions(seed=1))
    np.testing.assert_allclose(again.q, tr.q)  # seeded: the same path


def test_unreachable_goal_is_a_result(panda, drawer):
    """A goal boxed in, or a budget too short: each a result naming why, never a hang."""
    goal = drawer.joint_path.q[0]
    p = panda.tool_pose(goal).translation
    cage = []
    for k, (dx, dy, dz) in enumerate(
        [(0.2, 0, 0), (-0.2, 0, 0), (0, 0.2, 0), (0, -0.2, 0), (0, 0, 0.2), (0, 0, -0.2)]
    ):
        size = [0.41 if dx == 0 else 0.01, 0.41 if dy == 0 else 0.01, 0.41 if dz == 0 else 0.01]
        cage.append({"name": f"cage_{k}", "kind": "box", "size": size,
                     "position": (p + np.r_[dx, dy, dz]).tolist()})  # fmt: skip
    world = CollisionWorld(panda, None, obstacles_from_json(cage))
    tr = plan_transit(world, panda.q_home, goal, TransitOptions(budget=0.2))
    # The arm cannot reach into a closed cage: its pregrasp posture pierces a wall.
    assert not tr.success and tr.reason == "goal_in_collision" and "cage_" in tr.detail
    # A budget too short for any search: not found, said so.
    shelf = CollisionWorld(panda, drawer.fixture, obstacles_from_json(SHELF_AND_BOX))
    tr = plan_transit(shelf, panda.q_home, goal, TransitOptions(budget=1e-4))
    assert not tr.success and tr.reason == "transit_not_found"
    assert "budget" in tr.detail and "shelf" in tr.detail
    assert len(tr.q) == 1


def test_plan_from_start_q_through_the_shelf(panda):
    pred = template_prediction("pull open drawer")
    obs = obstacles_from_json(SHELF_AND_BOX)
    plan = plan_interaction(
        panda, pred, Placement(0.6), PlanOptions(), start_q="home", obstacles=obs
    )
    assert plan.success, plan.failure
    assert plan.transit.method == "rrt_connect"
    data = plan.to_json()
    assert data["transit"]["method"] == "rrt_connect"
    assert data["transit"]["straight_segment"].startswith("collides: ")
    assert data["phases"][0]["name"] == "transit"
    with pytest.raises(StartPostureError, match="panda_joint1"):
        bad = panda.q_home.copy()
        bad[0] = 3.5
        plan_interaction(panda, pred, Placement(0.6), PlanOptions(), start_q=bad)


@pytest.mark.parametrize("frac", [0.03, 0.2])
def test_searched_transit_keeps_the_joint_margin(panda, drawer, frac):
    """RRT-Connect searches within the limits less the margin (widened only where the start
    or the goal lies closer): every joint of every waypoint and of the timed segments
    between them keeps it."""
    world = CollisionWorld(panda, drawer.fixture, obstacles_from_json(SHELF_AND_BOX))
    q0, q1 = panda.q_home, drawer.joint_path.q[0]
    tr = plan_transit(world, q0, q1, TransitOptions(seed=2, limit_margin_fraction=frac))
    assert tr.success and tr.method == "rrt_connect"
    lo, hi = panda.angle_limits()
    m = frac * (hi - lo)
    lo_ok = np.minimum(lo + m, np.minimum(q0, q1)) - 1e-9
    hi_ok = np.maximum(hi - m, np.maximum(q0, q1)) + 1e-9
    assert np.all(tr.q >= lo_ok) and np.all(tr.q <= hi_ok)  # segments: convex in the box
    with pytest.raises(PlanningError, match="limit_margin_fraction"):
        TransitOptions(limit_margin_fraction=0.7)


@pytest.mark.slow
def test_cli_transit_search_exits_quietly(tmp_path):
    """`irmt plan --start-q home --obstacles` through the shelf searches with OMPL and exits
    0 with nothing from nanobind on stderr (freezing the collector at exit, as the CLI does
    otherwise, left OMPL's objects to a "leaked instances" report)."""
    import subprocess
    import sys

    obs = tmp_path / "obstacles.json"
    obs.write_text(json.dumps(SHELF_AND_BOX))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "irmt.cli", "plan", "--robot", "panda", "--command",
           "pull open drawer", "--start-q", "home", "--obstacles", str(obs), "--out", str(out)]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "leaked" not in r.stderr and "nanobind" not in r.stderr
    assert json.loads((out / "plan.json").read_text())["transit"]["method"] == "rrt_connect"
