"""The fast paths of the collision checks agree with the plain ones."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scenes import SHELF_AND_BOX

from predictor.templates import template_prediction
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from retarget.world import CollisionWorld, WorldState, obstacles_from_json
from retarget.world.checks import _DYADIC, _bit_reversed
from robots import load_robot


@pytest.fixture(scope="module")
def scene():
    panda = load_robot("panda")
    plan = plan_interaction(
        panda, template_prediction("pull open drawer"), Placement(0.6), PlanOptions()
    )
    world = CollisionWorld(panda, plan.fixture, obstacles_from_json(SHELF_AND_BOX))
    return panda, plan, world


def _reference_order(n: int) -> list[int]:
    bits = max(1, (n - 1).bit_length())
    keys = [int(format(k, f"0{bits}b")[::-1], 2) for k in range(n)]
    return sorted(range(n), key=lambda k: keys[k])


def test_bit_reversed_order_is_the_coarse_to_fine_permutation():
    for n in range(1, 140):
        order = _bit_reversed(n)
        assert order == _reference_order(n)
        assert sorted(order) == list(range(n))
    assert _bit_reversed(0) == []
    # the dyadic pass: 15 distinct interior fractions, the midpoint first
    assert _DYADIC[0] == 0.5 and len(set(_DYADIC)) == 15 and 0 < min(_DYADIC) < max(_DYADIC) < 1


def test_broad_phase_answers_like_the_pairwise_check(scene):
    """The naive broad phase finds a contact exactly where the pair-by-pair check does,
    the grasp pairs switched off while grasping."""
    panda, plan, world = scene
    rng = np.random.default_rng(11)
    lo, hi = panda.angle_limits()
    g = int(plan.joint_path.waypoint_index[plan.path.labels.index("grasp")])
    q_grasp = plan.joint_path.q_dense[g]
    qs = [panda.configuration(rng.uniform(lo, hi)) for _ in range(60)]
    qs += [q_grasp, plan.joint_path.q[0], panda.q_home]
    hits = 0
    for state in (WorldState(), WorldState(grasping=True)):
        for q in qs:
            broad = world.in_collision(q, state)
            pairs = world.contacts(q, state)
            assert broad == bool(pairs), (state, pairs)
            hits += broad
    assert 10 < hits < 2 * len(qs) - 10  # both answers occur


def test_any_collision_agrees_with_first_collision(scene):
    """Along random straight motions (some through the shelf, box or drawer, some free),
    the coarse-first search finds a contact exactly when the in-order one does, and the
    contact it reports is a real one."""
    panda, plan, world = scene
    rng = np.random.default_rng(5)
    lo, hi = panda.angle_limits()
    free = [q for q in (panda.configuration(rng.uniform(lo, hi)) for _ in range(80))]
    free = [q for q in free if not world.in_collision(q, WorldState())][:14]
    outcomes = []
    for k in range(0, len(free) - 1, 2):
        Q = np.array([free[k], free[k + 1]])
        hit_any = world.any_collision(Q, WorldState())
        hit_first = world.first_collision(Q, WorldState())
        assert (hit_any is None) == (hit_first is None)
        if hit_any is not None:
            q = pin.interpolate(panda.model, Q[0], Q[1], hit_any.fraction)
            np.testing.assert_allclose(hit_any.q, q, atol=1e-12)
            assert world.in_collision(hit_any.q, WorldState())
        outcomes.append(hit_any is None)
    home_to_pregrasp = np.array([panda.q_home, plan.joint_path.q[0]])
    hit = world.any_collision(home_to_pregrasp, WorldState())
    assert hit is not None and "shelf" in hit.bodies  # the straight transit of the issue
    assert world.last_samples <= 1 + 2 + 15  # found by the coarse pass
    assert any(outcomes) and not all(outcomes)
