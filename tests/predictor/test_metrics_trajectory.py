"""RMS_t and RMS_p as eqs. (8)-(9) define them, against values computed by hand."""

from __future__ import annotations

import numpy as np
import pytest

from predictor.errors import MetricInputError
from predictor.metrics import rms_p, rms_t


def test_two_points_by_hand():
    pred = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    gt = np.array([[0.0, 0.0, 0.0], [4.0, 5.0, 1.0]])
    # distances: 0 and sqrt(3^2 + 4^2 + 0^2) = 5
    assert rms_t(pred, gt) == pytest.approx(5.0)  # eq. 8: the sum
    assert rms_p(pred, gt) == pytest.approx(2.5)  # eq. 9: the sum / M


def test_thirty_one_points_by_hand():
    gt = np.zeros((31, 3))
    gt[:, 0] = -np.linspace(0.0, 0.3, 31)
    pred = gt + np.array([0.03, 0.04, 0.0])  # every point off by 0.05 m
    assert rms_t(pred, gt) == pytest.approx(31 * 0.05)  # 1.55 m
    assert rms_p(pred, gt) == pytest.approx(0.05)
    # Euclidean per point, not per coordinate: (0.03, 0.04) -> 0.05, not 0.07 nor 0.035
    assert rms_p(pred, gt) != pytest.approx(0.07)


def test_batches_and_symmetry():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(4, 31, 3)), rng.normal(size=(4, 31, 3))
    out = rms_p(a, b)
    assert out.shape == (4,)
    np.testing.assert_allclose(out, [rms_p(a[i], b[i]) for i in range(4)])
    np.testing.assert_allclose(rms_t(a, b), 31 * out)
    assert rms_t(a[0], b[0]) == pytest.approx(rms_t(b[0], a[0]))
    assert rms_t(a[0], a[0]) == 0.0


def test_rejects_mismatched_shapes():
    with pytest.raises(MetricInputError, match=r"\(\.\.\., M, 3\)"):
        rms_t(np.zeros((31, 3)), np.zeros((30, 3)))
    with pytest.raises(MetricInputError):
        rms_p(np.zeros((31, 2)), np.zeros((31, 2)))
    with pytest.raises(MetricInputError, match="NaN"):
        rms_p(np.full((31, 3), np.nan), np.zeros((31, 3)))
