"""The pinhole camera with lens distortion, and robust depth reading (torch-free).

Conventions (OpenCV's):

- **Pixels** ``(u, v)`` [px]: ``u`` along the image columns (right), ``v`` along the rows (down);
  integer values are pixel *centres*, so the top-left pixel is ``(0, 0)`` and ``depth[v, u]`` is
  the value at ``(u, v)``.
- **Camera frame** [m]: x right, y down, z forward (the optical axis); the depth of a point is its
  z coordinate (what RealSense and Kinect depth images store), not its distance to the centre.
- **Normalised coordinates** ``(x, y) = (X / Z, Y / Z)``; a pixel is ``(fx x_d + cx, fy y_d + cy)``
  where ``(x_d, y_d)`` are the distorted normalised coordinates.

Distortion models (``Intrinsics.distortion_model``):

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
1e-13)`` it agrees with this module to better than 1e-9 px (tests/test_camera_opencv.py). A pixel
that no ray maps to (beyond the fold of a strong barrel distortion, or more than 90° off the axis
for Kannala–Brandt) raises :class:`~predictor.errors.UndistortionError`.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from predictor.errors import (
    InvalidIntrinsicsError,
    InvalidPixelError,
    NonPositiveFocalLengthError,
    NoValidDepthError,
    UndistortionError,
)

__all__ = [
    "DEFAULT_DEPTH_RANGE",
    "DEFAULT_DEPTH_WINDOW",
    "DISTORTION_LENGTHS",
    "DISTORTION_MODELS",
    "UNDISTORT_TOLERANCE_PX",
    "Intrinsics",
    "depth_in_window",
    "depth_to_metres",
    "robust_depth",
]

logger = logging.getLogger(__name__)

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

DEFAULT_DEPTH_WINDOW = 5
"""Side [px] of the square window whose valid depths are median-filtered (odd)."""

DEFAULT_DEPTH_RANGE = (0.1, 10.0)
"""Valid depth range [m]: outside it a depth is the camera's blind area (RealSense D4xx-like)."""

# Aliases accepted by Intrinsics.from_json (RealSense's and other tools' spellings).
_MODEL_ALIASES = {
    "none": "none",
    "brown_conrady": "brown_conrady",
    "plumb_bob": "brown_conrady",
    "radtan": "brown_conrady",
    "inverse_brown_conrady": "inverse_brown_conrady",
    "kannala_brandt": "kannala_brandt",
    "kannala_brandt4": "kannala_brandt",
    "fisheye": "kannala_brandt",
    "equidistant": "kannala_brandt",
}


