"""Robust depth: median of the valid values in a window, depth scale, invalid values."""

from __future__ import annotations

import numpy as np
import pytest

from predictor.camera.intrinsics import depth_in_window, depth_to_metres, robust_depth
from predictor.errors import InvalidPixelError, NoValidDepthError


def _ramp() -> np.ndarray:
    d = np.full((9, 12), 1.0)
    d[3:6, 4:7] = [[1.0, 1.1, 1.2], [1.3, 1.4, 1.5], [1.6, 1.7, 1.8]]
    return d


def test_median_of_a_window():
    d = _ramp()
    assert robust_depth(d, (5.0, 4.0), window=3) == pytest.approx(1.4)
    assert robust_depth(d, (5.0, 4.0), window=1) == pytest.approx(1.4)
    # Sub-pixel input is rounded to the nearest pixel.
    assert robust_depth(d, (5.4, 3.6), window=1) == pytest.approx(1.4)
    # 5×5 window: 16 ones and the 9 ramp values → median 1.0.
    assert robust_depth(d, (5.0, 4.0), window=5) == pytest.approx(1.0)


def test_zero_and_out_of_range_values_are_ignored():
    d = _ramp()
    d[3:6, 4:6] = 0.0  # six zeros: left are 1.2, 1.5, 1.8
    assert robust_depth(d, (5.0, 4.0), window=3) == pytest.approx(1.5)
    d[4, 6] = 25.0  # out of the default 0.1–10 m range → 1.2, 1.8 remain
    assert robust_depth(d, (5.0, 4.0), window=3) == pytest.approx(1.5)
    d[3, 6] = np.nan
    assert robust_depth(d, (5.0, 4.0), window=3) == pytest.approx(1.8)
    with pytest.raises(NoValidDepthError):
        robust_depth(d, (5.0, 4.0), window=3, depth_range=(1.85, 3.0))


def test_depth_scale_uint16():
    raw = np.zeros((5, 5), dtype=np.uint16)
    raw[2, 2] = 815
    # Integer images default to millimetres (RealSense / Kinect).
    assert robust_depth(raw, (2, 2), window=3) == pytest.approx(0.815)
    assert robust_depth(raw, (2, 2), window=3, depth_scale=0.000125) == pytest.approx(0.101875)
    np.testing.assert_allclose(depth_to_metres(raw)[2, 2], 0.815)
    assert depth_to_metres(np.array([[1.5]]))[0, 0] == 1.5  # floats are already metres
    with pytest.raises(InvalidPixelError, match="depth_scale"):
        depth_to_metres(raw, -1.0)


def test_window_cut_at_the_border():
    d = np.zeros((6, 6))
    d[0, 0] = 2.0
    assert robust_depth(d, (0, 0), window=5) == pytest.approx(2.0)


def test_no_valid_value_names_pixel_and_window():
    d = np.zeros((10, 10))
    d[0, 0] = 1.0
    with pytest.raises(NoValidDepthError) as info:
        robust_depth(d, (6.0, 7.0), window=5)
    msg = str(info.value)
    assert "5×5 window" in msg and "pixel (6.00, 7.00)" in msg
    assert np.isnan(depth_in_window(d, (6.0, 7.0), window=5))
    # Too close for the camera (blind area) is invalid too.
    near = np.full((10, 10), 0.05)
    with pytest.raises(NoValidDepthError):
        robust_depth(near, (5, 5))


def test_bad_arguments():
    d = np.ones((4, 4))
    with pytest.raises(InvalidPixelError, match="outside the 4×4"):
        robust_depth(d, (4.6, 1.0))
    with pytest.raises(InvalidPixelError, match="odd"):
        robust_depth(d, (1, 1), window=4)
    with pytest.raises(InvalidPixelError, match=r"\(H, W\)"):
        robust_depth(np.ones(4), (1, 1))
    with pytest.raises(InvalidPixelError, match="depth_range"):
        robust_depth(d, (1, 1), depth_range=(2.0, 1.0))
