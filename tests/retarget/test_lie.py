"""retarget.lie: the configuration arithmetic of the hot loops is pinocchio's, bit for bit,
on arms of revolute / prismatic joints (numpy), and pinocchio's own on the others."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from retarget import lie
from robots import load_robot


@pytest.mark.parametrize(("arm", "vector"), [("panda", True), ("ur5", True), ("kinova", False)])
def test_difference_and_integrate_are_pinocchio_bit_for_bit(arm, vector):
    robot = load_robot(arm, geometry="none")
    m = robot.model
    assert lie.is_vector_space(m) is vector
    rng = np.random.default_rng(11)
    Q = np.array([pin.randomConfiguration(m) for _ in range(40)])
    difference, integrate = lie.bound_ops(m)  # the hot loops' pair, decided once
    for q0, q1 in itertools.pairwise(Q):
        assert np.array_equal(lie.difference(m, q0, q1), pin.difference(m, q0, q1))
        assert np.array_equal(difference(q0, q1), pin.difference(m, q0, q1))
        v = rng.normal(size=m.nv) * rng.choice([1e-4, 1.0, 5.0])
        assert np.array_equal(lie.integrate(m, q0, v), pin.integrate(m, q0, v))
        assert np.array_equal(integrate(q0, v), pin.integrate(m, q0, v))
    D = lie.row_differences(m, Q)
    assert D.shape == (39, m.nv)
    ref = np.array([pin.difference(m, a, b) for a, b in itertools.pairwise(Q)])
    assert np.array_equal(D, ref)
    assert lie.row_differences(m, Q[:1]).shape == (0, m.nv)


@pytest.mark.parametrize("arm", ["panda", "kinova"])
def test_postures_between_rows_are_pinocchio_interpolate_bit_for_bit(arm):
    """The checks along a segment place their postures at once: on a revolute arm by
    q0 + f (q1 - q0), on an arm with continuous joints (Kinova) through pinocchio; either way
    exactly pinocchio.interpolate's configurations."""
    robot = load_robot(arm, geometry="none")
    m = robot.model
    assert lie.is_vector_space(m) == (arm == "panda")
    rng = np.random.default_rng(5)
    for _ in range(20):
        q0, q1 = pin.randomConfiguration(m), pin.randomConfiguration(m)
        f = np.sort(rng.uniform(size=9))
        Q = lie.interpolate(m, q0, q1, f)
        ref = np.array([pin.interpolate(m, q0, q1, float(x)) for x in f])
        assert np.array_equal(Q, ref)
    assert lie.interpolate(m, q0, q1, []).shape == (0, m.nq)
