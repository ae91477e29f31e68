"""The shared-FK path of ``first_collision`` for the world's own state functions (follower,
approach) finds what the generic path finds, and the arm's fixed base is checked against the
world: an obstacle through it is a plan result naming the bodies."""

from __future__ import annotations

import numpy as np
import pytest

from predictor.templates import template_prediction
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from retarget.world import CollisionWorld, obstacles_from_json
from retarget.world.transit import plan_transit
from robots import load_robot

DRAWER = "pull open drawer"


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def drawer(panda):
    return plan_interaction(panda, template_prediction(DRAWER), Placement(0.6), PlanOptions())


def _generic(fn):
    """The same state function without its shared-FK description: the generic path."""

    def wrapped(q):
        return fn(q)

    wrapped.bound = fn.bound
    return wrapped


def _shifted(world, Q, rng, scale):
    return Q + rng.normal(scale=scale, size=Q.shape) * (np.arange(len(Q))[:, None] > 0)


@pytest.mark.parametrize("which", ["follower", "approach"])
def test_shared_fk_path_agrees_with_the_generic_path(panda, drawer, which):
    """Over perturbed interaction paths (some colliding with the cabinet, some free), the
    first hit (row, fraction, bodies) and the samples checked are the same both ways."""
    world = CollisionWorld(panda, drawer.fixture)
    Q = np.asarray(drawer.joint_path.reached_dense(), float)
    g_row = int(np.asarray(drawer.joint_path.waypoint_index)[1])
    rows = Q[g_row:] if which == "follower" else Q[: g_row + 1]
    q_grasp = Q[g_row]
    fn = world.follower(q_grasp) if which == "follower" else world.approach_state(q_grasp)
    rng = np.random.default_rng(4)
    hits = 0
    for k in range(8):
        P = rows if k == 0 else _shifted(world, rows, rng, 0.05 * k)
        a = world.first_collision(P, fn)
        n_a = world.last_samples
        b = world.first_collision(P, _generic(fn))
        n_b = world.last_samples
        assert n_a == n_b
        assert (a is None) == (b is None)
        if a is not None:
            hits += 1
            assert (a.row, a.fraction, a.bodies) == (b.row, b.fraction, b.bodies)
    assert world.first_collision(rows, fn) is None  # the planned path itself is free
    assert hits >= 1  # some perturbed paths collide
    # the world is left consistent: at rest, the drawer shut, nothing in contact at home
    assert not world.in_collision(panda.q_home)
    assert world.first_collision(rows, fn) is None


def test_obstacle_through_the_base_is_a_collision_result(panda, drawer):
    """A crate around Panda's base link (which no joint moves): the base's geometry is paired
    with the world, so every motion reports it at row 0, the plan fails with reason
    "collision" naming both bodies, and the transit from home returns at once instead of
    searching until its budget runs out."""
    crate = obstacles_from_json(
        [{"name": "crate", "kind": "box", "size": [0.3, 0.3, 0.1], "position": [0, 0, 0.05]}]
    )
    world = CollisionWorld(panda, drawer.fixture, crate)
    assert world.fixed_contacts == (("panda_link0_0", "crate"),)
    assert not world.in_collision(panda.q_home)  # one posture's moving geometry only
    Q = np.asarray(drawer.joint_path.reached_dense(), float)
    hit = world.first_collision(Q)
    assert hit is not None and hit.row == 0 and hit.bodies == ("panda_link0_0", "crate")
    assert world.any_collision(Q) is not None
    tr = plan_transit(world, panda.q_home, Q[0])
    assert not tr.success and tr.reason == "collision" and "crate" in tr.detail
    assert tr.planning_ms < 500  # no search: far below the 1 s budget
    for start_q in (None, "home"):
        plan = plan_interaction(
            panda,
            template_prediction(DRAWER),
            Placement(0.6),
            PlanOptions(),
            obstacles=crate,
            start_q=start_q,
        )
        assert not plan.success
        f = plan.failure
        assert f["reason"] == "collision" and f["bodies"] == ["panda_link0_0", "crate"]
    free = CollisionWorld(panda, drawer.fixture)
    assert free.fixed_contacts == ()
