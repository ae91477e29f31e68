"""Each step of Section IV.B on a small hand-made sequence: which frames go, which stay."""

from __future__ import annotations

import math

import numpy as np
import pytest

from predictor.camera.intrinsics import Intrinsics
from predictor.errors import ExtractionError, NoValidCentresError
from predictor.extraction import (
    box_centres,
    centre_depths,
    deproject_centres,
    moving_average,
    remove_blind_area,
    remove_depth_jumps,
    resample,
    subtract_first,
    to_interaction_frame,
    to_robot_frame,
)

NAN = np.nan


def test_box_centres():
    boxes = np.array([[10.0, 20.0, 30.0, 40.0], [NAN] * 4, [0.0, 0.0, 1.0, 1.0]])
    c = box_centres(boxes)
    # Edge coordinates 10–30 cover pixels 10..29, centred on pixel 19.5.
    np.testing.assert_array_equal(c[0], [19.5, 29.5])
    assert np.isnan(c[1]).all()
    np.testing.assert_array_equal(c[2], [0.0, 0.0])
    with pytest.raises(ExtractionError, match=r"\(T, 4\)"):
        box_centres(np.zeros((3, 3)))


def test_centre_depths_window_median_and_invalid_frames():
    frames = np.zeros((5, 6, 6), dtype=np.uint16)
    frames[0] = 1000  # 1.0 m everywhere
    frames[1, 2:5, 2:5] = [[900, 0, 900], [0, 0, 1100], [950, 0, 0]]  # median of 900,900,1100,950
    frames[2] = 0  # blind: all zero
    frames[3] = 20000  # 20 m: out of range
    frames[4] = 1000
    centres = np.array([[3, 3], [3, 3], [3, 3], [3, 3], [9, 9]], dtype=float)
    d = centre_depths(frames, centres, window=3)
    np.testing.assert_allclose(d[:2], [1.0, 0.925])
    assert np.isnan(d[2:]).all()  # blind, out of range, centre outside the image
    # A NaN centre (no box) has no depth; a callable frame source works the same.
    d2 = centre_depths(lambda i: frames[i], np.array([[NAN, NAN], [3, 3]]), window=3)
    assert np.isnan(d2[0]) and d2[1] == pytest.approx(0.925)


def test_remove_blind_area():
    depths = np.array([1.0, NAN, 0.05, 12.0, 0.9, 0.8])
    keep = remove_blind_area(depths, depth_range=(0.1, 10.0))
    np.testing.assert_array_equal(keep, [True, False, False, False, True, True])
    # It never re-admits a frame an earlier step removed.
    prior = np.array([True, True, True, True, True, False])
    np.testing.assert_array_equal(
        remove_blind_area(depths, prior), [True, False, False, False, True, False]
    )


def test_remove_depth_jumps_against_the_previous_kept_centre():
    d = np.array([1.00, 1.05, 1.30, 1.08, 0.97, 1.20, 1.00])
    keep = remove_depth_jumps(d, np.ones(7, bool), 0.10)
    # 1.05 (+5 %) stays; 1.30 (+24 % of 1.05) goes; 1.08 (+2.9 % of 1.05) stays;
    # 0.97 (−10.2 % of 1.08) goes; 1.20 (+11 % of 1.08) goes; 1.00 (−7.4 % of 1.08) stays.
    np.testing.assert_array_equal(keep, [True, True, False, True, False, False, True])
    # Frames removed earlier are skipped; the reference is the previous *kept* one.
    prior = np.array([True, False, True, True, True, True, True])
    np.testing.assert_array_equal(
        remove_depth_jumps(d, prior, 0.10), [True, False, False, True, False, False, True]
    )
    # Exactly 10 % stays.
    np.testing.assert_array_equal(
        remove_depth_jumps(np.array([1.0, 1.1]), np.ones(2, bool), 0.10), [True, True]
    )
    with pytest.raises(ExtractionError, match="must be > 0"):
        remove_depth_jumps(d, np.ones(7, bool), 0.0)


