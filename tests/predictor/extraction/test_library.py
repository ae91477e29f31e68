"""A motion template from demonstrations: mean after heading alignment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from predictor.errors import ExtractionError
from predictor.extraction import align_yaw, mean_trajectory


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _pull() -> np.ndarray:
    s = np.linspace(0, 1, 31)
    prog = 10 * s**3 - 15 * s**4 + 6 * s**5
    return np.column_stack([-0.25 * prog, 0.03 * np.sin(np.pi * s), 0.02 * prog])


def test_align_yaw_recovers_the_turn():
    j = _pull()
    turned = j @ _rz(0.3).T
    back, angle = align_yaw(turned, j)
    assert angle == pytest.approx(-0.3, abs=1e-12)
    np.testing.assert_allclose(back, j, atol=1e-14)


def test_mean_of_turned_noisy_demonstrations():
    rng = np.random.default_rng(4)
    j = _pull()
    turns = np.array([-0.5, -0.2, 0.3, 0.4])  # mean 0: the consensus heading is j's
    demos = []
    for a in turns:
        d = j @ _rz(a).T + rng.normal(0, 0.001, j.shape)
        demos.append(d - d[0])
    aligned = mean_trajectory(demos)
    plain = mean_trajectory(demos, align="none")
    err_aligned = np.linalg.norm(aligned.mean - j, axis=1).mean()
    err_plain = np.linalg.norm(plain.mean - j, axis=1).mean()
    # Measured: 1.2 mm aligned against 9.2 mm averaged as they are (turns of up to 0.5 rad).
    assert err_aligned < 0.002
    assert err_plain > 3 * err_aligned
    np.testing.assert_allclose(aligned.angles, -turns, atol=0.01)
    a = aligned.angles  # re-centred: their circular mean is 0
    assert abs(math.atan2(np.sin(a).mean(), np.cos(a).mean())) < 1e-9
    assert aligned.mean[0].tolist() == [0.0, 0.0, 0.0]
    assert aligned.spread.shape == (31,) and aligned.rms_p.shape == (4,)
    assert aligned.rms_p.max() < 0.003


def test_one_demonstration_and_bad_input():
    j = _pull()
    np.testing.assert_allclose(mean_trajectory([j]).mean, j)
    with pytest.raises(ExtractionError, match=r"\(M, N, 3\)"):
        mean_trajectory(j)
    with pytest.raises(ExtractionError, match="NaN"):
        mean_trajectory([np.full((31, 3), np.nan)])
    with pytest.raises(ExtractionError, match="'yaw' or 'none'"):
        mean_trajectory([j], align="full")
