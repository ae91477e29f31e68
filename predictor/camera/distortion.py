"""Lens distortion models and their inversion, for :class:`predictor.camera.Intrinsics`.

The models (``Intrinsics.distortion_model``):

``"none"``
    Pure pinhole. ``distortion`` must be empty or all zero; it is stored as five zeros.
``"brown_conrady"``
    OpenCV's plumb-bob, ``distortion = (k1, k2, p1, p2, k3)``::

        r² = x² + y²,  s = 1 + k1 r² + k2 r⁴ + k3 r⁶
        x_d = x s + 2 p1 x y + p2 (r² + 2 x²)
        y_d = y s + p1 (r² + 2 y²) + 2 p2 x y

    ``project`` applies it; ``deproject`` inverts it by Newton iterations (see below).
``"inverse_brown_conrady"``
    RealSense's ``RS2_DISTORTION_INVERSE_BROWN_CONRADY``: the same polynomial, but it maps the
    *distorted* (observed) normalised coordinates to the undistorted ones, so ``deproject`` applies
    it directly and ``project`` inverts it.
``"kannala_brandt"``
    OpenCV's fisheye model (RealSense's ``KANNALA_BRANDT4``), ``distortion = (k1, k2, k3, k4)``::

        θ = atan(r),  θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸),  (x_d, y_d) = (θ_d / r) (x, y)

Inverting a distortion polynomial takes the root on its first increasing branch (the physical
one): the radial part is inverted by bisection on ``[0, fold]``, where ``fold`` is the first
radius at which the radial polynomial stops increasing, then damped Newton iterations (analytic
Jacobian) add the tangential terms until the residual, measured in pixels, is below
``UNDISTORT_TOLERANCE_PX`` (1e-12 px). OpenCV's ``undistortPoints`` runs 5 fixed-point
iterations by default and does not check convergence; with ``criteria=(COUNT + EPS, 1000,
1e-13)`` it agrees with this module to better than 1e-9 px
(tests/predictor/test_camera_opencv.py). A pixel
that no ray maps to (beyond the fold of a strong barrel distortion, or more than 90° off the axis
for Kannala–Brandt) raises :class:`~predictor.errors.UndistortionError`.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from predictor.errors import UndistortionError

__all__ = [
    "DISTORTION_LENGTHS",
    "DISTORTION_MODELS",
    "UNDISTORT_TOLERANCE_PX",
    "CameraParameters",
    "brown_conrady",
    "invert_distortion",
    "invert_kannala_brandt",
    "kannala_brandt",
]

DISTORTION_MODELS = ("none", "brown_conrady", "inverse_brown_conrady", "kannala_brandt")
"""The distortion models :class:`Intrinsics` understands."""

DISTORTION_LENGTHS = {
    "none": 5,
    "brown_conrady": 5,
    "inverse_brown_conrady": 5,
    "kannala_brandt": 4,
}
"""Number of distortion coefficients of each model: (k1, k2, p1, p2, k3) or (k1, k2, k3, k4)."""

UNDISTORT_TOLERANCE_PX = 1e-12
"""Residual [px] at which the Newton inversion of a distortion polynomial stops."""

_MAX_NEWTON_ITERATIONS = 100


class CameraParameters(Protocol):
    """What the inversion reads of a camera (:class:`predictor.camera.Intrinsics`): focal
    lengths and principal point [px], the distortion model and its coefficients."""

    fx: float
    fy: float
    cx: float
    cy: float
    distortion_model: str
    distortion: tuple[float, ...]


def _radial_fold(cam: CameraParameters) -> float:
    """The radius (normalised; angle θ for Kannala–Brandt) where the radial polynomial stops
    increasing: its inverse is taken on ``[0, fold]``. ``inf`` if it never folds."""
    if cam.distortion_model == "kannala_brandt":
        k1, k2, k3, k4 = cam.distortion
        coeffs = [9 * k4, 7 * k3, 5 * k2, 3 * k1, 1.0]  # dθ_d/dθ as a polynomial in θ²
        cap = np.pi / 2
    else:
        k1, k2, _, _, k3 = cam.distortion
        coeffs = [7 * k3, 5 * k2, 3 * k1, 1.0]  # d(r s)/dr as a polynomial in r²
        cap = np.inf
    # Drop negligible leading terms (they make np.roots' companion matrix blow up).
    big = max(abs(c) for c in coeffs)
    while len(coeffs) > 1 and abs(coeffs[0]) < 1e-12 * big:
        coeffs = coeffs[1:]
    roots = np.roots(coeffs) if len(coeffs) > 1 else np.array([])
    real = np.sort(roots[(np.abs(roots.imag) < 1e-9) & (roots.real > 0)].real)
    for s2 in real:  # the first root where the derivative really turns negative
        if np.polyval(coeffs, s2 * (1 + 1e-6)) < 0.0:
            return min(float(np.sqrt(s2)), cap)
    return cap


def _radial(cam: CameraParameters, r: np.ndarray) -> np.ndarray:
    if cam.distortion_model == "kannala_brandt":
        k1, k2, k3, k4 = cam.distortion
        t2 = r * r
        return r * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
    k1, k2, _, _, k3 = cam.distortion
    r2 = r * r
    return r * (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))


def _radial_inverse(cam: CameraParameters, rd: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``r`` in ``[0, fold]`` with ``radial(r) == rd`` (bisection; raises where none)."""
    fold = _radial_fold(cam)
    if np.isfinite(fold):
        reach = float(_radial(cam, np.array([fold]))[0])
        beyond = rd > reach * (1.0 + 1e-12)
        if beyond.any():
            _raise_unreachable(cam, target, int(np.flatnonzero(beyond)[0]), fold, reach)
        hi = np.full_like(rd, fold)
    else:
        hi = np.maximum(rd, 1.0) * 2.0
        for _ in range(64):
            short = _radial(cam, hi) < rd
            if not short.any():
                break
            hi[short] *= 2.0
    lo = np.zeros_like(rd)
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        low = _radial(cam, mid) < rd
        lo = np.where(low, mid, lo)
        hi = np.where(low, hi, mid)
    return 0.5 * (lo + hi)


