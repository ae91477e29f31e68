"""The motion bound's promise, checked by fine forward kinematics: between two consecutive
collision checks along a straight joint step no point of any arm geometry moves more than
``max_step`` (each geometry's bounding sphere: its centre's arc length plus its radius times
the angle its link turns through)."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from urdf_factory import write_urdf

from retarget.world import MotionBound
from retarget.world.motion import _arm_spheres
from robots import load_robot

STEP = 0.005


@pytest.fixture(scope="module")
def arms(tmp_path_factory):
    out = {n: load_robot(n, geometry="collision") for n in ("panda", "ur5", "kinova", "xarm7")}
    urdf = write_urdf(tmp_path_factory.mktemp("arm") / "slide.urdf")  # a prismatic arm joint
    out["slide"] = load_robot(urdf, geometry="collision")
    return out


def _sweeps(robot, q0, q1, fractions, fine: int = 16) -> np.ndarray:
    """(len(fractions), G) the largest sphere-surface travel bound (centre chord sum + radius
    × turned angle, by FK at ``fine`` points per interval) between consecutive checks."""
    model, data = robot.model, robot.model.createData()
    spheres = _arm_spheres(robot.collision_model)
    radii = np.array([s[2] for s in spheres])
    edges = np.concatenate([[0.0], fractions])
    out = []
    for a, b in itertools.pairwise(edges):
        cs, Rs = [], []
        for f in np.linspace(a, b, fine + 1):
            pin.forwardKinematics(model, data, pin.interpolate(model, q0, q1, float(f)))
            cs.append([data.oMi[k].act(c) for k, c, _ in spheres])
            Rs.append([data.oMi[k].rotation.copy() for k, _, _ in spheres])  # .rotation: a view
        cs, Rs = np.array(cs), np.array(Rs)  # (fine + 1, G, 3), (fine + 1, G, 3, 3)
        travel = np.linalg.norm(np.diff(cs, axis=0), axis=2).sum(axis=0)
        rel = np.einsum("tgji,tgjk->tgik", Rs[:-1], Rs[1:])  # R_t^T R_{t+1}
        cos = np.clip((np.trace(rel, axis1=2, axis2=3) - 1) / 2, -1, 1)
        turned = np.arccos(cos).sum(axis=0)
        out.append(travel + radii * turned)
    return np.array(out)


def _step(robot, rng, scale):
    q0 = robot.random_configuration(rng)
    q1 = pin.interpolate(robot.model, q0, robot.random_configuration(rng), scale)
    return q0, q1


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "ur5", "kinova", "xarm7", "slide"])
def test_no_point_moves_more_than_max_step_between_checks(arms, name):
    robot = arms[name]
    bound = MotionBound(robot.model, robot.collision_model)
    assert bound.exact
    rng = np.random.default_rng(11)
    worst = 0.0
    for scale in (0.02, 0.1, 0.4, 1.0):  # short dense-path rows to whole transits
        for _ in range(2):
            q0, q1 = _step(robot, rng, scale)
            fr = bound.fractions(q0, q1, STEP)
            assert fr[-1] == 1.0 and np.all(np.diff(fr) > 0)
            worst = max(worst, float(_sweeps(robot, q0, q1, fr).max()))
    assert worst <= STEP * (1 + 1e-9)
    assert worst > 0.3 * STEP  # a bound, not a wildly loose one


@pytest.mark.slow
@settings(
    max_examples=8,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(seed=st.integers(0, 2**31 - 1), scale=st.floats(0.005, 1.0), name=st.sampled_from(
    ["panda", "ur5", "kinova", "slide"]))  # fmt: skip
def test_the_bound_holds_on_hypothesis_steps(arms, seed, scale, name):
    robot = arms[name]
    bound = MotionBound(robot.model, robot.collision_model)
    q0, q1 = _step(robot, np.random.default_rng(seed), scale)
    fr = bound.fractions(q0, q1, STEP)
    assert _sweeps(robot, q0, q1, fr, fine=12).max() <= STEP * (1 + 1e-9)


def test_fewer_checks_than_the_configuration_free_bound(arms):
    """On Panda's random whole-range steps the FK bound places far fewer checks than the
    reach weights alone (Σ w_i |Δq_i| / max_step), and its displacement bounds the sweep."""
    robot = arms["panda"]
    bound = MotionBound(robot.model, robot.collision_model)
    rng = np.random.default_rng(5)
    ratios = []
    for _ in range(6):
        q0, q1 = _step(robot, rng, 1.0)
        dv = np.abs(pin.difference(robot.model, q0, q1))
        ratios.append(len(bound.fractions(q0, q1, STEP)) / np.ceil(dv @ bound.weights / STEP))
        total = _sweeps(robot, q0, q1, np.array([1.0]), fine=400).max()
        assert total <= bound.displacement(q0, q1) + 1e-9
    assert np.median(ratios) < 0.6
