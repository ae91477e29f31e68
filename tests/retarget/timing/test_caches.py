"""What the timing and path-measure stages build once and reuse never hands out a stale
answer: toppra's constraint pair per limits, the FK Data per model, the spline's three orders
from one piece lookup, the joined trajectory's evaluation by slices."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import retarget.timing.coordinates as coordinates
import retarget.timing.toppra as timing
import robots
from retarget.path.segment import tool_poses as _tool_poses
from retarget.plan.phases import PhasePiece, assemble_phases
from retarget.timing import TimingOptions, time_parameterize
from retarget.timing.spline import CubicSplinePath


@pytest.fixture(scope="module")
def panda():
    return robots.load_robot("panda", geometry="none")


@pytest.fixture(scope="module")
def ur5():
    return robots.load_robot("ur5", geometry="none")


def _path(robot, seed: int, n: int = 12) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = robot.angle_limits()
    mid = np.where(np.isfinite(lo), 0.5 * (lo + hi), 0.0)
    steps = np.cumsum(rng.uniform(-0.08, 0.08, (n, robot.model.nv)), axis=0)
    return mid + steps


def _same(a, b) -> bool:
    return (
        a.t.tobytes() == b.t.tobytes()
        and a.q.tobytes() == b.q.tobytes()
        and (a.qd.tobytes() == b.qd.tobytes() and a.qdd.tobytes() == b.qdd.tobytes())
    )


def test_constraint_pair_follows_the_limits(panda):
    Q = _path(panda, 1)
    slow = TimingOptions(speed=0.5)
    timing._CONSTRAINTS.clear()
    fresh_slow = time_parameterize(panda, Q, slow)
    fast = time_parameterize(panda, Q)  # other limits: another pair
    again = time_parameterize(panda, Q, slow)  # the cached pair of the first call
    assert len(timing._CONSTRAINTS) == 2
    assert _same(fresh_slow, again)
    # Half the speed, a quarter of the acceleration: twice as long (to TOPP-RA's grid).
    assert fresh_slow.duration == pytest.approx(2.0 * fast.duration, rel=1e-5)
    timing._CONSTRAINTS.clear()
    assert _same(time_parameterize(panda, Q), fast)


def test_tool_poses_per_model_are_pinocchios(panda, ur5):
    for robot, seed in ((panda, 2), (ur5, 3), (panda, 4)):  # the cache switches models
        Q = _path(robot, seed, 20)
        Q[7:10] = Q[6]  # a dwell: FK once, its pose repeated
        p, R = _tool_poses(robot, Q)
        data = robot.model.createData()
        for i, q in enumerate(Q):
            pin.forwardKinematics(robot.model, data, q)
            M = pin.updateFramePlacement(robot.model, data, robot.tool_frame_id)
            assert p[i].tobytes() == M.translation.tobytes()
            assert R[i].tobytes() == M.rotation.tobytes()
    p, R = _tool_poses(panda, np.empty((0, panda.model.nq)))
    assert p.shape == (0, 3) and R.shape == (0, 3, 3)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 9, 40])
def test_spline_orders_are_the_three_calls(n):
    rng = np.random.default_rng(n)
    s = np.cumsum(rng.uniform(0.05, 1.0, n)) - 0.05
    X = rng.standard_normal((n, 7))
    sp = CubicSplinePath(s, X)
    q = np.concatenate([rng.uniform(s[0] - 0.5, s[-1] + 0.5, 300), s])
    for got, order in zip(sp.orders(q), (0, 1, 2), strict=True):
        assert got.tobytes() == sp(q, order).tobytes()


def test_joined_evaluation_by_slices_is_by_masks(panda):
    Q = _path(panda, 5, 16)
    o = TimingOptions()
    pieces = [
        PhasePiece("approach", Q[:8]),
        PhasePiece("grasp", Q[7:8], 0.3),
        PhasePiece("interaction", Q[7:]),
        PhasePiece("retreat", Q[-1:][[0, 0]] + [[0.0] * 7, [0.05] * 7]),
    ]
    traj = assemble_phases(panda, pieces, o).trajectory
    ts = np.linspace(0.0, traj.duration, 2001)
    sliced = traj.exact_profile(ts)  # sorted: one slice a piece
    shuffled = np.random.default_rng(0).permutation(len(ts))
    masked = traj.exact_profile(ts[shuffled])  # unsorted: the masks
    for a, b in zip(sliced, masked, strict=True):
        assert a[shuffled].tobytes() == b.tobytes()
    # The pieces' own motion: moving in the approach, still in the grasp dwell.
    phases = {p.name: p for p in assemble_phases(panda, pieces, o).phases}
    g = phases["grasp"]
    in_grasp = (ts > g.t_start + 1e-3) & (ts < g.t_end - 1e-3)
    in_approach = ts < phases["approach"].t_end - 1e-3
    assert in_grasp.sum() > 100 and np.abs(sliced[1][in_grasp]).max() == 0.0
    assert np.abs(sliced[1][in_approach]).max() > 0.1


def test_layouts_and_coordinate_maps_per_model(panda):
    kinova = robots.load_robot("kinova", geometry="none")  # continuous joints: cos, sin
    for robot in (panda, kinova, panda, kinova):
        layout = coordinates.joint_layout(robot.model)
        assert layout == coordinates._read_layout(robot.model)
        coords = coordinates.coordinate_map(layout)
        assert coords.nq == robot.model.nq and coords.nv == robot.model.nv
        assert coords.vector_space == (robot.model.nq == robot.model.nv)
    assert not coordinates.coordinate_map(coordinates.joint_layout(kinova.model)).vector_space
    with pytest.raises(ValueError):  # shared: read-only
        coordinates.coordinate_map(coordinates.joint_layout(panda.model)).lin_v[0] = 3
