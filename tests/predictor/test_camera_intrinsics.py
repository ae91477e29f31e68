"""Intrinsics: validation, JSON, shapes, project∘deproject identity (hypothesis)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from predictor.camera.intrinsics import Intrinsics
from predictor.errors import (
    InvalidIntrinsicsError,
    InvalidPixelError,
    NonPositiveFocalLengthError,
    PredictionError,
    UndistortionError,
)


@pytest.mark.parametrize("name,value", [("fx", 0.0), ("fx", -615.0), ("fy", -1e-3)])
def test_non_positive_focal_length_names_the_value(name, value):
    kwargs = dict(fx=600.0, fy=600.0, cx=320.0, cy=240.0, width=640, height=480)
    kwargs[name] = value
    with pytest.raises(NonPositiveFocalLengthError) as info:
        Intrinsics(**kwargs)
    assert f"{name}={value!r}" in str(info.value)
    assert isinstance(info.value, InvalidIntrinsicsError)
    assert isinstance(info.value, PredictionError)


@pytest.mark.parametrize("name,value", [("fx", 1e300), ("fy", 640_001.0)])
def test_absurd_focal_length_names_the_value(name, value):
    """fx = 1e300 was taken (every ray along the optical axis, a trajectory extracted from a
    meaningless camera, exit 0); above 1000 x the image's longer side it is refused."""
    kwargs = dict(fx=600.0, fy=600.0, cx=320.0, cy=240.0, width=640, height=480)
    kwargs[name] = value
    with pytest.raises(InvalidIntrinsicsError) as info:
        Intrinsics(**kwargs)
    assert f"{name}={value!r}" in str(info.value) and "check the units" in str(info.value)
    kwargs[name] = 640_000.0  # exactly 1000 x 640: still a camera (a 0.057° field of view)
    assert Intrinsics(**kwargs).fx > 0


@pytest.mark.parametrize(
    "model,coeffs",
    [
        ("brown_conrady", (0.1, 0.0, 0.0, 0.0)),
        ("brown_conrady", (0.1,) * 8),
        ("kannala_brandt", (0.1, 0.0, 0.0, 0.0, 0.0)),
        ("inverse_brown_conrady", ()),
    ],
)
def test_wrong_distortion_length_is_an_error(model, coeffs):
    with pytest.raises(
        InvalidIntrinsicsError, match=f"takes {4 if model == 'kannala_brandt' else 5}"
    ):
        Intrinsics(600, 600, 320, 240, 640, 480, model, coeffs)


def test_other_invalid_intrinsics():
    with pytest.raises(InvalidIntrinsicsError, match="Unknown distortion_model 'plumbbob'"):
        Intrinsics(600, 600, 320, 240, 640, 480, "plumbbob", (0, 0, 0, 0, 0))
    with pytest.raises(InvalidIntrinsicsError, match="non-zero"):
        Intrinsics(600, 600, 320, 240, 640, 480, "none", (0.1, 0, 0, 0, 0))
    with pytest.raises(InvalidIntrinsicsError, match="width=0"):
        Intrinsics(600, 600, 320, 240, 0, 480)
    with pytest.raises(InvalidIntrinsicsError, match="not finite"):
        Intrinsics(600, 600, float("nan"), 240, 640, 480)
    # 'none' normalises to five zeros whatever was given (empty or zeros).
    assert Intrinsics(600, 600, 320, 240, 640, 480, "none", ()).distortion == (0.0,) * 5


