"""Every built-in arm loads, and Pinocchio's FK agrees with yourdfpy's on the same URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from robots import builtin_arms, load_robot

ARMS = sorted(builtin_arms())
REQUIRED = {"panda", "ur3", "ur5", "ur10", "kinova", "xarm7", "z1"}


def test_required_arms_are_built_in():
    assert REQUIRED <= set(ARMS)


@pytest.fixture(scope="module", params=ARMS)
def robot(request):
    return load_robot(request.param)


@pytest.mark.slow
def test_shapes_and_limits(robot):
    nv, nq = robot.nv, robot.nq
    assert len(robot.joint_names) == nv
    assert robot.q_min.shape == robot.q_max.shape == robot.q_home.shape == (nq,)
    assert robot.v_max.shape == robot.a_max.shape == robot.has_position_limit.shape == (nv,)
    assert np.all(robot.v_max > 0) and np.all(robot.a_max > 0)
    assert robot.within_limits(robot.q_home)
    assert abs(np.linalg.norm(robot.approach_axis) - 1) < 1e-12
    assert abs(robot.approach_axis @ robot.closing_axis) < 1e-9
    assert robot.collision_model is not None and len(robot.collision_model.collisionPairs) > 0


def test_home_is_collision_free(robot):
    data = robot.new_data()
    gdata = pin.GeometryData(robot.collision_model)
    assert not pin.computeCollisions(
        robot.model, data, robot.collision_model, gdata, robot.q_home, True
    )


def test_fk_agrees_with_yourdfpy(robot):
    urdf = yourdfpy.URDF.load(
        robot.urdf_path, build_scene_graph=True, load_meshes=False, load_collision_meshes=False
    )
    rng = np.random.default_rng(7)
    root = urdf.base_link
    worst_p = worst_r = 0.0
    for _ in range(20):
        q = robot.random_configuration(rng)
        cfg = dict(robot.locked)
        cfg.update(zip(robot.joint_names, robot.angles(q), strict=True))
        urdf.update_cfg({k: v for k, v in cfg.items() if k in urdf.actuated_joint_names})
        T = urdf.get_transform(frame_to=robot.tool_frame, frame_from=root)
        M = robot.tool_pose(q)
        worst_p = max(worst_p, float(np.linalg.norm(T[:3, 3] - M.translation)))
        worst_r = max(worst_r, float(np.linalg.norm(pin.log3(T[:3, :3].T @ M.rotation))))
    assert worst_p < 1e-9, worst_p
    assert worst_r < 1e-9, worst_r


def test_approach_axis_points_away_from_the_wrist(robot):
    """Where the tool frame sits beyond the last joint, the approach axis points that way."""
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, robot.q_home)
    tool = data.oMf[robot.tool_frame_id]
    wrist = data.oMi[robot.model.frames[robot.tool_frame_id].parentJoint]
    offset = tool.rotation.T @ (tool.translation - wrist.translation)
    if np.linalg.norm(offset) < 0.03:
        pytest.skip(f"{robot.name}: tool frame on the last joint, no direction to check")
    assert offset @ robot.approach_axis / np.linalg.norm(offset) > 0.6


def test_continuous_joints_of_kinova():
    r = load_robot("kinova")
    assert r.nq == 9 and r.nv == 6
    assert r.joint_types.count("continuous") == 3
    q0 = r.q_home
    dq = np.linspace(0.1, 0.6, 6)
    q1 = r.integrate(q0, dq)
    np.testing.assert_allclose(r.difference(q0, q1), dq, atol=1e-12)
    np.testing.assert_allclose(r.configuration(r.angles(q1)), q1, atol=1e-12)


def test_angle_limits_are_the_model_limits_and_new_arrays_each_call(robot):
    """angle_limits() is read from the model once and handed out as new arrays: a caller that
    changes what it got does not change the robot's limits."""
    lo, hi = robot.angle_limits()
    m = robot.model
    for j in range(1, m.njoints):
        iq, iv = m.idx_qs[j], m.idx_vs[j]
        if m.nqs[j] == 1:
            assert (lo[iv], hi[iv]) == (robot.q_min[iq], robot.q_max[iq])
        else:  # continuous
            assert lo[iv] == -np.inf and hi[iv] == np.inf
    lo[:] = 0.0
    hi[:] = 0.0
    lo2, hi2 = robot.angle_limits()
    assert np.all(lo2 < hi2) and lo2 is not lo