def test_a_spike_on_the_first_frame():
    d = np.array([1.3, 1.0, 1.02, 1.01, 0.99, 1.0])
    everything = np.ones(6, bool)
    # The paper literally: the spike is the reference, every later centre goes.
    np.testing.assert_array_equal(
        remove_depth_jumps(d, everything, anchor="first"), [True, False, False, False, False, False]
    )
    # Ours (default): the anchor is the first centre within 10 % of the median of the first 5.
    np.testing.assert_array_equal(
        remove_depth_jumps(d, everything), [False, True, True, True, True, True]
    )


def test_moving_average_width_5():
    x = np.array([0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(moving_average(x, 5), [0, 2.5, 2, 2, 2, 2.5, 0])
    np.testing.assert_allclose(moving_average(x, 5, edges="shrink"), [0, 0, 2, 2, 2, 0, 0])
    np.testing.assert_allclose(moving_average(x, 5, edges="valid"), [2, 2, 2])
    np.testing.assert_array_equal(moving_average(x, 1), x)
    ramp = np.column_stack([np.arange(9.0), 2 * np.arange(9.0)])
    np.testing.assert_allclose(moving_average(ramp, 5, edges="shrink"), ramp)
    np.testing.assert_allclose(moving_average(ramp, 5)[2:-2], ramp[2:-2])
    with pytest.raises(NoValidCentresError, match="only 4 centres"):
        moving_average(np.zeros(4), 5)
    with pytest.raises(ExtractionError, match="odd"):
        moving_average(x, 4)


def test_deproject_and_robot_frame():
    cam = Intrinsics(100.0, 100.0, 50.0, 40.0, 101, 81)
    p = deproject_centres(cam, [[150.0, 40.0], [50.0, 40.0]], [2.0, 1.0])
    np.testing.assert_allclose(p, [[2.0, 0.0, 2.0], [0.0, 0.0, 1.0]])
    # Camera looking along base +x from (0, 0, 1): camera z → base x, camera x → base −y.
    pose = np.eye(4)
    pose[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
    pose[:3, 3] = [0.0, 0.0, 1.0]
    np.testing.assert_allclose(to_robot_frame(p, pose), [[2.0, -2.0, 1.0], [1.0, 0.0, 1.0]])


def test_resample_bridges_removed_frames():
    points = np.array([[0.0, 0, 0], [1.0, 0, 0], [3.0, 0, 0]])
    times = np.array([0.0, 1.0, 3.0])  # frame 2 was removed
    np.testing.assert_allclose(resample(points, times, 4)[:, 0], [0.0, 1.0, 2.0, 3.0])
    assert resample(points, times).shape == (31, 3)
    with pytest.raises(NoValidCentresError):
        resample(points[:1], times[:1])


def test_relative_and_interaction_frame():
    pts = np.array([[0.0, 1.0, 0.3], [0.0, 0.8, 0.3], [0.1, 0.8, 0.35]])
    rel = subtract_first(pts)
    np.testing.assert_allclose(rel[0], 0.0)
    # The start is at bearing +90°: moving −y in the base frame is moving towards the base, −x.
    j = to_interaction_frame(rel, pts[0])
    np.testing.assert_allclose(j[1], [-0.2, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(j[2], [-0.2, -0.1, 0.05], atol=1e-15)
    b = math.radians(30)
    start = np.array([math.cos(b), math.sin(b), 0.2])
    away = np.array([[0, 0, 0], [math.cos(b), math.sin(b), 0.0]]) * 0.1
    np.testing.assert_allclose(to_interaction_frame(away, start)[1], [0.1, 0.0, 0.0], atol=1e-15)
    with pytest.raises(ExtractionError, match="bearing"):
        to_interaction_frame(rel, [0.0, 0.0, 0.5])