def test_pinhole_values_depth_is_z_and_shapes():
    cam = Intrinsics(fx=500.0, fy=400.0, cx=320.0, cy=240.0, width=640, height=480)
    p = cam.deproject([420.0, 140.0], 2.0)
    assert p.shape == (3,)
    np.testing.assert_allclose(p, [0.4, -0.5, 2.0], atol=1e-15)  # x right, y down, z = depth
    many = cam.deproject([[420.0, 140.0], [320.0, 240.0]], [2.0, 1.0])
    assert many.shape == (2, 3)
    np.testing.assert_allclose(many[1], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(cam.project(p), [420.0, 140.0])
    assert cam.project(many).shape == (2, 2)
    pixels = np.array([[1.0, 2.0]])
    cam.deproject(pixels, 1.0)
    np.testing.assert_array_equal(pixels, [[1.0, 2.0]])  # caller's array untouched


def test_bad_pixels_points_and_depths():
    cam = Intrinsics.standard()
    with pytest.raises(InvalidPixelError, match="depth 0.0"):
        cam.deproject([10.0, 10.0], 0.0)
    with pytest.raises(InvalidPixelError, match="one depth"):
        cam.deproject([[1.0, 2.0], [3.0, 4.0]], [1.0, 2.0, 3.0])
    with pytest.raises(InvalidPixelError, match=r"shape \(2,\) or pixels"):
        cam.deproject([1.0, 2.0, 3.0], 1.0)
    with pytest.raises(InvalidPixelError, match="in front of the camera"):
        cam.project([0.0, 0.0, -1.0])


def test_json_round_trip_and_realsense_spellings():
    cam = Intrinsics(
        612.3, 611.9, 318.2, 243.7, 640, 480, "brown_conrady", (0.1, -0.2, 1e-3, -2e-3, 0.05)
    )
    assert Intrinsics.from_json(json.dumps(cam.to_json())) == cam
    rs = {
        "width": 640,
        "height": 480,
        "ppx": 318.2,
        "ppy": 243.7,
        "fx": 612.3,
        "fy": 611.9,
        "model": "Inverse Brown Conrady",
        "coeffs": [0.0, 0.0, 0.0, 0.0, 0.0],
    }
    got = Intrinsics.from_json(rs)
    assert got.distortion_model == "inverse_brown_conrady"
    assert (got.cx, got.cy) == (318.2, 243.7)
    cv = {
        "camera_matrix": cam.matrix.tolist(),
        "dist_coeffs": list(cam.distortion),
        "width": 640,
        "height": 480,
        "distortion_model": "plumb_bob",
    }
    assert Intrinsics.from_json(cv) == cam
    with pytest.raises(InvalidIntrinsicsError, match="lacks fx"):
        Intrinsics.from_json({"fy": 1, "cx": 1, "cy": 1, "width": 1, "height": 1})


def test_standard_and_scaled():
    cam = Intrinsics.standard()
    assert (cam.fx, cam.cx, cam.cy, cam.width, cam.height) == (615.0, 319.5, 239.5, 640, 480)
    half = cam.scaled(320, 240)
    # The same ray: pixel-centre convention kept across the resize.
    ray = cam.deproject([100.0, 50.0], 1.0)
    np.testing.assert_allclose(half.project(ray), [(100.0 + 0.5) / 2 - 0.5, (50.0 + 0.5) / 2 - 0.5])


def test_beyond_the_fold_is_an_undistortion_error():
    # x_d = x (1 - r²) peaks at r = 1/√3 (x_d ≈ 0.385): a pixel at x_d = 0.5 has no preimage.
    cam = Intrinsics(500, 500, 320, 240, 640, 480, "brown_conrady", (-1.0, 0.0, 0.0, 0.0, 0.0))
    with pytest.raises(UndistortionError, match=r"pixel \(570.000, 240.000\)"):
        cam.deproject([570.0, 240.0], 1.0)
    # Inside the fold it converges.
    assert abs(cam.project(cam.deproject([400.0, 240.0], 1.0))[0] - 400.0) < 1e-9


def _monotonic_over_image(cam: Intrinsics) -> bool:
    """Valid intrinsics for the identity: the radial polynomial does not fold inside the image
    (with a 10 % margin for the tangential terms)."""
    k1, k2, _, _, k3 = cam.distortion
    corners = np.array(
        [[0, 0], [cam.width - 1, 0], [0, cam.height - 1], [cam.width - 1, cam.height - 1]]
    )
    rd_max = float(
        np.max(np.hypot((corners[:, 0] - cam.cx) / cam.fx, (corners[:, 1] - cam.cy) / cam.fy))
    )
    r = np.linspace(0.0, 3.0, 3001)
    g = r * (1 + k1 * r**2 + k2 * r**4 + k3 * r**6)
    dg = np.diff(g)
    fold = np.flatnonzero(dg <= 0)
    reach = g[fold[0]] if fold.size else g[-1]
    return reach > 1.1 * rd_max


coefficient = st.floats(-0.3, 0.3, allow_nan=False)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    fx=st.floats(200.0, 2000.0),
    aspect=st.floats(0.9, 1.1),
    cxr=st.floats(0.3, 0.7),
    cyr=st.floats(0.3, 0.7),
    size=st.sampled_from([(640, 480), (1280, 720), (424, 240), (848, 480)]),
    model=st.sampled_from(["none", "brown_conrady", "inverse_brown_conrady"]),
    k=st.tuples(
        coefficient,
        st.floats(-0.1, 0.1),
        st.floats(-0.01, 0.01),
        st.floats(-0.01, 0.01),
        st.floats(-0.05, 0.05),
    ),
    seed=st.integers(0, 2**31),
)
def test_project_deproject_identity_for_any_valid_intrinsics(
    fx, aspect, cxr, cyr, size, model, k, seed
):
    w, h = size
    cam = Intrinsics(fx, fx * aspect, cxr * w, cyr * h, w, h, model, k if model != "none" else ())
    assume(model == "none" or _monotonic_over_image(cam))
    rng = np.random.default_rng(seed)
    px = rng.uniform([0, 0], [w - 1, h - 1], size=(50, 2))
    depth = rng.uniform(0.1, 10.0, size=50)
    points = cam.deproject(px, depth)
    np.testing.assert_allclose(points[:, 2], depth, rtol=0, atol=0)
    assert np.abs(cam.project(points) - px).max() < 1e-8


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    f=st.floats(150.0, 1500.0),
    k=st.tuples(
        st.floats(-0.1, 0.1),
        st.floats(-0.05, 0.05),
        st.floats(-0.01, 0.01),
        st.floats(-0.005, 0.005),
    ),
    seed=st.integers(0, 2**31),
)
def test_kannala_brandt_identity(f, k, seed):
    cam = Intrinsics(f, f, 319.5, 239.5, 640, 480, "kannala_brandt", k)
    # Valid: every pixel of the image sees a ray less than 90° off the axis, on the first branch.
    theta = np.linspace(0.0, np.pi / 2, 2001)
    t2 = theta**2
    theta_d = theta * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))))
    fold = np.flatnonzero(np.diff(theta_d) <= 0)
    reach = theta_d[fold[0]] if fold.size else theta_d[-1]
    assume(reach > 1.05 * np.hypot(319.5, 239.5) / f)
    rng = np.random.default_rng(seed)
    px = rng.uniform([0, 0], [639, 479], size=(50, 2))
    assert np.abs(cam.project(cam.deproject(px, 1.0)) - px).max() < 1e-8
