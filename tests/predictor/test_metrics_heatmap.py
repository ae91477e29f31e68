"""KLD, SIM, AUC-Judd (MIT and Hotspots protocols), the blur and resize helpers and center bias,
against values computed by hand on small arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from predictor.errors import MetricInputError
from predictor.metrics import (
    MATLAB_EPS,
    auc_judd,
    blur5,
    center_bias,
    gaussian_blur,
    hotspots_center_bias,
    kld,
    resize_bilinear,
    sim,
)

# ---------------------------------------------------------------------------------------------
# KLD (KLdiv.m): both maps / their sums, sum(gt * log(eps + gt / (pred + eps))), eps = 2.2204e-16


def test_kld_uniform_prediction_2x2():
    # pred / sum = [.25 .25; .25 .25], gt / sum = [.5 0; 0 .5]
    # KLD = 2 * 0.5 * log(0.5 / 0.25) = log 2 = 0.693147...
    assert kld([[1, 1], [1, 1]], [[1, 0], [0, 1]]) == pytest.approx(0.6931471805599453, rel=1e-12)


def test_kld_partial_overlap_2x2():
    # pred / sum = [.5 .25; .25 0], gt / sum = [.5 .5; 0 0]
    # KLD = .5 log(.5/.5) + .5 log(.5/.25) = 0.5 log 2 = 0.346574
    assert kld([[2, 1], [1, 0]], [[1, 1], [0, 0]]) == pytest.approx(0.34657359027997264, rel=1e-12)


def test_kld_prediction_zero_where_gt_is_not_uses_matlab_eps():
    # pred / sum = [1 0; 0 0], gt / sum = [.5 .5; 0 0]
    # KLD = .5 log(eps + .5/(1+eps)) + .5 log(eps + .5/eps)
    #     = .5 (-0.693147) + .5 log(2.2518e15) = -0.346574 + 0.5 * 35.350506 = 17.328680
    expected = 0.5 * math.log(0.5) + 0.5 * math.log(0.5 / 2.220446049250313e-16)
    assert expected == pytest.approx(17.328679513998633, rel=1e-12)
    assert kld([[1, 0], [0, 0]], [[1, 1], [0, 0]]) == pytest.approx(expected, rel=1e-12)
    assert MATLAB_EPS == np.finfo(float).eps


def test_kld_properties():
    rng = np.random.default_rng(0)
    x = rng.random((7, 9))
    assert kld(x, x) == pytest.approx(0.0, abs=1e-12)
    assert kld(3 * x, x) == pytest.approx(0.0, abs=1e-12)  # scale-free
    y = rng.random((7, 9))
    assert kld(y, x) > 0
    assert kld(y, x) != pytest.approx(kld(x, y))  # not symmetric
    before = x.copy()
    kld(x, y)
    np.testing.assert_array_equal(x, before)  # inputs untouched


def test_kld_rejects_bad_inputs():
    with pytest.raises(MetricInputError, match=r"resize"):
        kld(np.ones((2, 2)), np.ones((3, 2)))
    with pytest.raises(MetricInputError, match="non-negative"):
        kld([[1, -1], [0, 0]], [[1, 0], [0, 0]])
    with pytest.raises(MetricInputError, match="NaN"):
        kld([[1, np.nan], [0, 0]], [[1, 0], [0, 0]])
    with pytest.raises(MetricInputError, match=r"\(H, W\)"):
        kld(np.ones(4), np.ones(4))
    with pytest.raises(MetricInputError, match="protocol"):
        kld(np.ones((2, 2)), np.ones((2, 2)), protocol="judd")


# ---------------------------------------------------------------------------------------------
# SIM (similarity.m): min-max normalise, then / sum, then sum(min)


def test_sim_2x2():
    # pred [0 1; 2 3] -> min-max [0 1/3; 2/3 1] -> / 2 -> [0 1/6; 1/3 1/2]
    # gt   [1 1; 0 0] -> min-max [1 1; 0 0]     -> / 2 -> [.5 .5; 0 0]
    # min = [0 1/6; 0 0] -> SIM = 1/6
    assert sim([[0, 1], [2, 3]], [[1, 1], [0, 0]]) == pytest.approx(1 / 6, rel=1e-12)


def test_sim_min_max_removes_offsets():
    # gt [3 1; 1 1] -> min-max [1 0; 0 0]; pred [4 2; 2 2] -> min-max [1 0; 0 0]: SIM = 1
    assert sim([[4, 2], [2, 2]], [[3, 1], [1, 1]]) == pytest.approx(1.0)
    # without min-max (Hotspots' SIM) the offset would count: [4 2 2 2]/10 vs [3 1 1 1]/6
    # -> min = [.4 .1667 .1667 .1667] = 0.9 (before its blur), so the two protocols differ.


def test_sim_properties_and_degenerate_maps():
    rng = np.random.default_rng(1)
    x = rng.random((6, 5))
    assert sim(x, x) == pytest.approx(1.0)
    a = np.zeros((4, 4))
    a[0, 0] = 1
    b = np.zeros((4, 4))
    b[3, 3] = 1
    assert sim(a, b) == 0.0
    assert sim(np.zeros((4, 4)), b) == 0.0  # a zero map stays zero
    assert math.isnan(sim(np.full((4, 4), 2.0), b))  # 0/0 in similarity.m


# ---------------------------------------------------------------------------------------------
# AUC-Judd (AUC_Judd.m)


PRED = np.array([[0.9, 0.1], [0.5, 0.3]])
FIX = np.array([[1, 0], [0, 1]])


def test_auc_judd_2x2_by_hand():
    # min-max pred: [1 0; .5 .25]; fixated values {1, .25}; N_fix = 2, N_pix = 4
    # t = 1:   #{>= 1} = 1    -> tp = 1/2, fp = (1 - 1) / 2 = 0
    # t = .25: #{>= .25} = 3  -> tp = 1,   fp = (3 - 2) / 2 = 1/2
    # tp = [0, .5, 1, 1], fp = [0, 0, .5, 1] -> area = .5 * 1.5 / 2 + .5 * 2 / 2 = 0.875
    assert auc_judd(PRED, FIX, jitter=False) == pytest.approx(0.875, abs=1e-15)
    # the 1e-7 jitter does not reorder these values
    assert auc_judd(PRED, FIX) == pytest.approx(0.875, abs=1e-6)
    # (the pairwise ROC area is 3/4: Judd's variant is known to sit above it)


def test_auc_judd_ties_count_as_above_without_jitter():
    # pred [1 1; 0 0], fixated (0, 0): min-max [1 1 0 0]; t = 1: #{>= 1} = 2
    # -> tp = 1, fp = (2 - 1) / 3 = 1/3; area = (1/3) * 1 / 2 + (2/3) * 1 = 5/6
    assert auc_judd([[1, 1], [0, 0]], [[1, 0], [0, 0]], jitter=False) == pytest.approx(5 / 6)


def test_auc_judd_jitter_is_reproducible_and_seedable():
    flat = np.zeros((5, 5))
    fix = np.zeros((5, 5))
    fix[2, 2] = 1
    a = auc_judd(flat, fix)
    assert a == auc_judd(flat, fix)  # default generator is seeded
    # one fixation among 25 pixels: tp = [0, 1, 1], fp = [0, k/24, 1] where k = the number of
    # other pixels the jitter puts above it, uniform on 0..24 -> area = 1 - (k/24)/2, mean 0.75
    # (AUC-Judd's known optimism with few fixations; the ROC ignores ties below the last one)
    scores = [auc_judd(flat, fix, rng=np.random.default_rng(s)) for s in range(400)]
    assert {round(2 * (1 - v) * 24) for v in scores} <= set(range(25))
    assert float(np.mean(scores)) == pytest.approx(0.75, abs=0.03)
    assert math.isnan(auc_judd(flat, fix, jitter=False))  # 0/0 in the reference


def test_auc_judd_properties():
    rng = np.random.default_rng(3)
    fix = np.zeros((20, 20))
    pts = rng.integers(0, 20, size=(6, 2))
    fix[pts[:, 0], pts[:, 1]] = 1
    perfect = gaussian_blur(fix, 1.0)
    assert auc_judd(perfect, fix) > 0.99
    assert auc_judd(-perfect, fix) < 0.1
    assert math.isnan(auc_judd(perfect, np.zeros((20, 20))))  # no fixation: NaN, as reference


# ---------------------------------------------------------------------------------------------
# Hotspots protocol (Tushar-N/interaction-hotspots, utils/evaluation.py, Evaluator.score)


def test_blur5_by_hand_and_against_opencv():
    d = np.zeros((5, 5))
    d[2, 2] = 1.0
    # 1-D: delta at index 2 of 5 with reflect-101 borders: [1+1, 4, 6, 4, 1+1] / 16
    # (the outer taps reflect back onto the delta); 2-D is the outer product
    row = np.array([2, 4, 6, 4, 2]) / 16
    np.testing.assert_allclose(blur5(d), np.outer(row, row), atol=1e-15)
    corner = np.zeros((5, 5))
    corner[0, 0] = 1.0
    # per axis, delta at index 0: reflect-101 mirrors about the edge pixel (x[-1] = x[1],
    # x[-2] = x[2]), so out = [6, 4, 1, 0, 0] / 16: (0, 0) = 36/256, (0, 1) = 24/256
    assert blur5(corner)[0, 0] == pytest.approx(36 / 256)
    assert blur5(corner)[0, 1] == pytest.approx(24 / 256)
    assert blur5(corner)[2, 2] == pytest.approx(1 / 256)
    cv2 = pytest.importorskip("cv2")
    x = np.random.default_rng(4).random((7, 9))
    np.testing.assert_allclose(blur5(x), cv2.GaussianBlur(x, (5, 5), 0), atol=1e-12)


def test_hotspots_protocol_on_a_delta():
    d = np.zeros((5, 5))
    d[2, 2] = 1.0
    # pred / max = d; blurred: outer([2,4,6,4,2]/16)^2, sum (18/16)^2 -> centre 36/324 = 1/9
    # KLD = 1 * log(1 / (1/9)) = log 9 = 2.197225;  SIM = min(1/9, 1) = 1/9
    assert kld(d, d, protocol="hotspots") == pytest.approx(math.log(9), rel=1e-9)
    assert sim(d, d, protocol="hotspots") == pytest.approx(1 / 9, rel=1e-9)
    # gt binarised at half its max = the centre pixel; the blurred pred peaks there
    assert auc_judd(d, d, protocol="hotspots") == pytest.approx(1.0, abs=1e-6)
    # while the MIT protocol scores the same maps as a perfect match
    assert kld(d, d) == pytest.approx(0.0, abs=1e-12)
    assert sim(d, d) == pytest.approx(1.0)


def test_hotspots_binarises_gt_at_half_max():
    gt = np.array([[1.0, 0.6], [0.4, 0.0]])  # > 0.5 * max: (0, 0) and (0, 1)
    pred = np.array([[0.0, 0.0], [0.0, 1.0]])  # peaks on a non-fixated pixel
    fixmap = np.array([[1, 1], [0, 0]])
    # after the blur the ordering of the 2x2 prediction is what the MIT protocol sees on the
    # blurred map with fixations (0,0), (0,1)
    expected = auc_judd(blur5(pred), fixmap)
    assert auc_judd(pred, gt, protocol="hotspots") == pytest.approx(expected, abs=1e-6)


def test_hotspots_all_zero_gt_becomes_uniform():
    pred = np.ones((3, 3))
    # uniform gt vs uniform (blurred ones stay ones) pred: KLD 0, SIM 1
    assert kld(pred, np.zeros((3, 3)), protocol="hotspots") == pytest.approx(0.0, abs=1e-9)
    assert sim(pred, np.zeros((3, 3)), protocol="hotspots") == pytest.approx(1.0, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# helpers and baselines


def test_resize_bilinear_by_hand():
    # half-pixel centres: output x = 0..3 samples input at (x + .5) / 2 - .5 = -.25 (-> 0),
    # .25, .75, 1.25 (-> clamps to 1)
    expected = np.array(
        [
            [0.0, 0.25, 0.75, 1.0],
            [0.5, 0.75, 1.25, 1.5],
            [1.5, 1.75, 2.25, 2.5],
            [2.0, 2.25, 2.75, 3.0],
        ]
    )
    np.testing.assert_allclose(resize_bilinear([[0, 1], [2, 3]], (4, 4)), expected)
    # down: output 0, 1 sample (x + .5) * 2 - .5 = .5, 2.5: the means of 2x2 blocks
    # rows .5 -> [.25 .5 1 1.25], rows 2.5 -> [1.75 2 2.5 2.75]; then cols .5 and 2.5
    np.testing.assert_allclose(resize_bilinear(expected, (2, 2)), [[0.375, 1.125], [1.875, 2.625]])


def test_gaussian_blur_keeps_mass_inside():
    d = np.zeros((21, 21))
    d[10, 10] = 1.0
    b = gaussian_blur(d, 2.0)
    assert b.sum() == pytest.approx(1.0)
    assert b[10, 10] == b.max()
    np.testing.assert_allclose(b, b.T)
    np.testing.assert_array_equal(gaussian_blur(d, 0.0), d)


def test_center_bias_by_hand():
    c = center_bias((3, 3), sigma=1.0)
    # centre 1, edge neighbours exp(-1/2), corners exp(-1)
    assert c[1, 1] == 1.0
    assert c[0, 1] == pytest.approx(0.6065306597126334)
    assert c[0, 0] == pytest.approx(0.36787944117144233)
    # default: fwhm = min(H, W) / 4 -> at fwhm / 2 from the centre the map is 1/2
    c = center_bias((225, 224))  # min side 224: fwhm 56; rows centred on pixel 112
    assert c[112].max() == pytest.approx(1.0, abs=1e-3)  # columns centred between 111 and 112
    np.testing.assert_allclose(c[112 + 28] / c[112], 0.5, rtol=1e-12)  # half max at fwhm / 2
    with pytest.raises(MetricInputError):
        center_bias((0, 4))


def test_hotspots_center_bias_by_hand():
    g = hotspots_center_bias()
    assert g.shape == (224, 224)
    assert g[111, 111] == 1.0  # peak half a pixel off centre, as in the reference
    assert g[111, 167] == pytest.approx(1 / 16)  # exp(-4 ln2 * 56^2 / 56^2) = 2^-4
    assert g[111, 168] == 0.0 and g[55, 111] == 0.0  # the kernel's cut-off
    assert g[56, 111] == pytest.approx(math.exp(-4 * math.log(2) * 55**2 / 56**2))


def test_center_bias_scores_between_chance_and_perfect():
    gt = np.zeros((28, 28))
    gt[5:9, 18:23] = 1.0
    cb = center_bias(gt.shape)
    assert 0.0 < sim(cb, gt) < 1.0
    assert kld(cb, gt) > kld(gaussian_blur(gt, 1.0), gt)
    fix = (gt > 0).astype(float)
    assert auc_judd(cb, fix) < auc_judd(gaussian_blur(gt, 1.0), fix)
