"""Region centre: minimum enclosing box of the heatmap above 0.5 × max (the paper), or the peak."""

from __future__ import annotations

import numpy as np
import pytest

from predictor.errors import EmptyHeatmapError
from predictor.region import DEFAULT_REGION_THRESHOLD, region_box, region_centre


def _two_blobs() -> np.ndarray:
    r = np.zeros((20, 30))
    r[4:7, 3:6] = 1.0  # rows 4–6, columns 3–5, the maximum
    r[12:15, 20:26] = 0.6  # rows 12–14, columns 20–25, above half the max
    r[18, 0] = 0.4  # below half: not in the region
    return r


def test_box_centre_encloses_every_pixel_above_half_the_max():
    r = _two_blobs()
    assert DEFAULT_REGION_THRESHOLD == 0.5
    np.testing.assert_array_equal(region_box(r), [3, 4, 25, 14])
    np.testing.assert_array_equal(region_centre(r), [14.0, 9.0])
    # Scale does not matter: the threshold is relative to the maximum.
    np.testing.assert_array_equal(region_centre(r * 1e-6), [14.0, 9.0])


def test_threshold_changes_the_region():
    r = _two_blobs()
    np.testing.assert_array_equal(region_centre(r, threshold=0.7), [4.0, 5.0])
    np.testing.assert_array_equal(region_box(r, threshold=0.3), [0, 4, 25, 18])
    with pytest.raises(EmptyHeatmapError, match=r"threshold=0.0 must be in \(0, 1\]"):
        region_box(r, threshold=0.0)


def test_peak_option():
    r = _two_blobs()
    np.testing.assert_array_equal(region_centre(r, method="peak"), [3.0, 4.0])  # first on ties
    r[13, 22] = 2.0
    np.testing.assert_array_equal(region_centre(r, method="peak"), [22.0, 13.0])
    with pytest.raises(EmptyHeatmapError, match="'mean'"):
        region_centre(r, method="mean")


def test_single_pixel_and_gaussian():
    r = np.zeros((8, 8))
    r[2, 5] = 0.1
    np.testing.assert_array_equal(region_centre(r), [5.0, 2.0])
    v, u = np.mgrid[0:64, 0:48]
    g = np.exp(-((u - 30.25) ** 2 + (v - 20.0) ** 2) / (2 * 4.0**2))
    centre = region_centre(g)
    assert abs(centre[0] - 30.25) <= 0.5 and centre[1] == 20.0


@pytest.mark.parametrize(
    "heatmap,match",
    [
        (np.zeros((10, 10)), "no positive value"),
        (-np.ones((4, 4)), "no positive value"),
        (np.full((3, 3), np.nan), "NaN"),
        (np.ones(5), r"\(H, W\)"),
    ],
)
def test_heatmaps_that_mark_no_region(heatmap, match):
    with pytest.raises(EmptyHeatmapError, match=match):
        region_centre(heatmap)
    with pytest.raises(EmptyHeatmapError):
        region_centre(heatmap, method="peak")
