"""Solving one pose: the error falls at every step, random reachable poses are reached, free
axes are free, continuous joints work, back ends agree."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import robots
from retarget.errors import IkInputError
from retarget.ik import DifferentialIk, FailureReason, IkOptions, solve_pose


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda", geometry="none")


@pytest.fixture(scope="module")
def kinova():
    return robots.load_robot("kinova", geometry="none")


@pytest.fixture(scope="module")
def ur5():
    return robots.load_robot("ur5", geometry="none")


def _fk_errors(robot, q, target, free=None):
    T = robot.tool_pose(q)
    w = pin.log3(target.rotation.T @ T.rotation)
    if free is not None:
        w = w[~free]
    return float(np.linalg.norm(T.translation - target.translation)), float(np.linalg.norm(w))


def test_error_falls_monotonically(panda):
    ik = DifferentialIk(panda, IkOptions())
    T = panda.tool_pose(panda.q_home)
    target = pin.SE3(
        T.rotation @ pin.exp3(np.array([0.2, -0.3, 0.4])),
        T.translation + np.array([0.15, -0.2, -0.1]),
    )
    ik.reset(panda.q_home)
    P = ik.problem
    P.set_target(target)
    P.update_error()
    errors = [P.position_error + P.orientation_error]
    for _ in range(30):
        P.assemble(ik.q)
        ik.q = pin.integrate(panda.model, ik.q, ik.backend(P))
        P.evaluate(ik.q)
        errors.append(P.position_error + P.orientation_error)
        if P.position_error < 1e-9 and P.orientation_error < 1e-9:
            break
    errors = np.array(errors)
    assert errors[-1] < 1e-9
    assert np.all(np.diff(errors) < 0), errors
    # Superlinear at the end (Gauss-Newton near the solution): the last steps shrink the
    # error by orders of magnitude.
    tail = errors[errors < 1e-2]
    assert len(tail) >= 3 and tail[-1] < 1e-3 * tail[-2] and tail[-2] < 1e-2 * tail[-3]


@pytest.mark.parametrize("name", ["panda", "ur5", "kinova"])
def test_random_reachable_poses_are_reached(name, panda, ur5, kinova):
    robot = {"panda": panda, "ur5": ur5, "kinova": kinova}[name]
    rng = np.random.default_rng(11)
    # Targets of postures anywhere within the limits: no limit margin.
    o = IkOptions(tol_position=1e-6, tol_orientation=1e-6, limit_margin_fraction=0.0)
    ik = DifferentialIk(robot, o)
    restarts = []
    for _ in range(40):
        target = robot.tool_pose(robot.random_configuration(rng))
        sol = ik.solve(target, robot.mid_configuration(), rng=rng, restarts=50)
        assert sol.converged and sol.reason is None
        pe, re = _fk_errors(robot, sol.q, target)
        assert pe <= 1e-5 and re <= 1e-5
        assert robot.within_limits(sol.q, tol=1e-12)
        restarts.append(sol.restarts)
    assert np.mean(np.array(restarts) == 0) > 0.6  # most need no restart


def test_continuous_joints_stay_on_the_circle(kinova):
    rng = np.random.default_rng(2)
    target = kinova.tool_pose(kinova.random_configuration(rng))
    sol = solve_pose(kinova, target, kinova.q_home, rng=rng, restarts=20)
    assert sol.converged
    q = sol.q
    for j in range(1, kinova.model.njoints):
        if kinova.model.nqs[j] == 2:
            i = kinova.model.idx_qs[j]
            assert abs(q[i] ** 2 + q[i + 1] ** 2 - 1.0) < 1e-12


def test_free_axis_is_free(panda):
    free = np.array([False, False, True])  # the Panda's approach axis is its tool z
    q0 = panda.q_home.copy()
    T0 = panda.tool_pose(q0)
    turned = pin.SE3(T0.rotation @ pin.exp3(np.array([0.0, 0.0, 1.0])), T0.translation)
    # Already there: a turn about the free axis is no error, no step is taken.
    ik = DifferentialIk(panda, IkOptions(), free)
    ik.reset(q0)
    assert ik.converge(turned, 1e-9, 1e-9, 5)
    assert ik.iterations == 0 and ik.problem.orientation_error < 1e-12
    assert np.array_equal(ik.q, q0)
    # Constrained, the same target needs steps and ends turned.
    ik_all = DifferentialIk(panda, IkOptions())
    ik_all.reset(q0)
    assert ik_all.converge(turned, 1e-7, 1e-7, 50) and ik_all.iterations > 0
    # Moved and turned: the approach axis is matched, the turn about it is not fought.
    moved = pin.SE3(
        T0.rotation @ pin.exp3(np.array([0.3, 0.0, 1.0])),
        T0.translation + np.array([0.05, 0.05, 0.0]),
    )
    sol = solve_pose(panda, moved, q0, free_axes=free)
    assert sol.converged
    T = panda.tool_pose(sol.q)
    assert np.linalg.norm(T.translation - moved.translation) < 1e-6
    assert np.degrees(np.arccos(np.clip(T.rotation[:, 2] @ moved.rotation[:, 2], -1, 1))) < 1e-3
    spin = pin.log3(moved.rotation.T @ T.rotation)
    assert abs(spin[2]) > 0.1  # it kept (part of) its own turn about the free axis


def test_unreachable_pose_is_a_result(panda):
    target = pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.5]))
    sol = solve_pose(panda, target, panda.q_home)
    assert not sol.converged
    assert sol.reason in (FailureReason.OUT_OF_REACH, FailureReason.JOINT_LIMIT)
    assert sol.position_error > 1.0


def test_joint_limit_is_named(panda):
    # The same arm with every joint held within ±0.05 rad of home cannot reach 20 cm away.
    tight = dataclasses.replace(
        panda,
        q_min=panda.q_home - 0.05,
        q_max=panda.q_home + 0.05,
        has_position_limit=np.ones(7, bool),
    )
    T = panda.tool_pose(panda.q_home)
    target = pin.SE3(T.rotation, T.translation + np.array([0.2, 0.0, 0.0]))
    ik = DifferentialIk(tight, IkOptions())
    ik.reset(tight.q_home)
    assert not ik.converge(target, 1e-6, 1e-5, 40)
    assert ik.limit_margins().min() < 1e-9
    reason, detail = ik.classify_failure()
    assert reason is FailureReason.JOINT_LIMIT
    assert "limit" in detail and "panda_joint" in detail


def test_back_ends_agree_on_a_solve(panda):
    rng = np.random.default_rng(4)
    target = panda.tool_pose(panda.random_configuration(rng))
    qs = {}
    for solver in ("daqp", "proxqp", "qpsolvers:daqp"):
        sol = solve_pose(panda, target, panda.q_home, IkOptions(solver=solver))
        assert sol.converged, solver
        qs[solver] = sol.q
    assert np.abs(qs["daqp"] - qs["proxqp"]).max() < 1e-6
    assert np.abs(qs["daqp"] - qs["qpsolvers:daqp"]).max() < 1e-9


def test_solve_input_errors(panda):
    with pytest.raises(IkInputError, match="SE3"):
        solve_pose(panda, np.eye(4))
    with pytest.raises(IkInputError, match="not installed"):
        DifferentialIk(panda, IkOptions(solver="qpsolvers:nonexistent"))
    with pytest.raises(IkInputError, match="Generator"):
        DifferentialIk(panda).solve(pin.SE3(np.eye(3), np.array([3.0, 0, 0])), restarts=2)
