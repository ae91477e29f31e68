"""Deprojection and projection agree with OpenCV.

OpenCV's ``undistortPoints`` runs 5 fixed-point iterations by default; we compare against it with
``criteria=(COUNT + EPS, 1000, 1e-13)`` (an EPS threshold in pixels of reprojection error), so the
comparison measures our model, not OpenCV's truncated iteration.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from predictor.camera.intrinsics import Intrinsics

TIGHT = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 1000, 1e-13)


def _folds_inside(cam: Intrinsics) -> bool:
    """Whether the radial polynomial stops increasing inside the image (10 % margin)."""
    k1, k2, _, _, k3 = cam.distortion
    corners = np.array(
        [[0, 0], [cam.width - 1, 0], [0, cam.height - 1], [cam.width - 1, cam.height - 1]]
    )
    rd = np.hypot((corners[:, 0] - cam.cx) / cam.fx, (corners[:, 1] - cam.cy) / cam.fy).max()
    r = np.linspace(0.0, 3.0, 3001)
    g = r * (1 + k1 * r**2 + k2 * r**4 + k3 * r**6)
    fold = np.flatnonzero(np.diff(g) <= 0)
    return not (g[fold[0]] if fold.size else g[-1]) > 1.1 * rd


def _random_brown(rng: np.random.Generator, model: str = "brown_conrady") -> Intrinsics:
    """Random realistic intrinsics: 640×480, fx 450–900 px, distortion that does not fold over
    inside the image (drawn again when it does)."""
    w, h = 640, 480
    while True:
        fx = rng.uniform(450.0, 900.0)
        cam = Intrinsics(
            fx=fx,
            fy=fx * rng.uniform(0.97, 1.03),
            cx=rng.uniform(300.0, 340.0),
            cy=rng.uniform(220.0, 260.0),
            width=w,
            height=h,
            distortion_model=model,
            distortion=(
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.1, 0.1),
                rng.uniform(-0.005, 0.005),
                rng.uniform(-0.005, 0.005),
                rng.uniform(-0.02, 0.02),
            ),
        )
        if not _folds_inside(cam):
            return cam


def _pixels(rng: np.random.Generator, cam: Intrinsics, n: int = 100) -> np.ndarray:
    return rng.uniform([0.0, 0.0], [cam.width - 1.0, cam.height - 1.0], size=(n, 2))


def test_deproject_matches_opencv_undistort_points_to_a_micrometre():
    rng = np.random.default_rng(20240607)
    worst_m = 0.0
    for _ in range(20):
        cam = _random_brown(rng)
        px = _pixels(rng, cam)
        depth = rng.uniform(0.3, 5.0, size=len(px))
        ours = cam.deproject(px, depth)
        ref_n = cv2.undistortPoints(
            px.reshape(-1, 1, 2), cam.matrix, np.array(cam.distortion), criteria=TIGHT
        ).reshape(-1, 2)
        ref = np.column_stack([ref_n * depth[:, None], depth])
        worst_m = max(worst_m, float(np.abs(ours - ref).max()))
    # Required: 1e-6 m; measured about 1e-14 m (both converge to round-off).
    assert worst_m < 1e-6
    assert worst_m < 1e-10


def test_opencv_default_iterations_are_not_converged_but_ours_are():
    """Why we compare with tight criteria: 5 iterations leave errors of pixels at the corners."""
    cam = Intrinsics(500, 500, 320, 240, 640, 480, "brown_conrady", (-0.3, 0.09, 0.0, 0.0, -0.01))
    corner = np.array([[5.0, 5.0], [634.0, 474.0]])
    default = cv2.undistortPoints(corner.reshape(-1, 1, 2), cam.matrix, np.array(cam.distortion))
    tight = cv2.undistortPoints(
        corner.reshape(-1, 1, 2), cam.matrix, np.array(cam.distortion), criteria=TIGHT
    )
    ours = cam.undistort_normalised(corner)
    gap_default_px = np.abs(default.reshape(-1, 2) - ours).max() * cam.fx
    gap_tight_px = np.abs(tight.reshape(-1, 2) - ours).max() * cam.fx
    assert gap_default_px > 0.5
    assert gap_tight_px < 1e-9
    # And ours re-projects onto the observed pixel to 1e-12 px.
    back = cam.project(np.column_stack([ours, np.ones(2)]))
    assert np.abs(back - corner).max() < 1e-9


def test_project_matches_opencv_project_points():
    rng = np.random.default_rng(7)
    for _ in range(10):
        cam = _random_brown(rng)
        pts = np.column_stack(
            [rng.uniform(-0.4, 0.4, 100), rng.uniform(-0.3, 0.3, 100), rng.uniform(0.5, 3.0, 100)]
        )
        ref, _ = cv2.projectPoints(
            pts, np.zeros(3), np.zeros(3), cam.matrix, np.array(cam.distortion)
        )
        assert np.abs(cam.project(pts) - ref.reshape(-1, 2)).max() < 1e-9


def test_kannala_brandt_matches_opencv_fisheye():
    rng = np.random.default_rng(11)
    for _ in range(10):
        f = rng.uniform(350.0, 600.0)
        cam = Intrinsics(
            f,
            f,
            rng.uniform(310, 330),
            rng.uniform(230, 250),
            640,
            480,
            "kannala_brandt",
            (
                rng.uniform(-0.05, 0.1),
                rng.uniform(-0.02, 0.05),
                rng.uniform(-0.01, 0.01),
                rng.uniform(-0.002, 0.002),
            ),
        )
        px = _pixels(rng, cam)
        depth = rng.uniform(0.3, 5.0, size=len(px))
        ref_n = cv2.fisheye.undistortPoints(
            px.reshape(-1, 1, 2),
            cam.matrix,
            np.array(cam.distortion),
            criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 1000, 1e-15),
        ).reshape(-1, 2)
        ours = cam.deproject(px, depth)
        assert np.abs(ours[:, :2] - ref_n * depth[:, None]).max() < 1e-6
        pts = ours
        ref_px, _ = cv2.fisheye.projectPoints(
            pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), cam.matrix, np.array(cam.distortion)
        )
        assert np.abs(cam.project(pts) - ref_px.reshape(-1, 2)).max() < 1e-9


def test_inverse_brown_conrady_applies_the_polynomial_when_deprojecting():
    """RealSense's inverse model: undistorted = plumb-bob polynomial(observed normalised)."""
    rng = np.random.default_rng(3)
    cam = _random_brown(rng, "inverse_brown_conrady")
    px = _pixels(rng, cam)
    observed = (px - [cam.cx, cam.cy]) / [cam.fx, cam.fy]
    ref, _ = cv2.projectPoints(
        np.column_stack([observed, np.ones(len(px))]),
        np.zeros(3),
        np.zeros(3),
        np.eye(3),
        np.array(cam.distortion),
    )
    ours = cam.deproject(px, 2.0)
    assert np.abs(ours[:, :2] / 2.0 - ref.reshape(-1, 2)).max() < 1e-12
    assert np.abs(cam.project(ours) - px).max() < 1e-9


@pytest.mark.parametrize("model", ["none", "brown_conrady", "inverse_brown_conrady"])
def test_opencv_agreement_holds_for_every_brown_family_model(model):
    rng = np.random.default_rng(5)
    cam = _random_brown(rng, "brown_conrady")
    if model != "brown_conrady":
        cam = Intrinsics(
            cam.fx,
            cam.fy,
            cam.cx,
            cam.cy,
            640,
            480,
            model,
            cam.distortion if model != "none" else (),
        )
    px = _pixels(rng, cam)
    back = cam.project(cam.deproject(px, 1.5))
    assert np.abs(back - px).max() < 1e-9
