"""A world's static layout (retarget.world.layout.Layout) is built once per scene and shared:
worlds of the same robot, fixture geometry and obstacles reuse it, each with its own copies of
what it moves; any change to the scene (an obstacle moved, a mesh file rewritten, the support
dropped, a switch of the screen) builds another. Shared or not, a world answers as one built
from scratch."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scenes import SHELF_AND_BOX

import retarget.collision.screen as ik_collision
import retarget.world.layout as world_module
from predictor.templates import template_prediction
from retarget.plan.pipeline import Placement, plan_interaction
from retarget.world import CollisionWorld, WorldState, obstacles_from_json
from robots import load_robot


@pytest.fixture(scope="module")
def scene():
    robot = load_robot("panda")
    plan = plan_interaction(robot, template_prediction("pull open drawer"), Placement(0.6))
    assert plan.success
    return robot, plan


def _postures(robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = (np.array(v, float) for v in robot.angle_limits())
    return np.array([robot.configuration(rng.uniform(lo, hi)) for _ in range(n)])


def test_same_scene_shares_the_layout_and_not_the_state(scene):
    robot, plan = scene
    obs = obstacles_from_json(SHELF_AND_BOX)
    a = CollisionWorld(robot, plan.fixture, obs)
    b = CollisionWorld(robot, plan.fixture, obstacles_from_json(SHELF_AND_BOX))
    assert a._layout is b._layout  # equal obstacles, a fixture object built apart: one layout
    assert a.geometry is not b.geometry and a.screen.geometry is not b.screen.geometry
    # Pull the drawer out in one world: the other's drawer stays shut.
    slide = plan.fixture.task_joint
    a.set_state(WorldState(fixture_q={slide: 0.25}))
    ia = a.geometry.getGeometryId("drawer/drawer_front")
    pa = a.geometry.geometryObjects[ia].placement.translation
    pb = b.geometry.geometryObjects[ia].placement.translation
    p0 = a._layout.geometry.geometryObjects[ia].placement.translation
    assert np.linalg.norm(pa - pb) == pytest.approx(0.25, abs=1e-9)
    np.testing.assert_array_equal(pb, p0)  # the shared template never moves
    # A grasp switched on in one world leaves the other's pairs as they were.
    a.set_state(WorldState(grasping=True))
    k = a._grasp_pairs[0]
    assert not a.geometry_data.activeCollisionPairs[k]
    assert b.geometry_data.activeCollisionPairs[k]


def test_a_changed_scene_builds_its_own_layout(scene, tmp_path):
    robot, plan = scene
    base = CollisionWorld(robot, plan.fixture, obstacles_from_json(SHELF_AND_BOX))
    moved = [dict(SHELF_AND_BOX[0], position=[0.75, 0.0, 0.31]), SHELF_AND_BOX[1]]
    other = CollisionWorld(robot, plan.fixture, obstacles_from_json(moved))
    assert other._layout is not base._layout
    no_support = CollisionWorld(
        robot, plan.fixture, obstacles_from_json(SHELF_AND_BOX), support=False
    )
    assert no_support._layout is not base._layout
    assert len(no_support.world_names) == len(base.world_names) - 1
    old = ik_collision.TWO_STAGE
    ik_collision.TWO_STAGE = False
    try:
        mesh_only = CollisionWorld(robot, plan.fixture, obstacles_from_json(SHELF_AND_BOX))
    finally:
        ik_collision.TWO_STAGE = old
    assert mesh_only.screen is None and base.screen is not None
    # A collision model changed in place (a pair removed) is another arm.
    arm = robot.collision_model
    pairs = [(cp.first, cp.second) for cp in arm.collisionPairs]
    arm.removeCollisionPair(arm.collisionPairs[0])
    try:
        pruned = CollisionWorld(robot, plan.fixture, obstacles_from_json(SHELF_AND_BOX))
        assert pruned._layout is not base._layout
        assert len(pruned.geometry.collisionPairs) == len(base.geometry.collisionPairs) - 1
    finally:
        arm.removeAllCollisionPairs()
        for a, b in pairs:
            arm.addCollisionPair(pin.CollisionPair(a, b))
    again = CollisionWorld(robot, plan.fixture, obstacles_from_json(SHELF_AND_BOX))
    assert again._layout is base._layout
    # A mesh obstacle rewritten on disk (same path) is read again.
    import trimesh

    path = tmp_path / "block.stl"
    trimesh.creation.box((0.1, 0.1, 0.1)).export(path)
    spec = [{"name": "block", "kind": "mesh", "mesh": str(path), "position": [0.4, 0.0, 0.4]}]
    first = CollisionWorld(robot, plan.fixture, obstacles_from_json(spec))
    again = CollisionWorld(robot, plan.fixture, obstacles_from_json(spec))
    assert again._layout is first._layout
    trimesh.creation.box((0.3, 0.3, 0.3)).export(path)
    stat = path.stat()
    import os

    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # a new modification time
    bigger = CollisionWorld(robot, plan.fixture, obstacles_from_json(spec))
    assert bigger._layout is not first._layout
    i = bigger.geometry.getGeometryId("block")
    assert bigger.geometry.geometryObjects[i].geometry.aabb_radius == pytest.approx(
        np.sqrt(3) * 0.15, rel=1e-6
    )


def test_a_world_on_a_shared_layout_answers_as_one_built_afresh(scene):
    robot, plan = scene
    obs = obstacles_from_json(SHELF_AND_BOX)
    CollisionWorld(robot, plan.fixture, obs)  # the layout cached
    shared = CollisionWorld(robot, plan.fixture, obs)
    world_module._LAYOUTS._entries.clear()
    fresh = CollisionWorld(robot, plan.fixture, obs)
    assert shared._layout is not fresh._layout
    Q = _postures(robot, 300, seed=5)
    for state in (WorldState(), WorldState(fixture_q={plan.fixture.task_joint: 0.2})):
        answers = [(shared.in_collision(q, state), fresh.in_collision(q, state)) for q in Q]
        assert all(x == y for x, y in answers)
        assert 20 < sum(x for x, _ in answers) < 290  # both kinds of posture are tested
        for q in Q[:40]:
            assert shared.contacts(q, state) == fresh.contacts(q, state)
    path = plan.joint_path
    follow_s, follow_f = shared.follower(path.q_dense[0]), fresh.follower(path.q_dense[0])
    hs = shared.first_collision(path.reached_dense(), follow_s)
    hf = fresh.first_collision(path.reached_dense(), follow_f)
    assert (hs is None) == (hf is None) and shared.last_samples == fresh.last_samples
    home = np.array([robot.q_home, path.q[0]])
    a, b = shared.any_collision(home), fresh.any_collision(home)
    assert a is not None and (a.row, a.fraction, a.pairs) == (b.row, b.fraction, b.pairs)
    assert pin.difference(robot.model, a.q, b.q).max() == 0.0
