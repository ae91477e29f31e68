"""The closed-form timing of straight joint-space segments (retarget.timing.straight)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from retarget.timing import TimingOptions, check_limits, time_parameterize
from retarget.timing.straight import StraightProfile, time_straight
from robots import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def kinova():  # three continuous joints (cos, sin)
    return load_robot("kinova")


def test_profile_hand_computed():
    # 1 rad, v = 2 rad/s, a = 4 rad/s²: 0.5 rad accelerating to 2 rad/s takes 0.5 s, then
    # braking the same: a triangle of 1.0 s.
    tri = StraightProfile(2.0, 4.0)
    assert tri.t_c == 0.0
    assert tri.duration == pytest.approx(1.0, abs=1e-12)
    # v = 1 rad/s: 0.25 s (0.125 rad) up, 0.75 rad at 1 rad/s, 0.25 s down: 1.25 s.
    trap = StraightProfile(1.0, 4.0)
    assert trap.t_a == pytest.approx(0.25, abs=1e-12)
    assert trap.t_c == pytest.approx(0.75, abs=1e-12)
    assert trap.duration == pytest.approx(1.25, abs=1e-12)
    s, sd, sdd = trap(np.array([0.0, 0.25, 0.625, 1.0, 1.25]))
    np.testing.assert_allclose(sdd, [4.0, 0.0, 0.0, 0.0, -4.0], atol=1e-12)
    np.testing.assert_allclose(s, [0.0, 0.125, 0.5, 0.875, 1.0], atol=1e-12)
    np.testing.assert_allclose(sd, [0.0, 1.0, 1.0, 1.0, 0.0], atol=1e-12)


def _random_pairs(robot, n, seed):
    """n pairs of random configurations (Pinocchio's generator, seeded), within ±3 rad."""
    pin.seed(seed)
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    lo, hi = np.maximum(lo, -3.0), np.minimum(hi, 3.0)
    return [[pin.randomConfiguration(robot.model, lo, hi) for _ in range(2)] for _ in range(n)]


@pytest.mark.parametrize("speed", [1.0, 0.5])
def test_matches_toppra_and_meets_limits(panda, speed):
    o = TimingOptions(speed=speed)
    v = np.asarray(panda.v_max) * o.velocity_scale
    a = np.asarray(panda.a_max) * o.accel_scale
    for q0, q1 in _random_pairs(panda, 8, 3):
        tr = time_straight(panda, q0, q1, o)
        ref = time_parameterize(panda, np.array([q0, q1]), o)
        # time-optimal: never slower than TOPP-RA on its grid, within its discretisation
        assert tr.duration <= ref.duration * (1 + 1e-9)
        assert tr.duration >= 0.97 * ref.duration
        rep = check_limits(panda, tr, rate_hz=1000.0, v_max=v, a_max=a)
        assert rep.ok(1e-9)
        # optimal: a limit is met with equality somewhere
        assert max(rep.velocity, rep.acceleration) == pytest.approx(1.0, abs=1e-6)
        # on the segment, ends exact
        X = tr.sample(1000.0).positions_nv()
        d = X[-1] - X[0]
        u = (X - X[0]) @ d / (d @ d)
        assert np.abs(X - (X[0] + u[:, None] * d)).max() < 1e-12
        assert np.abs(tr.q[0] - q0).max() < 1e-12 and np.abs(tr.q[-1] - q1).max() < 1e-12
        assert np.abs(tr.qd[[0, -1]]).max() == 0.0


def test_continuous_joints_short_way(kinova):
    for q0, q1 in _random_pairs(kinova, 4, 5):
        tr = time_straight(kinova, q0, q1)
        s = tr.sample(1000.0)
        # the motion is pin.interpolate's (the collision check's), the short way round
        for f in (0.25, 0.5, 0.9):
            t = np.interp(f, [0, 1], [0, tr.duration])
            k = int(np.argmin(np.abs(s.t - t)))
            x = tr.exact_profile(np.array([s.t[k]]))[0][0]
            frac = (
                np.abs(pin.difference(kinova.model, q0, kinova.configuration(x))).max()
                / np.abs(pin.difference(kinova.model, q0, q1)).max()
            )
            assert 0.0 <= frac <= 1.0 + 1e-9
        np.testing.assert_allclose(tr.q[-1], q1, atol=1e-12)
        assert check_limits(kinova, tr, rate_hz=1000.0).ok(1e-9)


def test_no_motion_and_jerk(panda):
    q = panda.q_home
    tr = time_straight(panda, q, q)
    assert tr.duration == 0.0 and len(tr) == 1
    assert time_straight(panda, q, q + 0.1, TimingOptions(jerk_limit=True)) is None
    assert math.isfinite(time_straight(panda, q, q + 0.1).duration)
