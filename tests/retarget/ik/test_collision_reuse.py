"""The self-collision checker's reused GeometryData and naive broad phase, the IK's lazily named
collision pairs, and ``solve_path(carry_on=False)`` (the retreat's runs) give the answers of
the plain computations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from predictor.templates import template_prediction
from retarget.ik import IkOptions, SelfCollisionChecker, solve_path
from retarget.plan.phases import retreat_path
from retarget.plan.pipeline import Placement, plan_interaction
from robots import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def drawer_end(panda):
    """The posture at the end of the Panda's drawer pull at 0.6 m (folded near its base)."""
    plan = plan_interaction(panda, template_prediction("pull open drawer"), Placement(0.6))
    assert plan.success
    return np.array(plan.joint_path.q_dense[-1])


def _pairs_from_scratch(checker, q):
    """The colliding pairs with a fresh GeometryData (what colliding_pairs did before)."""
    g, gd = checker.geometry, pin.GeometryData(checker.geometry)
    pin.computeCollisions(checker.model, checker.model.createData(), g, gd, q, False)
    return [
        (g.geometryObjects[cp.first].name, g.geometryObjects[cp.second].name)
        for k, cp in enumerate(g.collisionPairs)
        if gd.collisionResults[k].isCollision()
    ]


def test_reused_pair_data_matches_fresh_data_and_broad_phase(panda):
    checker = SelfCollisionChecker(panda)
    rng = np.random.default_rng(3)
    lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
    colliding = 0
    for _ in range(200):
        q = rng.uniform(lo, hi)
        pairs = checker.colliding_pairs(q)
        assert pairs == _pairs_from_scratch(checker, q)
        assert checker.in_collision(q) == bool(pairs)  # naive broad phase agrees
        colliding += bool(pairs)
    assert 10 <= colliding <= 190  # both kinds of posture were seen
    # A free posture after a colliding one: nothing stale is left in the reused data.
    assert checker.colliding_pairs(panda.q_home) == []
    hit_q = next(q for q in rng.uniform(lo, hi, (500, len(lo))) if checker.in_collision(q))
    assert checker.first_collision(np.array([panda.q_home, panda.q_home, hit_q])) == 2
    assert checker.colliding_pairs(hit_q) == _pairs_from_scratch(checker, hit_q) != []


def test_retreat_runs_without_carry_on_keep_prefix_reason_and_detail(panda, drawer_end):
    T = panda.tool_pose(drawer_end)
    back = -(T.rotation @ np.asarray(panda.approach_axis, float))
    ik = IkOptions(random_starts=0, max_starts=1, backward_starts=0)
    poses = [T] + [pin.SE3(T.rotation, T.translation + f * 0.1 * back) for f in (0.25, 0.5, 1)]
    full = solve_path(panda, poses, ik, q_start=drawer_end)
    short = solve_path(panda, poses, ik, q_start=drawer_end, carry_on=False)
    assert not full.success  # the folded arm hits itself moving back: a failure to keep
    assert short.first_failure == full.first_failure
    assert short.failure_reason == full.failure_reason
    assert short.failure_detail == full.failure_detail
    assert "/" in full.failure_detail  # the first failure still names the pair in contact
    np.testing.assert_array_equal(short.reached_dense(), full.reached_dense())
    assert short.reached_count == full.reached_count


def test_retreat_path_unchanged_by_the_shortcut(panda, drawer_end):
    found = retreat_path(panda, drawer_end, 0.1)
    assert found is not None
    R, how = found
    assert how == "up, 0.025 m"  # "back" and "back and up" hit the arm; "up" ties "down"
    assert np.abs(R[0] - drawer_end).max() == 0.0
    lift = panda.tool_pose(R[-1]).translation - panda.tool_pose(drawer_end).translation
    assert lift[2] == pytest.approx(0.025, abs=1e-3)
    assert np.hypot(lift[0], lift[1]) < 1e-3


def test_toppra_solver_list_is_cached_with_the_same_answer():
    from toppra.solverwrapper import solverwrapper as raw

    from retarget.timing.toppra_loader import toppra

    cached = toppra.solverwrapper.available_solvers
    assert getattr(cached, "_irmt_cached", False)
    assert cached(output_msg=False) == raw.available_solvers(output_msg=False)
    assert dict(cached(output_msg=False))["seidel"] is True  # the wrapper irmt names