def _raise_unreachable(
    cam: CameraParameters, target: np.ndarray, i: int, fold: float, reach: float
) -> None:
    u = target[i, 0] * cam.fx + cam.cx
    v = target[i, 1] * cam.fy + cam.cy
    what = "θ" if cam.distortion_model == "kannala_brandt" else "r"
    raise UndistortionError(
        f"Cannot invert the {cam.distortion_model} distortion {cam.distortion} at pixel "
        f"({u:.3f}, {v:.3f}) (normalised radius {np.hypot(*target[i]):.4g}): the radial "
        f"polynomial stops increasing at {what} = {fold:.4g}, where it reaches {reach:.4g}"
        + (" (90° off the optical axis)" if fold == np.pi / 2 else "")
        + ", so no ray maps to this pixel. Check the coefficients (their model and order), "
        "or keep to pixels inside the calibrated field of view."
    )


def invert_distortion(cam: CameraParameters, target: np.ndarray, forward: Any) -> np.ndarray:
    """Solve ``forward(x) == target`` (N, 2) for the root on the polynomial's first branch.

    The radial part is inverted by bisection on ``[0, fold]``; damped Newton iterations with
    the analytic Jacobian then add the tangential terms, to a residual of 1e-12 px.
    """
    coeffs = cam.distortion
    scale = np.array([cam.fx, cam.fy])
    rd = np.hypot(target[:, 0], target[:, 1])
    r0 = _radial_inverse(cam, rd, target)
    ratio = np.where(rd > 0.0, r0 / np.where(rd > 0.0, rd, 1.0), 1.0)
    x = target * ratio[:, None]
    f, jac = forward(x, coeffs)
    res = f - target
    err = np.abs(res * scale).max(axis=1)
    active = err > UNDISTORT_TOLERANCE_PX
    for _ in range(_MAX_NEWTON_ITERATIONS):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        j = jac[idx]
        r = res[idx]
        det = j[:, 0, 0] * j[:, 1, 1] - j[:, 0, 1] * j[:, 1, 0]
        singular = np.abs(det) < 1e-14
        det = np.where(singular, 1.0, det)
        dx = np.empty_like(r)
        dx[:, 0] = (j[:, 1, 1] * r[:, 0] - j[:, 0, 1] * r[:, 1]) / det
        dx[:, 1] = (-j[:, 1, 0] * r[:, 0] + j[:, 0, 0] * r[:, 1]) / det
        dx[singular] = r[singular]  # fall back to a fixed-point step
        step = np.ones(len(idx))
        old = err[idx]
        # Backtracking: halve the step until the pixel residual does not grow.
        for _ in range(30):
            trial = x[idx] - step[:, None] * dx
            ft, jt = forward(trial, coeffs)
            rt = ft - target[idx]
            et = np.abs(rt * scale).max(axis=1)
            worse = ~(et <= old) & (step > 1e-6)
            if not worse.any():
                break
            step[worse] *= 0.5
        x[idx] = trial
        f[idx], jac[idx], res[idx], err[idx] = ft, jt, rt, et
        stalled = np.abs(step[:, None] * dx).max(axis=1) * scale.max() < 1e-15
        active[idx] = (et > UNDISTORT_TOLERANCE_PX) & ~stalled
    det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
    _check_converged(cam, target, np.where(det > 0.0, err, np.inf))
    return x


