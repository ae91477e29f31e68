"""The differential-IK QP as matrices: task Jacobian against finite differences, H and g,
bounds, and the same step from every back end."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pinocchio as pin
import pytest
import qpsolvers

import robots
from retarget.errors import IkInputError, InvalidIkOptionError
from retarget.ik import IkOptions, IkProblem, build_ik_problem, constrained_rows, task_error
from retarget.ik.solver import DifferentialIk


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda", geometry="none")


@pytest.fixture(scope="module")
def kinova():
    return robots.load_robot("kinova", geometry="none")


def _target_near(robot, q, rng, dp=0.1, dr=0.3):
    T = robot.tool_pose(q)
    return pin.SE3(
        T.rotation @ pin.exp3(rng.uniform(-dr, dr, 3)), T.translation + rng.uniform(-dp, dp, 3)
    )


@pytest.mark.parametrize("name", ["panda", "kinova"])
@pytest.mark.parametrize("free", [None, np.array([False, False, True])])
def test_task_jacobian_matches_finite_differences(name, free, panda, kinova):
    robot = panda if name == "panda" else kinova
    rng = np.random.default_rng(3)
    P = IkProblem(robot, IkOptions(), free)
    worst = 0.0
    for _ in range(5):
        q = robot.random_configuration(rng)
        target = _target_near(robot, q, rng)
        P.set_target(target)
        P.evaluate(q)
        P.assemble(q)
        J = P.Jw.copy()  # unit weights: W½ Je = Je
        h = 1e-6
        fd = np.zeros_like(J)
        for i in range(robot.nv):
            d = np.zeros(robot.nv)
            d[i] = h
            e_plus = task_error(target, robot.tool_pose(pin.integrate(robot.model, q, d)), free)
            e_minus = task_error(target, robot.tool_pose(pin.integrate(robot.model, q, -d)), free)
            fd[:, i] = (e_plus - e_minus) / (2 * h)
        worst = max(worst, float(np.abs(fd - J).max()))
    assert worst < 1e-7


def test_qp_matrices(panda):
    # No limit margin here (tests/retarget/path/test_tolerance.py checks the margin bounds).
    o = IkOptions(damping=1e-4, lm_damping=0.1, posture_weight=0.0, limit_margin_fraction=0.0)
    rng = np.random.default_rng(0)
    q = panda.random_configuration(rng)
    target = _target_near(panda, q, rng)
    problem = build_ik_problem(panda, q, target, o)
    P = IkProblem(panda, o)
    P.set_target(target)
    P.evaluate(q)
    P.assemble(q)
    e = task_error(target, panda.tool_pose(q))
    mu = 1e-4 + 0.1 * float(e @ e)
    assert np.allclose(problem.P, P.Jw.T @ P.Jw + mu * np.eye(7), atol=1e-12)
    assert np.allclose(problem.q, P.Jw.T @ e, atol=1e-12)
    assert np.allclose(problem.P, problem.P.T)
    assert np.linalg.eigvalsh(problem.P).min() >= 1e-4 - 1e-12
    step = panda.v_max * o.dt
    assert np.allclose(problem.lb, np.maximum(-step, panda.q_min - q))
    assert np.allclose(problem.ub, np.minimum(step, panda.q_max - q))
    assert np.all(problem.lb <= 0) and np.all(problem.ub >= 0)


def test_posture_term_fades_with_the_error(panda):
    o = IkOptions(posture_weight=1e-2, posture_fade=0.1, damping=1e-6, lm_damping=0.0)
    q = panda.q_home.copy()
    q[0] += 0.5
    P = IkProblem(panda, o)
    T = panda.tool_pose(q)
    P.set_target(T)  # zero task error: the posture term must vanish
    P.evaluate(q)
    P.assemble(q)
    assert np.allclose(P.g, 0.0, atol=1e-12)
    far = pin.SE3(T.rotation, T.translation + np.array([0.5, 0.0, 0.0]))
    P.set_target(far)  # error 0.5 m > fade: full posture weight
    P.update_error()
    P.assemble(q)
    jw_e = P.Jw.T @ P.e6
    assert np.allclose(P.g - jw_e, -1e-2 * pin.difference(panda.model, q, panda.q_home))


def test_continuous_joints_have_only_velocity_bounds(kinova):
    P = IkProblem(kinova, IkOptions())
    q = kinova.q_home
    P.set_target(kinova.tool_pose(q))
    P.evaluate(q)
    P.assemble(q)
    step = kinova.v_max * IkOptions().dt
    free = ~kinova.has_position_limit
    assert free.sum() == 3
    assert np.allclose(P.lb[free], -step[free]) and np.allclose(P.ub[free], step[free])
    assert np.all(P.ub[~free] <= step[~free])


@pytest.mark.parametrize("binding", [False, True])
def test_every_back_end_gives_the_same_step(panda, binding):
    rng = np.random.default_rng(5)
    q = panda.q_home.copy()
    dp = 0.6 if binding else 0.02
    target = _target_near(panda, q, rng, dp=dp, dr=0.05)
    o = IkOptions(dt=0.1)
    problem = build_ik_problem(panda, q, target, o)
    steps = {}
    for solver in ("daqp", "proxqp"):
        ik = DifferentialIk(panda, dataclasses.replace(o, solver=solver))
        P = ik.problem
        P.set_target(target)
        P.evaluate(q)
        P.assemble(q)
        steps[solver] = ik.backend(P)
    tight = {"daqp": {}, "proxqp": {"eps_abs": 1e-12}, "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10}}
    for name, settings in tight.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = qpsolvers.solve_problem(problem, solver=name, **settings)
        assert sol.found
        steps[f"qpsolvers:{name}"] = sol.x
    ref = steps["qpsolvers:daqp"]
    active = np.isclose(ref, problem.lb) | np.isclose(ref, problem.ub)
    assert active.any() == binding
    for name, x in steps.items():
        assert np.abs(x - ref).max() < (1e-5 if "osqp" in name else 1e-8), name


def test_constrained_rows_and_bad_inputs(panda):
    assert constrained_rows(None).tolist() == [0, 1, 2, 3, 4, 5]
    assert constrained_rows(np.array([False, False, True])).tolist() == [0, 1, 2, 3, 4]
    assert constrained_rows(np.array([True, True, True])).tolist() == [0, 1, 2]
    with pytest.raises(IkInputError, match="free_axes"):
        constrained_rows(np.array([1, 0, 0]))
    with pytest.raises(IkInputError, match="SE3"):
        build_ik_problem(panda, panda.q_home, np.eye(4))
    with pytest.raises(IkInputError, match=r"\(7,\)"):
        build_ik_problem(panda, np.zeros(6), pin.SE3.Identity())


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("dt", 0.0),
        ("damping", 0.0),
        ("tol_position", -1.0),
        ("max_iterations", 0),
        ("solver", "cvxopt"),
        ("least_travel_of", 0),
        ("lm_damping", float("nan")),
    ],
)
def test_options_are_validated(field, value):
    with pytest.raises(InvalidIkOptionError, match=field):
        IkOptions(**{field: value})
