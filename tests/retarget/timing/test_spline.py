"""retarget.timing.spline: the numpy-only not-a-knot cubic spline is scipy's CubicSpline (and
toppra's SplineInterpolator), to rounding, and speaks toppra's geometric-path protocol."""

from __future__ import annotations

import numpy as np
import pytest

from retarget.errors import InvalidTimingOptionError
from retarget.timing.spline import CubicSplinePath, PiecewisePolynomial, SplineInputError

scipy_interpolate = pytest.importorskip("scipy.interpolate")
CubicSpline = scipy_interpolate.CubicSpline


def _data(rng, n, cols=7, cubed=True):
    """Strictly increasing, very uneven s (cubed spacings: the slope system's LU then swaps
    rows) and points of unit scale."""
    dx = rng.uniform(1e-3, 1.0, n)
    s = np.cumsum(dx**3 if cubed else dx)
    X = rng.standard_normal((n, cols)) if cols else rng.standard_normal(n)
    return s, X


def _queries(rng, s):
    """Inside, on every knot, and beyond both ends (the end pieces extend)."""
    span = s[-1] - s[0]
    inside = rng.uniform(s[0], s[-1], 400)
    outside = np.array([s[0] - 0.3 * span, s[0] - 1e-9, s[-1] + 1e-9, s[-1] + 0.3 * span])
    return np.concatenate([inside, s, outside])


def _close(a, b, tol=1e-12):
    scale = max(1.0, float(np.abs(a).max()))
    return float(np.abs(a - b).max()) <= tol * scale


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 12, 61, 300])
def test_values_and_derivatives_match_scipy_cubic_spline(n):
    rng = np.random.default_rng(100 + n)
    s, X = _data(rng, n)
    ours = CubicSplinePath(s, X)
    ref = CubicSpline(s, X)  # bc_type "not-a-knot", toppra's default
    assert ours.cspl.c.shape == ref.c.shape == (4, n - 1, 7)
    assert _close(ref.c, ours.cspl.c)
    np.testing.assert_array_equal(ours.cspl.x, ref.x)
    t = _queries(rng, s)
    for order in (0, 1, 2):
        want = ref(t, order)
        got = ours(t, order)
        assert got.shape == (len(t), 7)
        assert _close(want, got), (n, order, float(np.abs(want - got).max()))
    assert _close(ref(t, 3), ours.cspl(t, 3))  # jerk.py reads the third derivative


def test_the_slopes_solve_is_scipys_to_the_last_bit_even_with_row_swaps():
    # The same LU with the same pivots (LAPACK gbsv's operations) and scipy's evaluation
    # order: the coefficients and values are bit-identical, so plans do not move at all.
    rng = np.random.default_rng(7)
    for _ in range(40):
        n = int(rng.integers(4, 40))
        s, X = _data(rng, n, cols=3)
        ours, ref = CubicSplinePath(s, X), CubicSpline(s, X)
        np.testing.assert_array_equal(ours.cspl.c, ref.c)
        t = _queries(rng, s)
        np.testing.assert_array_equal(ours(t, 0), ref(t))
        np.testing.assert_array_equal(ours(t, 1), ref.derivative()(t))
        np.testing.assert_array_equal(ours(t, 2), ref.derivative(2)(t))


