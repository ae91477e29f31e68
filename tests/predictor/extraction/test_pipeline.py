"""extract_trajectory on a hand-made recording, its diagnostics and its bad inputs."""

from __future__ import annotations

import numpy as np
import pytest

from predictor.camera.intrinsics import Intrinsics
from predictor.errors import (
    ExtractionError,
    HandBoxesError,
    IntrinsicsMismatchError,
    NoValidCentresError,
)
from predictor.extraction import ExtractionOptions, extract_trajectory
from predictor.recordings import HandBoxes, Recording

CAM = Intrinsics(20.0, 20.0, 7.5, 7.5, 16, 16)
# Camera at (0, 0, 0.3) looking along base +x: camera z = base x, camera x = base −y.
POSE = np.array([[0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 0.3], [0, 0, 0, 1]], dtype=float)


def _recording(depths_mm: list[int]) -> Recording:
    frames = np.zeros((len(depths_mm), 16, 16), dtype=np.uint16)
    for i, d in enumerate(depths_mm):
        frames[i] = d
    return Recording(depth=frames, depth_scale=0.001, intrinsics=CAM, camera_pose=POSE)


def _boxes(n: int, missing: tuple[int, ...] = ()) -> HandBoxes:
    rows = [[i, 6.0, 6.0, 10.0, 10.0, 0.9] for i in range(n) if i not in missing]
    return HandBoxes.from_rows(rows)


def test_which_frames_go_and_which_stay():
    # 12 frames moving from 1.00 m to 0.78 m away; frame 2 has no box, frame 4 no depth,
    # frame 7 a 15 % spike, frame 9 is out of range (20 m).
    depths = [1000, 980, 960, 940, 0, 900, 880, 1012, 840, 20000, 800, 780]
    ex = extract_trajectory(_recording(depths), _boxes(12, missing=(2,)))
    d = ex.diagnostics
    assert d.removed == {"no_box": (2,), "blind_area": (4, 9), "depth_jump": (7,)}
    np.testing.assert_array_equal(d.kept_frames, [0, 1, 3, 5, 6, 8, 10, 11])
    assert d.counts() == {"no_box": 1, "blind_area": 2, "depth_jump": 1, "kept": 8}
    assert ex.trajectory.shape == (31, 3)
    np.testing.assert_array_equal(ex.trajectory[0], 0.0)
    # The hand comes straight towards the base along x; the box centre is the principal point.
    # Truncated MAF: the first point averages frames 0, 1, 3 (0.98 m); the last 8, 10, 11.
    np.testing.assert_allclose(ex.start, [(1.0 + 0.98 + 0.94) / 3, 0.0, 0.3], atol=1e-12)
    np.testing.assert_allclose(
        ex.trajectory[-1], [(0.84 + 0.80 + 0.78) / 3 - ex.start[0], 0, 0], atol=1e-12
    )
    assert ex.bearing == 0.0
    assert np.all(np.diff(ex.trajectory[:, 0]) <= 1e-12)  # monotonic pull towards the base


def test_options_are_honoured():
    depths = [1000, 980, 960, 940, 0, 900, 880, 1012, 840, 20000, 800, 780]
    rec = _recording(depths)
    no_jump = extract_trajectory(rec, _boxes(12), options=ExtractionOptions(max_depth_change=None))
    assert no_jump.diagnostics.removed["depth_jump"] == ()
    strict = extract_trajectory(rec, _boxes(12), options=ExtractionOptions(max_depth_change=0.045))
    # 840 is 4.5 % below 880 (the previous kept), then 800 and 780 are farther still from it.
    assert strict.diagnostics.removed["depth_jump"] == (7, 8, 10, 11)
    pts = extract_trajectory(rec, _boxes(12), options=ExtractionOptions(points=16, filter_width=3))
    assert pts.trajectory.shape == (16, 3)
    near = extract_trajectory(rec, _boxes(12), options=ExtractionOptions(depth_range=(0.1, 0.95)))
    assert near.diagnostics.removed["blind_area"] == (0, 1, 2, 4, 7, 9)  # > 0.95 m or 0
    low = HandBoxes.from_rows([[i, 6, 6, 10, 10, 0.2 if i == 5 else 0.9] for i in range(12)])
    ex = extract_trajectory(rec, low, options=ExtractionOptions(min_score=0.5))
    assert ex.diagnostics.removed["no_box"] == (5,)
    # The best-scoring box of a frame wins.
    two = HandBoxes.from_rows([[0, 0, 0, 2, 2, 0.1], *[[i, 6, 6, 10, 10, 0.9] for i in range(12)]])
    np.testing.assert_allclose(
        extract_trajectory(rec, two).start, extract_trajectory(rec, _boxes(12)).start
    )


def test_no_valid_depth_at_any_centre():
    with pytest.raises(NoValidCentresError, match="no valid depth at any of the 6"):
        extract_trajectory(_recording([0] * 6), _boxes(6))


def test_fewer_centres_than_the_filter_needs():
    depths = [1000, 1000, 0, 0, 0, 1000, 1000, 0]
    with pytest.raises(NoValidCentresError, match="only 4 centres .* width 5"):
        extract_trajectory(_recording(depths), _boxes(8))


def test_boxes_for_frames_that_do_not_exist():
    boxes = HandBoxes.from_rows([[i, 6, 6, 10, 10, 1] for i in range(1, 7)])  # 1-based
    with pytest.raises(HandBoxesError, match=r"frame\(s\) \[6\] .* 6 frames \(0–5\)"):
        extract_trajectory(_recording([1000] * 6), boxes)


def test_intrinsics_that_do_not_match_the_frames():
    rec = _recording([1000] * 6)
    with pytest.raises(IntrinsicsMismatchError, match="640×480 px but the frames .* 16×16"):
        extract_trajectory(rec, _boxes(6), intrinsics=Intrinsics.standard())
    with pytest.raises(IntrinsicsMismatchError, match="16×16"):
        Recording(
            depth=np.zeros((3, 16, 16), np.uint16),
            depth_scale=0.001,
            intrinsics=Intrinsics.standard(),
        )


def test_no_box_and_no_pose():
    with pytest.raises(NoValidCentresError, match="no hand box"):
        extract_trajectory(_recording([1000] * 6), HandBoxes.from_rows([]))
    rec = Recording(depth=np.full((6, 16, 16), 1000, np.uint16), depth_scale=0.001, intrinsics=CAM)
    with pytest.raises(ExtractionError, match="no camera pose"):
        extract_trajectory(rec, _boxes(6))
    # ... which the caller may give.
    ex = extract_trajectory(rec, _boxes(6), camera_pose=POSE)
    np.testing.assert_allclose(ex.trajectory, 0.0, atol=1e-12)
