"""IK along a path: waypoints reached within 0.01 mm / 0.01°, failures as results with their
reason, several starts, the quarter arc, joint jumps, self-collision, continuous joints."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pinocchio as pin
import pytest

import robots
from predictor.templates import motion_template
from retarget.errors import IkInputError
from retarget.ik import FailureReason, IkOptions, SelfCollisionChecker, solve_path
from retarget.path.grasp import grasp_presets
from retarget.path.waypoints import build_waypoints


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda")


@pytest.fixture(scope="module")
def kinova():
    return robots.load_robot("kinova", geometry="none")


def _path(robot, motion, start=(0.6, 0.0, 0.5), overrides=None, **template):
    presets = grasp_presets(overrides)
    return build_waypoints(
        np.array(start),
        motion_template(motion, **template),
        presets[motion],
        robot.approach_axis,
        robot.closing_axis,
        points=32,
        approach=False,
    )


def _check_reached(robot, path, jp, pos=1e-5, rot=1.745e-4):
    data = robot.new_data()
    free = np.asarray(path.free_axes, bool)
    for k in np.flatnonzero(jp.reached):
        T = robot.tool_pose(jp.q[k], data)
        target = path.poses[k]
        assert np.linalg.norm(T.translation - target.translation) <= pos
        w = pin.log3(target.rotation.T @ T.rotation)
        assert np.linalg.norm(w[~free]) <= rot
        assert robot.within_limits(jp.q[k], tol=1e-12)


def test_drawer_is_reached(panda):
    path = _path(panda, "pull open")
    jp = solve_path(panda, path)
    assert jp.success and jp.fraction == 1.0 and jp.first_failure is None
    assert jp.failure_reason is None and jp.reached.all()
    assert set(jp.status) == {"ok"}
    _check_reached(panda, path, jp)
    assert jp.position_error.max() <= 1e-6 and jp.orientation_error.max() <= 1e-5
    # The dense sequence holds the waypoints at waypoint_index.
    assert np.array_equal(jp.q_dense[jp.waypoint_index], jp.q)
    assert np.all(np.diff(jp.waypoint_index) >= 1)
    steps = np.abs(np.diff(jp.q_dense, axis=0)).max(axis=1)
    assert steps.max() <= IkOptions().max_joint_jump
    assert jp.joint_travel == pytest.approx(
        np.linalg.norm(np.diff(jp.q_dense, axis=0), axis=1).sum()
    )
    assert np.all(jp.manipulability > 1e-3) and np.all(jp.joint_margin >= 0)
    assert jp.starts_tried >= 1 and jp.iterations > 0
    # The achieved poses are the targets (no free axis here).
    for T, target in zip(jp.tool_poses, path.poses, strict=True):
        assert np.allclose(T.homogeneous, target.homogeneous, atol=1e-5)
    # Frozen arrays, JSON-ready diagnostics.
    with pytest.raises(ValueError):
        jp.q[0, 0] = 1.0
    d = json.loads(json.dumps(jp.to_dict()))
    assert d["success"] and len(d["waypoints"]) == 32


def test_same_seed_same_result(panda):
    path = _path(panda, "revolute open")
    a = solve_path(panda, path, IkOptions(seed=3))
    b = solve_path(panda, path, IkOptions(seed=3))
    assert np.array_equal(a.q, b.q) and a.start == b.start


def test_a_start_equal_to_home_is_solved_once(panda):
    """start_q = home (the demo's start): the first pose is solved from it once, not again as
    the "home" start; the result is the one without a start, iteration for iteration. The
    drawer's home run self-collides, so the search goes on past the home start."""
    from predictor.templates import template_prediction
    from retarget.plan.pipeline import Placement, plan_interaction

    plan = plan_interaction(panda, template_prediction("pull open drawer"), Placement(0.6))
    assert plan.joint_path.start not in ("home", "given")  # home's run was not taken
    given = solve_path(panda, plan.path, q_start=panda.q_home)
    none = solve_path(panda, plan.path)
    assert given.success and none.success and given.start == none.start
    assert np.array_equal(given.q, none.q) and np.array_equal(given.q_dense, none.q_dense)
    assert given.iterations == none.iterations and given.starts_tried == none.starts_tried


def test_least_travel_over_the_starts(panda):
    path = _path(panda, "pull open", start=(0.8, 0.0, 0.5))
    first = solve_path(panda, path)
    assert first.success and first.start == "home" and first.starts_tried == 1
    many = solve_path(panda, path, IkOptions(least_travel_of=4, max_starts=6, random_starts=8))
    assert many.success and many.starts_tried >= 2
    assert many.joint_travel <= first.joint_travel + 1e-12


def test_free_axis_path(panda):
    path = _path(panda, "mix")  # stirring from above: the turn about the approach is free
    assert path.free_axes.tolist() == [False, False, True]
    jp = solve_path(panda, path)
    assert jp.success
    _check_reached(panda, path, jp)


def test_unreachable_waypoint_is_a_result(panda):
    path = _path(panda, "pull open")
    poses = list(path.poses)
    k = 20
    poses[k] = pin.SE3(poses[k].rotation, poses[k].translation + np.array([0.0, 0.0, 1.5]))
    jp = solve_path(panda, poses, IkOptions(max_starts=1, backward_starts=0))
    assert not jp.success
    assert jp.first_failure == k and jp.fraction == pytest.approx(k / 32)
    assert jp.failure_reason in (FailureReason.OUT_OF_REACH, FailureReason.JOINT_LIMIT)
    assert jp.status[k] == jp.failure_reason.value and not jp.reached[k]
    assert jp.reached[:k].all()
    assert jp.reached[k + 1 :].any()  # it carried on past the failure and got back on track
    assert set(jp.status) <= {"ok"} | {r.value for r in FailureReason}
    assert jp.reached_count == k
    assert np.isfinite(jp.position_error).all()
    assert len(jp.reached_dense()) == jp.waypoint_index[k - 1] + 1


def test_quarter_arc_is_completed_without_a_jump(panda):
    """Panda, radius 0.4 m about a vertical axis from 0.6 m in front at 0.5 m, orientation fixed:
    local solvers stop 4 waypoints before the end with the wrist on its limits."""
    path = _path(
        panda, "revolute open", overrides={"revolute open": {"orientation": "fixed"}}, radius=0.4
    )
    # This arc needs the wrist within 3 % of its limit: no limit margin here (the default
    # 3 % margin makes it infeasible for every start).
    fine = IkOptions(max_step_position=0.02, max_step_rotation=0.1, limit_margin_fraction=0.0)
    local = solve_path(panda, path, dataclasses.replace(fine, max_starts=1, backward_starts=0))
    assert not local.success and local.first_failure == 28
    assert local.failure_reason is FailureReason.JOINT_LIMIT
    assert "panda_joint6" in local.failure_detail
    # The backward starts find the branch that reaches the end, smoothly.
    back = solve_path(panda, path, fine)
    assert back.success, (back.first_failure, back.failure_reason, back.failure_detail)
    assert back.start.startswith("backward from")
    _check_reached(panda, path, back)
    assert np.abs(np.diff(back.q_dense, axis=0)).max() < 0.1
    # With the default steps (the waypoints themselves, 2 cm apart) one forward start gets
    # through the wrist's near-singular stretch without a jump.
    jp = solve_path(panda, path, IkOptions(limit_margin_fraction=0.0))
    assert jp.success
    _check_reached(panda, path, jp)
    assert np.abs(np.diff(jp.q_dense, axis=0)).max() < IkOptions().max_joint_jump


def test_joint_jump_is_a_failure(panda):
    path = _path(panda, "revolute open")
    jp = solve_path(panda, path, IkOptions(max_joint_jump=0.01, max_starts=1, backward_starts=0))
    assert not jp.success and jp.failure_reason is FailureReason.JOINT_JUMP
    assert "moved" in jp.failure_detail and "panda_joint" in jp.failure_detail
    assert jp.first_failure >= 1


def test_self_collision_is_a_failure(panda):
    checker = SelfCollisionChecker(panda)
    assert checker.available and not checker.in_collision(panda.q_home)
    rng = np.random.default_rng(0)
    q = next(
        q for q in (panda.random_configuration(rng) for _ in range(200)) if checker.in_collision(q)
    )
    pairs = checker.colliding_pairs(q)
    assert pairs and all(a != b for a, b in pairs)
    target = panda.tool_pose(q)
    # (no limit margin: the random posture may lie within 3 % of a limit)
    options = IkOptions(max_starts=1, backward_starts=0, limit_margin_fraction=0.0)
    jp = solve_path(panda, [target, target], options, q_start=q)
    assert jp.start == "given"
    assert jp.failure_reason is FailureReason.SELF_COLLISION and jp.first_failure == 0
    assert "in contact" in jp.failure_detail
    off = solve_path(
        panda,
        [target, target],
        IkOptions(max_starts=1, backward_starts=0, check_self_collision=False),
        q_start=q,
    )
    assert off.success


def test_duplicate_waypoints(panda):
    path = _path(panda, "pull open")
    assert path.near_duplicate[1]  # grasp and first motion point coincide
    poses = list(path.poses)
    poses = poses[:10] + [poses[9]] * 3 + poses[10:]
    jp = solve_path(panda, poses)
    assert jp.success and len(jp.q) == 35
    assert np.allclose(jp.q[9], jp.q[12])


def test_continuous_joint_arm(kinova):
    path = _path(kinova, "revolute open", start=(0.5, 0.0, 0.4))
    jp = solve_path(kinova, path)
    assert jp.success, (jp.first_failure, jp.failure_reason, jp.failure_detail)
    _check_reached(kinova, path, jp)
    q = jp.q_dense
    for j in range(1, kinova.model.njoints):
        if kinova.model.nqs[j] == 2:
            i = kinova.model.idx_qs[j]
            assert np.allclose(q[:, i] ** 2 + q[:, i + 1] ** 2, 1.0, atol=1e-12)


def test_bad_inputs(panda):
    with pytest.raises(IkInputError, match="no pose"):
        solve_path(panda, [])
    with pytest.raises(IkInputError, match="SE3"):
        solve_path(panda, [np.eye(4)])
    with pytest.raises(IkInputError, match="not finite"):
        solve_path(panda, [pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0]))])
    with pytest.raises(IkInputError, match="q_start"):
        solve_path(panda, [pin.SE3.Identity()], q_start=np.zeros(3))
    with pytest.raises(IkInputError, match="IkOptions"):
        solve_path(panda, [pin.SE3.Identity()], options={"dt": 0.1})
