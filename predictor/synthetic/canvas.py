"""The canvas: world points [m] of the interaction frame drawn with the fixed oblique projection
on an RGB image, with one mask per named part."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

__all__ = ["CIRCLE", "OBLIQUE", "Canvas", "hull", "jitter", "shade"]

OBLIQUE = 0.35  # oblique projection: +x (away from the robot) recedes up-right by 0.35 per metre


def jitter(rng: np.random.Generator, base: Sequence[int], amount: int = 22) -> tuple[int, ...]:
    """The colour ``base`` with each channel moved by a draw in [-amount, amount]."""
    return tuple(int(np.clip(c + rng.integers(-amount, amount + 1), 0, 255)) for c in base)


def shade(color: Sequence[int], f: float) -> tuple[int, ...]:
    """The colour scaled by ``f`` (darker below 1), clipped to 0..255."""
    return tuple(int(np.clip(c * f, 0, 255)) for c in color)


def hull(pts: np.ndarray) -> np.ndarray:
    """Convex hull (monotone chain) of (n, 2) points, counterclockwise."""
    p = np.unique(pts.round(6), axis=0)
    if len(p) < 3:
        return p
    p = p[np.lexsort((p[:, 1], p[:, 0]))]

    def half(points: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for q in points:
            while len(out) >= 2:
                a, b = out[-2], out[-1]
                if (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) <= 0:
                    out.pop()
                else:
                    break
            out.append(q)
        return out

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


CIRCLE = np.linspace(0, 2 * np.pi, 28, endpoint=False)


class Canvas:
    """World-coordinate drawing on an RGB image plus one mask per named part."""

    def __init__(self, height: int, width: int, span: float) -> None:
        self.h, self.w = height, width
        self.s = height / span  # [px/m]
        self.u0, self.v0 = width / 2, height / 2
        self.img = Image.new("RGB", (width, height))
        self.draw = ImageDraw.Draw(self.img)
        self.masks: dict[str, tuple[Image.Image, ImageDraw.ImageDraw]] = {}
        self.extra: np.ndarray | None = None  # more world points that place() keeps in view

    # projection
    def uv(self, p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(np.asarray(p, dtype=np.float64))
        u = self.u0 + self.s * (-p[:, 1] + OBLIQUE * p[:, 0])
        v = self.v0 + self.s * (-p[:, 2] - OBLIQUE * p[:, 0])
        return np.stack([u, v], axis=1)

    def place(
        self,
        points: np.ndarray,
        rng: np.random.Generator,
        margin: float = 0.05,
        crop: float = 0.2,
    ) -> None:
        """Set (u0, v0) at random: the hand's path (``extra``) stays inside the image (within
        ``margin``), the object's ``points`` may leave it by up to ``crop`` of their extent
        (like a loose bounding-box crop), so that the region is not always near the centre."""
        self.u0 = self.v0 = 0.0
        soft = self.uv(np.asarray(points, dtype=np.float64))
        hard = self.uv(self.extra) if self.extra is not None else None
        fu, fv = rng.random(2)  # drawn whatever the sizes, so the stream does not depend on them
        for axis, n, f in ((0, self.w, fu), (1, self.h, fv)):
            lo, hi = soft[:, axis].min(), soft[:, axis].max()
            ext = hi - lo
            lo_s = n * margin - lo - crop * ext  # offsets keeping the object mostly in view
            hi_s = n * (1 - margin) - hi + crop * ext
            if hard is not None:
                hlo, hhi = hard[:, axis].min(), hard[:, axis].max()
                lo_h, hi_h = n * margin - hlo, n * (1 - margin) - hhi
            else:
                hlo = hhi = lo_h = hi_h = None
            if lo_h is None:
                interval = (lo_s, hi_s) if lo_s <= hi_s else None
                centre = n / 2 - (lo + hi) / 2
            else:
                a, b = max(lo_s, lo_h), min(hi_s, hi_h)
                interval = (a, b) if a <= b else ((lo_h, hi_h) if lo_h <= hi_h else None)
                centre = n / 2 - (hlo + hhi) / 2
            off = centre if interval is None else interval[0] + f * (interval[1] - interval[0])
            if axis == 0:
                self.u0 = off
            else:
                self.v0 = off

    # primitives
    def mask_draw(self, part: str) -> ImageDraw.ImageDraw:
        if part not in self.masks:
            m = Image.new("L", (self.w, self.h), 0)
            self.masks[part] = (m, ImageDraw.Draw(m))
        return self.masks[part][1]

    def poly(self, pts: Any, fill: Any, part: str | None = None, outline: Any = None) -> None:
        q = [tuple(x) for x in self.uv(np.asarray(pts))]
        self.draw.polygon(q, fill=fill, outline=outline)
        if part:
            self.mask_draw(part).polygon(q, fill=255, outline=255)

    def poly2d(self, q: np.ndarray, fill: Any, part: str | None = None) -> None:
        qq = [tuple(x) for x in q]
        self.draw.polygon(qq, fill=fill)
        if part:
            self.mask_draw(part).polygon(qq, fill=255, outline=255)

    def line(
        self, pts: Any, width_m: float, fill: Any, part: str | None = None, mask_only: bool = False
    ) -> None:
        q = [tuple(x) for x in self.uv(np.asarray(pts))]
        wpx = max(1, round(width_m * self.s))
        if not mask_only:
            self.draw.line(q, fill=fill, width=wpx)
        if part:
            self.mask_draw(part).line(q, fill=255, width=wpx)

    def box(
        self,
        x: tuple[float, float],
        y: tuple[float, float],
        z: tuple[float, float],
        color: Sequence[int],
        part: str | None = None,
        outline: Any = None,
    ) -> None:
        """An axis-aligned box: right side, top, then front face (the visible ones)."""
        (x0, x1), (y0, y1), (z0, z1) = x, y, z
        self.poly(
            [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)], shade(color, 0.72), part
        )
        self.poly(
            [(x0, y0, z1), (x0, y1, z1), (x1, y1, z1), (x1, y0, z1)], shade(color, 1.12), part
        )
        self.poly(
            [(x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1)], tuple(color), part, outline
        )

    def hdisc(self, c: Sequence[float], r: float, fill: Any, part: str | None = None) -> None:
        pts = np.stack([c[0] + r * np.cos(CIRCLE), c[1] + r * np.sin(CIRCLE), np.full(28, c[2])], 1)
        self.poly(pts, fill, part)

    def vdisc(self, c: Sequence[float], r: float, fill: Any, part: str | None = None) -> None:
        pts = np.stack([np.full(28, c[0]), c[1] + r * np.cos(CIRCLE), c[2] + r * np.sin(CIRCLE)], 1)
        self.poly(pts, fill, part)

    def cylinder(
        self,
        c: Sequence[float],
        r: float,
        h: float,
        color: Sequence[int],
        part: str | None = None,
        top: Any = None,
        top_part: str | None = None,
        r_top: float | None = None,
    ) -> None:
        """A vertical (truncated-cone) cylinder from ``c`` up by ``h``; top disc shaded."""
        rt = r if r_top is None else r_top
        bottom = np.stack(
            [c[0] + r * np.cos(CIRCLE), c[1] + r * np.sin(CIRCLE), np.full(28, c[2])], 1
        )
        upper = np.stack(
            [c[0] + rt * np.cos(CIRCLE), c[1] + rt * np.sin(CIRCLE), np.full(28, c[2] + h)], 1
        )
        self.poly2d(hull(np.concatenate([self.uv(bottom), self.uv(upper)])), tuple(color), part)
        self.hdisc(
            (c[0], c[1], c[2] + h),
            rt,
            shade(color, 1.15) if top is None else top,
            top_part or part,
        )

    def tube(
        self,
        x0: float,
        x1: float,
        r0: float,
        r1: float,
        y: float,
        z: float,
        color: Any,
        part: str | None = None,
    ) -> None:
        """A horizontal tube along x (radius r0 at x0 to r1 at x1), axis at height z."""
        pts = []
        for x, r in ((x0, r0), ((x0 + x1) / 2, (r0 + r1) / 2), (x1, r1)):
            pts.append(
                np.stack([np.full(28, x), y + r * np.cos(CIRCLE), z + r * np.sin(CIRCLE)], 1)
            )
        self.poly2d(hull(self.uv(np.concatenate(pts))), color, part)

    def part_mask(self, part: str) -> np.ndarray:
        if part not in self.masks:
            return np.zeros((self.h, self.w), dtype=bool)
        return np.asarray(self.masks[part][0]) > 0
