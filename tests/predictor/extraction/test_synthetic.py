"""Extraction on synthetic recordings with a known hand trajectory, through the camera: within
1 cm RMS_p with the filters.

Each recording: 90 frames at 640×480 (RealSense-like 615 px, camera 0.1 m behind and 0.7 m
above the base looking at the handle), a 25 cm "pull open" with 10 still frames at each end,
2 mm depth noise per pixel, 3 % speckle, the hand's depth lost on ~8 % of frames, saturated on
~3 %, off by ±15 % on ~10 %, and 2 px noise on every box corner.

Measured here over seeds 0–4: RMS_p 0.13–0.34 cm (mean 0.21 cm) with the filters, 0.83–1.89 cm
(mean 1.37 cm) without them (no depth-jump removal, no moving average, single-pixel depth).
"""

from __future__ import annotations

import numpy as np
import pytest

from predictor.extraction import ExtractionOptions, extract_trajectory
from predictor.extraction.synthetic import synthetic_demonstration
from predictor.metrics import rms_p


@pytest.fixture(scope="module")
def demos():
    return [synthetic_demonstration(np.random.default_rng(seed)) for seed in (0, 1, 2)]


def test_extracted_within_a_centimetre_and_clearly_worse_without_filters(demos):
    filtered, unfiltered = [], []
    for demo in demos:
        assert len(demo.spiked_frames) >= 5 and len(demo.dropout_frames) >= 4  # faults present
        ex = extract_trajectory(demo.recording, demo.boxes)
        raw = extract_trajectory(demo.recording, demo.boxes, options=ExtractionOptions.unfiltered())
        filtered.append(rms_p(ex.trajectory, demo.truth))
        unfiltered.append(rms_p(raw.trajectory, demo.truth))
        # Every spiked frame is removed (as a depth jump, or as blind area when out of range).
        removed = set(ex.diagnostics.removed["depth_jump"]) | set(
            ex.diagnostics.removed["blind_area"]
        )
        assert set(demo.spiked_frames.tolist()) <= removed
        assert set(demo.dropout_frames.tolist()) <= set(ex.diagnostics.removed["blind_area"])
        assert np.linalg.norm(ex.start - demo.truth_start) < 0.005
    filtered, unfiltered = np.array(filtered), np.array(unfiltered)
    assert filtered.max() < 0.01  # the requirement: within 1 cm RMS_p
    assert filtered.max() < 0.004  # measured: 0.13, 0.20, 0.34 cm
    assert unfiltered.min() > 0.007  # measured: 1.28, 0.83, 1.89 cm
    assert unfiltered.mean() > 4 * filtered.mean()


def test_each_filter_helps(demos):
    demo = demos[0]

    def err(**kw):
        return rms_p(
            extract_trajectory(
                demo.recording, demo.boxes, options=ExtractionOptions(**kw)
            ).trajectory,
            demo.truth,
        )

    full = err()
    assert err(max_depth_change=None) > 3 * full  # the spikes get through
    assert err(filter_width=1) > full  # box and depth noise get through
    assert err(depth_window=1) >= full * 0.9  # the window barely matters with 3 % speckle


def test_distorted_camera_and_an_object_off_axis():
    """Plumb-bob distortion and a handle at 35° bearing: the same accuracy (measured 0.14 cm
    filtered, 1.25 cm unfiltered), the pull comes out along −x of the interaction frame."""
    from predictor.camera.intrinsics import Intrinsics
    from predictor.extraction.synthetic import pull_path

    cam = Intrinsics(600, 602, 322, 236, 640, 480, "brown_conrady", (0.12, -0.25, 1e-3, -5e-4, 0.1))
    demo = synthetic_demonstration(
        np.random.default_rng(0), pull_path(start=(0.5, 0.35, 0.25)), intrinsics=cam
    )
    ex = extract_trajectory(demo.recording, demo.boxes)
    raw = extract_trajectory(demo.recording, demo.boxes, options=ExtractionOptions.unfiltered())
    assert rms_p(ex.trajectory, demo.truth) < 0.004
    assert rms_p(raw.trajectory, demo.truth) > 2 * rms_p(ex.trajectory, demo.truth)
    assert abs(ex.bearing - np.arctan2(0.35, 0.5)) < 0.01
    np.testing.assert_allclose(ex.trajectory[-1], [-0.25, 0.0, 0.02], atol=0.01)