def invert_kannala_brandt(cam: CameraParameters, xd: np.ndarray) -> np.ndarray:
    """Invert the fisheye model: θ from θ_d on ``[0, min(fold, π/2))``, then r = tan θ."""
    rd = np.hypot(xd[:, 0], xd[:, 1])
    theta = _radial_inverse(cam, rd, xd)
    err = np.abs(_radial(cam, theta) - rd) * max(cam.fx, cam.fy)
    near_90 = theta >= np.pi / 2 - 1e-9
    if near_90.any():
        fold = _radial_fold(cam)
        i = int(np.flatnonzero(near_90)[0])
        _raise_unreachable(cam, xd, i, fold, float(_radial(cam, np.array([fold]))[0]))
    _check_converged(cam, xd, err)
    r = np.tan(theta)
    ratio = np.where(rd > 0.0, r / np.where(rd > 0.0, rd, 1.0), 1.0)
    return xd * ratio[:, None]


def _check_converged(cam: CameraParameters, target: np.ndarray, err: np.ndarray) -> None:
    # Round-off can stop the iterations a few ulps short of 1e-12 px: accept up to 1e-9 px.
    bad = ~(err <= 1e-9)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        u = target[i, 0] * cam.fx + cam.cx
        v = target[i, 1] * cam.fy + cam.cy
        raise UndistortionError(
            f"Cannot invert the {cam.distortion_model} distortion {cam.distortion} at pixel "
            f"({u:.3f}, {v:.3f}) (residual {err[i]:.3g} px after {_MAX_NEWTON_ITERATIONS} "
            "Newton iterations, or a solution past the fold of the polynomial). Check the "
            "coefficients (their model and order), or keep to pixels inside the calibrated "
            "field of view."
        )


def brown_conrady(xy: np.ndarray, coeffs: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Plumb-bob polynomial on normalised ``(N, 2)`` coordinates and its ``(N, 2, 2)`` Jacobian."""
    k1, k2, p1, p2, k3 = coeffs
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    s = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    ds = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)  # d s / d r²
    out = np.empty_like(xy)
    out[:, 0] = x * s + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    out[:, 1] = y * s + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    jac = np.empty((xy.shape[0], 2, 2))
    jac[:, 0, 0] = s + 2.0 * x * x * ds + 2.0 * p1 * y + 6.0 * p2 * x
    jac[:, 0, 1] = 2.0 * x * y * ds + 2.0 * p1 * x + 2.0 * p2 * y
    jac[:, 1, 0] = 2.0 * x * y * ds + 2.0 * p1 * x + 2.0 * p2 * y
    jac[:, 1, 1] = s + 2.0 * y * y * ds + 6.0 * p1 * y + 2.0 * p2 * x
    return out, jac


def kannala_brandt(xy: np.ndarray, coeffs: tuple[float, ...]) -> np.ndarray:
    """Fisheye (equidistant) distortion of normalised ``(N, 2)`` coordinates."""
    k1, k2, k3, k4 = coeffs
    r = np.hypot(xy[:, 0], xy[:, 1])
    theta = np.arctan(r)
    t2 = theta * theta
    theta_d = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
    ratio = np.where(r > 1e-300, theta_d / np.where(r > 1e-300, r, 1.0), 1.0)
    return xy * ratio[:, None]