def _as_float(name: str, value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidIntrinsicsError(
            f"Intrinsics {name}={value!r} is not a number; give it in pixels as a float."
        ) from exc
    if not math.isfinite(out):
        raise InvalidIntrinsicsError(
            f"Intrinsics {name}={value!r} is not finite; give a real value."
        )
    return out


#: The largest focal length an Intrinsics takes, as a multiple of the image's longer side
#: (a field of view of 0.057°; long telephoto lenses stay below 100).
MAX_FOCAL_RATIO = 1000.0


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics with lens distortion, as OpenCV's plumb-bob writes them.

    Attributes:
        fx, fy: focal lengths [px], positive.
        cx, cy: principal point [px] (pixel-centre convention: the top-left pixel is (0, 0)).
        width, height: image size [px] the intrinsics belong to.
        distortion_model: one of :data:`DISTORTION_MODELS` (see the module docstring).
        distortion: the coefficients, ``(k1, k2, p1, p2, k3)`` for the Brown–Conrady models,
            ``(k1, k2, k3, k4)`` for Kannala–Brandt; empty or zeros for ``"none"``.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    distortion_model: str = "none"
    distortion: tuple[float, ...] = field(default=(0.0, 0.0, 0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        for name in ("fx", "fy"):
            value = _as_float(name, getattr(self, name))
            if value <= 0.0:
                raise NonPositiveFocalLengthError(
                    f"Intrinsics {name}={value!r} px is not positive; a focal length is the "
                    "(positive) number of pixels per unit of normalised image coordinate, "
                    "e.g. about 615 px for a RealSense D435 colour stream at 640×480."
                )
            object.__setattr__(self, name, value)
        for name in ("cx", "cy"):
            object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        for name in ("width", "height"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, np.integer, float))
                or int(value) != value
                or int(value) <= 0
            ):
                raise InvalidIntrinsicsError(
                    f"Intrinsics {name}={value!r} is not a positive whole number of pixels."
                )
            object.__setattr__(self, name, int(value))
        side = max(self.width, self.height)
        for name in ("fx", "fy"):  # fx = 1e300 "works", every ray then leaves along the axis
            value = getattr(self, name)
            if value > MAX_FOCAL_RATIO * side:
                fov = math.degrees(2 * math.atan(0.5 / MAX_FOCAL_RATIO))
                raise InvalidIntrinsicsError(
                    f"Intrinsics {name}={value!r} px on a {self.width}×{self.height} image: a"
                    f" field of view under {fov:.2g}° (more than {MAX_FOCAL_RATIO:g} × the"
                    " image side); check the units, pixels"
                )
        model = self.distortion_model
        if model not in DISTORTION_MODELS:
            raise InvalidIntrinsicsError(
                f"Unknown distortion_model {model!r}; use one of {', '.join(DISTORTION_MODELS)}."
            )
        try:
            coeffs = tuple(float(c) for c in np.asarray(self.distortion, dtype=float).ravel())
        except (TypeError, ValueError) as exc:
            raise InvalidIntrinsicsError(
                f"Intrinsics distortion={self.distortion!r} is not a sequence of numbers."
            ) from exc
        if not all(math.isfinite(c) for c in coeffs):
            raise InvalidIntrinsicsError(
                f"Intrinsics distortion={coeffs!r} holds a non-finite coefficient."
            )
        expected = DISTORTION_LENGTHS[model]
        if model == "none":
            if any(c != 0.0 for c in coeffs):
                raise InvalidIntrinsicsError(
                    f"distortion_model='none' with non-zero distortion={coeffs!r}; set "
                    "distortion_model='brown_conrady' (OpenCV plumb-bob) or drop the coefficients."
                )
            coeffs = (0.0,) * expected
        elif len(coeffs) != expected:
            names = "(k1, k2, k3, k4)" if model == "kannala_brandt" else "(k1, k2, p1, p2, k3)"
            raise InvalidIntrinsicsError(
                f"distortion_model={model!r} takes {expected} coefficients {names}, got "
                f"{len(coeffs)}: {coeffs!r}."
            )
        object.__setattr__(self, "distortion", coeffs)

    # ------------------------------------------------------------------ constructors and JSON

    @classmethod
    def standard(cls, width: int = 640, height: int = 480) -> Intrinsics:
        """A RealSense-D435-like colour camera without distortion (fx = fy = 615 px at 640×480).

        The principal point is the image centre ``((width - 1) / 2, (height - 1) / 2)``; the
        focal length scales with ``width`` (about 55° × 43° field of view).
        """
        f = 615.0 * width / 640.0
        return cls(
            fx=f, fy=f, cx=(width - 1) / 2.0, cy=(height - 1) / 2.0, width=width, height=height
        )

    @property
    def matrix(self) -> np.ndarray:
        """The 3×3 camera matrix K (a new array)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``: the shape of an image (or depth map) of this camera."""
        return (self.height, self.width)

    def scaled(self, width: int, height: int) -> Intrinsics:
        """The intrinsics of the same camera with its images resized to ``width`` × ``height``.

        The pixel-centre convention is kept: ``c' = (c + 0.5) s - 0.5``. Distortion coefficients
        act on normalised coordinates and do not change.
        """
        sx, sy = width / self.width, height / self.height
        return Intrinsics(
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
            width=width,
            height=height,
            distortion_model=self.distortion_model,
            distortion=self.distortion,
        )

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (``json.dumps`` it); :meth:`from_json` reads it back exactly."""
        return {
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "width": self.width,
            "height": self.height,
            "distortion_model": self.distortion_model,
            "distortion": list(self.distortion),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any] | str) -> Intrinsics:
        """Intrinsics from :meth:`to_json`'s dict (or its JSON text).

        Also accepts RealSense's spellings (``ppx``/``ppy`` for ``cx``/``cy``, ``coeffs`` for
        ``distortion``, ``model`` for ``distortion_model`` with names such as
        ``"Inverse Brown Conrady"`` or ``"Kannala Brandt4"``) and an OpenCV camera matrix
        (``camera_matrix`` 3×3 with ``dist_coeffs``), so a camera's own dump can be used as is.
        """
        if isinstance(data, str):
            try:
                data = json.loads(data)
            except json.JSONDecodeError as exc:
                raise InvalidIntrinsicsError(f"Intrinsics JSON does not parse: {exc}.") from exc
        if not isinstance(data, Mapping):
            raise InvalidIntrinsicsError(
                f"Intrinsics JSON must be an object with fx, fy, cx, cy, width, height; got "
                f"{type(data).__name__}."
            )
        d = dict(data)
        if "camera_matrix" in d:
            k = np.asarray(d.pop("camera_matrix"), dtype=float)
            if k.shape != (3, 3):
                raise InvalidIntrinsicsError(
                    f"Intrinsics camera_matrix has shape {k.shape}, expected (3, 3)."
                )
            d.setdefault("fx", k[0, 0])
            d.setdefault("fy", k[1, 1])
            d.setdefault("cx", k[0, 2])
            d.setdefault("cy", k[1, 2])
        for alias, name in (
            ("ppx", "cx"),
            ("ppy", "cy"),
            ("coeffs", "distortion"),
            ("dist_coeffs", "distortion"),
            ("model", "distortion_model"),
        ):
            if alias in d and name not in d:
                d[name] = d.pop(alias)
        missing = [k for k in ("fx", "fy", "cx", "cy", "width", "height") if k not in d]
        if missing:
            raise InvalidIntrinsicsError(
                f"Intrinsics JSON lacks {', '.join(missing)}; it holds {sorted(data)}."
            )
        raw_model = str(d.get("distortion_model", "none"))
        key = raw_model.strip().lower().replace(" ", "_").replace("-", "_")
        key = key.removeprefix("distortion.").removeprefix("rs2_distortion_")
        if key not in _MODEL_ALIASES:
            raise InvalidIntrinsicsError(
                f"Unknown distortion model {raw_model!r} in intrinsics JSON; use one of "
                f"{', '.join(DISTORTION_MODELS)}."
            )
        model = _MODEL_ALIASES[key]
        distortion = d.get("distortion", ())
        if model == "none" and distortion is not None and not any(distortion):
            distortion = ()
        return cls(
            fx=d["fx"],
            fy=d["fy"],
            cx=d["cx"],
            cy=d["cy"],
            width=d["width"],
            height=d["height"],
            distortion_model=model,
            distortion=tuple(distortion) if distortion is not None else (),
        )

    # ------------------------------------------------------------------ geometry

    def deproject(self, pixel: Any, depth: Any) -> np.ndarray:
        """The point [m] in the camera frame seen at ``pixel`` [px] with z coordinate ``depth`` [m].

        Args:
            pixel: ``(2,)`` or ``(N, 2)`` pixel coordinates ``(u, v)`` (observed, i.e. distorted).
            depth: scalar, or ``(N,)`` for ``N`` pixels: the z coordinate [m], positive.

        Returns:
            ``(3,)`` or ``(N, 3)`` points ``(x, y, z)`` in the camera frame (x right, y down,
            z forward), ``z == depth``.
        """
        uv, single = self._pixels(pixel)
        z = np.asarray(depth, dtype=float)
        if single:
            if z.size != 1:
                raise InvalidPixelError(
                    f"deproject got one pixel but depth of shape {z.shape}; give one depth [m]."
                )
            z = z.reshape(1)
        else:
            z = np.broadcast_to(z, (uv.shape[0],)) if z.ndim == 0 else z
            if z.shape != (uv.shape[0],):
                raise InvalidPixelError(
                    f"deproject got {uv.shape[0]} pixels but depth of shape {z.shape}; give one "
                    "depth [m] per pixel (shape (N,)) or a single scalar."
                )
        bad = ~(np.isfinite(z) & (z > 0.0))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidPixelError(
                f"deproject got depth {float(z[i])!r} m at pixel {uv[i].tolist()}; a depth must "
                "be a finite positive z coordinate [m] (read it with robust_depth, which drops "
                "invalid values)."
            )
        xn = self.undistort_normalised(uv)
        points = np.empty((uv.shape[0], 3))
        points[:, 0] = xn[:, 0] * z
        points[:, 1] = xn[:, 1] * z
        points[:, 2] = z
        return points[0] if single else points

    def project(self, point: Any) -> np.ndarray:
        """The pixel [px] at which the camera sees ``point`` [m] (camera frame, z > 0).

        Args:
            point: ``(3,)`` or ``(N, 3)`` points in the camera frame.

        Returns:
            ``(2,)`` or ``(N, 2)`` observed (distorted) pixel coordinates ``(u, v)``.
        """
        p = np.asarray(point, dtype=float)
        single = p.ndim == 1
        p = p.reshape(1, -1) if single else p
        if p.ndim != 2 or p.shape[1] != 3:
            raise InvalidPixelError(
                f"project expects a point of shape (3,) or points (N, 3) [m], got "
                f"{np.shape(point)}."
            )
        bad = ~(np.isfinite(p).all(axis=1) & (p[:, 2] > 0.0))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidPixelError(
                f"project got point {p[i].tolist()} m; it must be finite and in front of the "
                "camera (z > 0 in the camera frame: x right, y down, z forward)."
            )
        xy = p[:, :2] / p[:, 2:3]
        if self.distortion_model == "inverse_brown_conrady":
            xd = self._invert(xy, _brown_conrady)
        elif self.distortion_model == "brown_conrady":
            xd = _brown_conrady(xy, self.distortion)[0]
        elif self.distortion_model == "kannala_brandt":
            xd = _kannala_brandt(xy, self.distortion)
        else:
            xd = xy
        uv = np.empty_like(xd)
        uv[:, 0] = self.fx * xd[:, 0] + self.cx
        uv[:, 1] = self.fy * xd[:, 1] + self.cy
        return uv[0] if single else uv

    def undistort_normalised(self, pixel: Any) -> np.ndarray:
        """Undistorted normalised coordinates ``(X / Z, Y / Z)`` of observed pixels ``(N, 2)``."""
        uv, _ = self._pixels(pixel)
        xd = np.empty_like(uv)
        xd[:, 0] = (uv[:, 0] - self.cx) / self.fx
        xd[:, 1] = (uv[:, 1] - self.cy) / self.fy
        if self.distortion_model == "brown_conrady":
            return self._invert(xd, _brown_conrady)
        if self.distortion_model == "inverse_brown_conrady":
            return _brown_conrady(xd, self.distortion)[0]
        if self.distortion_model == "kannala_brandt":
            return self._invert_kannala_brandt(xd)
        return xd

    def contains(self, pixel: Any, margin: float = 0.0) -> np.ndarray:
        """Whether pixels ``(N, 2)`` (or one ``(2,)``) lie in the image, ``margin`` [px] inside."""
        uv, single = self._pixels(pixel)
        inside = (
            (uv[:, 0] >= -0.5 + margin)
            & (uv[:, 0] <= self.width - 0.5 - margin)
            & (uv[:, 1] >= -0.5 + margin)
            & (uv[:, 1] <= self.height - 0.5 - margin)
        )
        return inside[0] if single else inside

    # ------------------------------------------------------------------ internals

    @staticmethod
    def _pixels(pixel: Any) -> tuple[np.ndarray, bool]:
        uv = np.asarray(pixel, dtype=float)
        single = uv.ndim == 1
        uv = uv.reshape(1, -1) if single else uv
        if uv.ndim != 2 or uv.shape[1] != 2:
            raise InvalidPixelError(
                f"Expected a pixel of shape (2,) or pixels (N, 2) as (u, v) [px], got "
                f"{np.shape(pixel)}."
            )
        if not np.isfinite(uv).all():
            raise InvalidPixelError(f"Pixel coordinates must be finite, got {uv.tolist()[:3]}...")
        return uv, single

    def _radial_fold(self) -> float:
        """The radius (normalised; angle θ for Kannala–Brandt) where the radial polynomial stops
        increasing: its inverse is taken on ``[0, fold]``. ``inf`` if it never folds."""
        if self.distortion_model == "kannala_brandt":
            k1, k2, k3, k4 = self.distortion
            coeffs = [9 * k4, 7 * k3, 5 * k2, 3 * k1, 1.0]  # dθ_d/dθ as a polynomial in θ²
            cap = np.pi / 2
        else:
            k1, k2, _, _, k3 = self.distortion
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

    def _radial(self, r: np.ndarray) -> np.ndarray:
        if self.distortion_model == "kannala_brandt":
            k1, k2, k3, k4 = self.distortion
            t2 = r * r
            return r * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
        k1, k2, _, _, k3 = self.distortion
        r2 = r * r
        return r * (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))

    def _radial_inverse(self, rd: np.ndarray, target: np.ndarray) -> np.ndarray:
        """``r`` in ``[0, fold]`` with ``radial(r) == rd`` (bisection; raises where none)."""
        fold = self._radial_fold()
        if np.isfinite(fold):
            reach = float(self._radial(np.array([fold]))[0])
            beyond = rd > reach * (1.0 + 1e-12)
            if beyond.any():
                self._raise_unreachable(target, int(np.flatnonzero(beyond)[0]), fold, reach)
            hi = np.full_like(rd, fold)
        else:
            hi = np.maximum(rd, 1.0) * 2.0
            for _ in range(64):
                short = self._radial(hi) < rd
                if not short.any():
                    break
                hi[short] *= 2.0
        lo = np.zeros_like(rd)
        for _ in range(64):
            mid = 0.5 * (lo + hi)
            low = self._radial(mid) < rd
            lo = np.where(low, mid, lo)
            hi = np.where(low, hi, mid)
        return 0.5 * (lo + hi)

    def _raise_unreachable(self, target: np.ndarray, i: int, fold: float, reach: float) -> None:
        u = target[i, 0] * self.fx + self.cx
        v = target[i, 1] * self.fy + self.cy
        what = "θ" if self.distortion_model == "kannala_brandt" else "r"
        raise UndistortionError(
            f"Cannot invert the {self.distortion_model} distortion {self.distortion} at pixel "
            f"({u:.3f}, {v:.3f}) (normalised radius {np.hypot(*target[i]):.4g}): the radial "
            f"polynomial stops increasing at {what} = {fold:.4g}, where it reaches {reach:.4g}"
            + (" (90° off the optical axis)" if fold == np.pi / 2 else "")
            + ", so no ray maps to this pixel. Check the coefficients (their model and order), "
            "or keep to pixels inside the calibrated field of view."
        )

    def _invert(self, target: np.ndarray, forward: Any) -> np.ndarray:
        """Solve ``forward(x) == target`` (N, 2) for the root on the polynomial's first branch.

        The radial part is inverted by bisection on ``[0, fold]``; damped Newton iterations with
        the analytic Jacobian then add the tangential terms, to a residual of 1e-12 px.
        """
        coeffs = self.distortion
        scale = np.array([self.fx, self.fy])
        rd = np.hypot(target[:, 0], target[:, 1])
        r0 = self._radial_inverse(rd, target)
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
        self._check_converged(target, np.where(det > 0.0, err, np.inf))
        return x

    def _invert_kannala_brandt(self, xd: np.ndarray) -> np.ndarray:
        """Invert the fisheye model: θ from θ_d on ``[0, min(fold, π/2))``, then r = tan θ."""
        rd = np.hypot(xd[:, 0], xd[:, 1])
        theta = self._radial_inverse(rd, xd)
        err = np.abs(self._radial(theta) - rd) * max(self.fx, self.fy)
        near_90 = theta >= np.pi / 2 - 1e-9
        if near_90.any():
            fold = self._radial_fold()
            i = int(np.flatnonzero(near_90)[0])
            self._raise_unreachable(xd, i, fold, float(self._radial(np.array([fold]))[0]))
        self._check_converged(xd, err)
        r = np.tan(theta)
        ratio = np.where(rd > 0.0, r / np.where(rd > 0.0, rd, 1.0), 1.0)
        return xd * ratio[:, None]

    def _check_converged(self, target: np.ndarray, err: np.ndarray) -> None:
        # Round-off can stop the iterations a few ulps short of 1e-12 px: accept up to 1e-9 px.
        bad = ~(err <= 1e-9)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            u = target[i, 0] * self.fx + self.cx
            v = target[i, 1] * self.fy + self.cy
            raise UndistortionError(
                f"Cannot invert the {self.distortion_model} distortion {self.distortion} at pixel "
                f"({u:.3f}, {v:.3f}) (residual {err[i]:.3g} px after {_MAX_NEWTON_ITERATIONS} "
                "Newton iterations, or a solution past the fold of the polynomial). Check the "
                "coefficients (their model and order), or keep to pixels inside the calibrated "
                "field of view."
            )


def _brown_conrady(xy: np.ndarray, coeffs: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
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


def _kannala_brandt(xy: np.ndarray, coeffs: tuple[float, ...]) -> np.ndarray:
    """Fisheye (equidistant) distortion of normalised ``(N, 2)`` coordinates."""
    k1, k2, k3, k4 = coeffs
    r = np.hypot(xy[:, 0], xy[:, 1])
    theta = np.arctan(r)
    t2 = theta * theta
    theta_d = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
    ratio = np.where(r > 1e-300, theta_d / np.where(r > 1e-300, r, 1.0), 1.0)
    return xy * ratio[:, None]


# ---------------------------------------------------------------------- depth


def depth_to_metres(depth: Any, depth_scale: float | None = None) -> np.ndarray:
    """A depth image as float metres (a new array).

    Args:
        depth: ``(H, W)`` depth image, integer (e.g. ``uint16`` raw units) or float.
        depth_scale: metres per raw unit. ``None`` means 0.001 (millimetres, the RealSense and
            Kinect default) for an integer image and 1.0 (already metres) for a float one.
    """
    arr = np.asarray(depth)
    if depth_scale is None:
        depth_scale = 0.001 if np.issubdtype(arr.dtype, np.integer) else 1.0
    if not (math.isfinite(depth_scale) and depth_scale > 0):
        raise InvalidPixelError(
            f"depth_scale={depth_scale!r} m per unit is not positive; RealSense's is 0.001."
        )
    return arr.astype(float) * float(depth_scale)


def depth_in_window(
    depth: Any,
    pixel: Any,
    *,
    window: int = DEFAULT_DEPTH_WINDOW,
    depth_scale: float | None = None,
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE,
) -> float:
    """The median of the valid depths [m] in a square window centred on ``pixel``, or NaN.

    The window is ``window`` × ``window`` pixels centred on the pixel nearest to ``(u, v)``,
    cut at the image borders. A raw value is valid when it is finite, non-zero and, once scaled,
    inside ``depth_range`` [m] (outside is the camera's blind area). NaN means no valid value;
    :func:`robust_depth` raises instead.
    """
    arr = np.asarray(depth)
    if arr.ndim != 2:
        raise InvalidPixelError(f"A depth image must be (H, W), got shape {arr.shape}.")
    if isinstance(window, bool) or int(window) != window or window < 1 or window % 2 == 0:
        raise InvalidPixelError(f"Depth window={window!r} must be a positive odd number of pixels.")
    lo, hi = float(depth_range[0]), float(depth_range[1])
    if not (0.0 <= lo < hi):
        raise InvalidPixelError(
            f"depth_range={depth_range!r} must be (min, max) [m] with 0 <= min < max."
        )
    uv = np.asarray(pixel, dtype=float).reshape(-1)
    if uv.shape != (2,) or not np.isfinite(uv).all():
        raise InvalidPixelError(f"Expected one pixel (u, v) [px], got {pixel!r}.")
    h, w = arr.shape
    u, v = round(float(uv[0])), round(float(uv[1]))
    if not (0 <= u < w and 0 <= v < h):
        raise InvalidPixelError(
            f"Pixel ({uv[0]:.2f}, {uv[1]:.2f}) is outside the {w}×{h} depth image."
        )
    half = int(window) // 2
    patch = arr[max(v - half, 0) : v + half + 1, max(u - half, 0) : u + half + 1]
    metres = depth_to_metres(patch, depth_scale)
    valid = np.isfinite(metres) & (metres > 0.0) & (metres >= lo) & (metres <= hi)
    if not valid.any():
        return float("nan")
    return float(np.median(metres[valid]))


def robust_depth(
    depth: Any,
    pixel: Any,
    *,
    window: int = DEFAULT_DEPTH_WINDOW,
    depth_scale: float | None = None,
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE,
) -> float:
    """The depth [m] at ``pixel``: the median of the valid values in a window (see
    :func:`depth_in_window`). Raises :class:`~predictor.errors.NoValidDepthError` naming the pixel
    and the window when no value in it is valid."""
    value = depth_in_window(
        depth, pixel, window=window, depth_scale=depth_scale, depth_range=depth_range
    )
    if math.isnan(value):
        uv = np.asarray(pixel, dtype=float).reshape(-1)
        raise NoValidDepthError(
            f"No valid depth in the {window}×{window} window around pixel ({uv[0]:.2f}, "
            f"{uv[1]:.2f}) (valid: non-zero and within {depth_range[0]}–{depth_range[1]} m "
            "after scaling). The point is in the camera's blind area or the depth scale is "
            "wrong; widen the window, check depth_scale, or pick another pixel."
        )
    return value