def test_knots_interpolate_and_the_spline_is_c2_there():
    rng = np.random.default_rng(3)
    s, X = _data(rng, 25, cubed=False)
    sp = CubicSplinePath(s, X)
    np.testing.assert_allclose(sp(s), X, rtol=0, atol=1e-13)
    eps = 1e-7 * np.diff(s).min()
    for order in (0, 1, 2):
        left, right = sp(s[1:-1] - eps, order), sp(s[1:-1] + eps, order)
        scale = np.abs(sp(s, order)).max()
        assert np.abs(left - right).max() <= 1e-5 * scale  # continuous through each knot
    # Not-a-knot: the third derivative does not jump at the second and last-but-one knots.
    d3 = sp.cspl(np.array([s[1] - eps, s[1] + eps, s[-2] - eps, s[-2] + eps]), 3)
    np.testing.assert_allclose(d3[0], d3[1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(d3[2], d3[3], rtol=1e-9, atol=1e-9)


def test_two_points_give_the_line_and_three_the_parabola():
    line = CubicSplinePath([0.0, 2.0], [[1.0, -1.0], [3.0, 5.0]])
    t = np.linspace(-1.0, 3.0, 9)
    np.testing.assert_allclose(line(t), np.outer(t, [1.0, 3.0]) + np.array([1.0, -1.0]), atol=1e-15)
    np.testing.assert_allclose(line(t, 2), 0.0, atol=0)
    s = np.array([0.0, 0.4, 1.0])
    y = 2.0 * s**2 - s + 0.5
    para = CubicSplinePath(s, y)
    t = np.linspace(-0.5, 1.5, 11)
    np.testing.assert_allclose(para(t), 2.0 * t**2 - t + 0.5, atol=1e-14)
    np.testing.assert_allclose(para(t, 2), 4.0, atol=1e-13)


def test_one_dimensional_points_and_scalar_queries_keep_scipys_shapes():
    rng = np.random.default_rng(11)
    s, y = _data(rng, 9, cols=0, cubed=False)
    ours, ref = CubicSplinePath(s, y), CubicSpline(s, y)
    t = rng.uniform(s[0], s[-1], (4, 5))
    assert ours(t).shape == ref(t).shape == (4, 5)
    assert _close(ref(t, 1), ours(t, 1))
    assert ours.dof == 1
    s2, X = _data(rng, 9, cols=4, cubed=False)
    sp = CubicSplinePath(s2, X)
    mid = float(s2[3] + 0.25 * (s2[4] - s2[3]))
    assert sp(mid).shape == (4,)
    assert _close(CubicSpline(s2, X)(mid, 2), sp(mid, 2))


def test_the_geometric_path_protocol_toppra_reads():
    rng = np.random.default_rng(5)
    s, X = _data(rng, 10, cols=6, cubed=False)
    sp = CubicSplinePath(s, X)
    assert sp.dof == 6
    np.testing.assert_array_equal(sp.path_interval, [s[0], s[-1]])
    assert sp.duration == pytest.approx(s[-1] - s[0], rel=1e-15)
    ws, wx = sp.waypoints
    np.testing.assert_array_equal(ws, s)
    np.testing.assert_array_equal(wx, X)
    t = np.linspace(s[0], s[-1], 17)
    np.testing.assert_array_equal(sp.eval(t), sp(t, 0))
    np.testing.assert_array_equal(sp.evald(t), sp(t, 1))
    np.testing.assert_array_equal(sp.evaldd(t), sp(t, 2))
    X[0, 0] = 99.0  # the spline copied its input
    assert sp(s[:1])[0, 0] != 99.0


def test_it_is_toppras_spline_interpolator_and_toppra_times_it_the_same():
    toppra = pytest.importorskip("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    rng = np.random.default_rng(21)
    s, X = _data(rng, 14, cols=7, cubed=False)
    ours, theirs = CubicSplinePath(s, X), toppra.SplineInterpolator(s, X)
    t = _queries(rng, s)
    for order in (0, 1, 2):
        np.testing.assert_array_equal(ours(t, order), theirs(t, order))
    vlim = np.tile([-2.0, 2.0], (7, 1))
    alim = np.tile([-5.0, 5.0], (7, 1))
    grid = np.linspace(s[0], s[-1], 120)
    sd = []
    for path in (ours, theirs):
        cons = [
            constraint.JointVelocityConstraint(vlim),
            constraint.JointAccelerationConstraint(alim),
        ]
        solver = algo.TOPPRA(cons, path, gridpoints=grid, solver_wrapper="seidel")
        solver.compute_parameterization(0.0, 0.0)
        sd.append(np.asarray(solver.problem_data.sd_vec, float))
    assert np.isfinite(sd[0]).all() and sd[0].max() > 0.1
    np.testing.assert_array_equal(sd[0], sd[1])


def test_a_constant_path_of_one_point():
    sp = CubicSplinePath([0.5], [[1.0, 2.0, 3.0]])
    assert sp.cspl is None and sp.dof == 3
    np.testing.assert_array_equal(sp(np.array([0.0, 0.5, 1.0])), np.tile([1.0, 2.0, 3.0], (3, 1)))
    np.testing.assert_array_equal(sp(0.5, 1), np.zeros(3))


def test_piecewise_polynomial_derivatives_are_scipys():
    rng = np.random.default_rng(8)
    s, X = _data(rng, 8, cols=2, cubed=False)
    ref = CubicSpline(s, X)
    pp = PiecewisePolynomial(ref.c.copy(), ref.x.copy())
    t = _queries(rng, s)
    for nu in (0, 1, 2, 3, 4):
        d = pp.derivative(nu)
        want = ref.derivative(nu)
        assert d.c.shape == want.c.shape
        np.testing.assert_array_equal(d.c, want.c)
        assert _close(want(t), d(t))
        assert _close(ref(t, nu), pp(t, nu))


@pytest.mark.parametrize(
    ("s", "X", "words"),
    [
        ([0.0, 1.0, 1.0, 2.0], np.zeros((4, 2)), "increase strictly"),
        ([0.0, 2.0, 1.0], np.zeros((3, 2)), "increase strictly"),
        ([0.0, 1.0, 2.0], np.zeros((2, 2)), "shapes"),
        ([], np.zeros((0, 2)), "M >= 1"),
        ([0.0, np.nan, 2.0], np.zeros((3, 2)), "finite"),
        ([0.0, 1.0, 2.0], [[0.0], [np.inf], [1.0]], "finite"),
    ],
)
def test_bad_points_are_refused_with_the_reason(s, X, words):
    with pytest.raises(SplineInputError, match=words) as info:
        CubicSplinePath(s, X)
    assert isinstance(info.value, InvalidTimingOptionError)
    assert isinstance(info.value, ValueError)


def test_bad_orders_are_refused():
    sp = CubicSplinePath([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    with pytest.raises(SplineInputError, match="order must be 0, 1 or 2"):
        sp(0.5, 3)
    with pytest.raises(SplineInputError, match="nu must be >= 0"):
        sp.cspl(0.5, -1)
