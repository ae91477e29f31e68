"""A synthetic Epic-kitchens-tra-like data set, written in the ``irmt.dataset/1`` format.

Each sample draws one object of a Table I category in a simple kitchen scene, picks one of the
object's Table I motions, and derives from what the picture shows both the ground-truth
interaction region (the part to touch) and the trajectory J (31 × 3 [m], interaction frame,
J[0] = 0). The clip is the same scene with a "hand" blob (and forearm) moving along the image
projection of J from the region; the positive image is the scene without the hand; the negative
image is a scene of an object of another category.

Geometry and camera
-------------------
Objects are built in metres in the interaction frame (x from the robot towards the object, z
up, y = z × x: +y is the image's left) and drawn with a fixed oblique projection: a point
(x, y, z) lands at pixel ``(u0 + s (-y + 0.35 x), v0 + s (-z - 0.35 x))`` with
``s = H / span`` [px/m]; ``span`` (the metres the image height covers) is fixed per category,
so sizes in pixels map to sizes in metres once the category is known. Depth (x) shows as
receding faces drawn up and to the right at 0.35 × their length. The placement (u0, v0) is
random: the hand's whole path stays in view, the object may be cut by the border by up to 20 %
of its extent (a loose crop), so the region is seldom at the centre (center bias scores
AUC-J ≈ 0.72 on a 1000-sample test split, against 0.634 in the paper's Table II).
Trajectories and labels do not depend on the image size (the same seed gives the same
trajectories and labels at any resolution, and the same picture, rescaled, at any resolution
of the same aspect ratio).

What the image shows and what follows from it
---------------------------------------------
=================  =============================  =============================================
object             region (part drawn)            trajectory parameters read from the image
=================  =============================  =============================================
drawer             handle bar (any place on the   pull open: -x by 0.85 × drawer depth (the
                   drawer front)                  cabinet's receding side face); push close:
                                                  +x by how far the drawer stands out
cupboard, fridge,  door handle (near the free     revolute open/close: arc about the hinge
microwave          edge); hinges drawn on the     side (hinge marks: left = +y or right), radius
                   other edge                     = hinge-to-handle distance (door width);
                                                  close starts from the ajar angle drawn
microwave knob,    knob on the panel / front      turn-on / turn-off: quarter circle of the
hob knob           face                           knob's radius, clockwise / counterclockwise
                                                  as seen by the robot; adjust: +x by
                                                  0.01 + 0.6 × knob radius
tap                lever tip / top knob           lift open / press close: lever tip's arc about
                                                  the pivot, lever length and side drawn,
                                                  press starts from the raised angle drawn;
                                                  turn-on / turn / turn-off: quarter circle of
                                                  the knob radius, CW / CW / CCW from above
box                lid tab / front face           lift open / press close: arc of the lid's
                                                  front edge about its back hinge, radius = box
                                                  depth (top face), press starts from the lid
                                                  angle drawn; throw: hop into the bin drawn
container, bottle, lid / cap                      rotate open / close: arc of the cap radius,
jar                                               CCW / CW seen from above
bottle, jar, cup   body / handle                  shake: up-down strokes of 0.25 × height
plate, knife,      near rim / handle              take: -x to the table's front edge (drawn);
spoon                                             put: +x to the mat drawn behind
plate, knife, pan  plate face / handle / pan      wash: strokes along +y of 0.5 × radius (0.4 ×
                   inside                         blade length); dry: strokes along +x
pan, bowl, cup     inside                         mix: 2 clockwise circles of 0.5 × inner radius
bowl               inside                         scoop: -x by 1.1 × radius dipping 0.8 × depth
bottle, pan, bowl  body / handle / rim            empty / pour: lift and carry over the bin /
cup                                               vessel drawn on the left or right
bottle, pan, bowl, body / handle / rim            move / remove: to the mat drawn on the right
plate, carrot                                     (-y) by its distance
lid                knob / near rim                throw: hop into the bin; turn: CW quarter
                                                  circle of the lid radius
kettle             handle (left or right side)    turn: CW quarter circle about the body axis,
                                                  radius = handle's distance from the axis
carrot, sausage    cut mark / near end            cut: 3 strokes along +x, sinking the
                                                  thickness at the mark; peel: +x along 0.8 ×
                                                  the length drawn
=================  =============================  =============================================

A model that ignores the image can at best learn each motion's mean trajectory
(:func:`mean_trajectory_baseline`); hinge sides, lever sides, handle sides and target sides
flip directions, and sizes and distances scale lengths, so the mean is far from most samples.
A small smooth perturbation (``noise`` [m], default 2 mm) is added to every trajectory and is
not visible.

Speed (2-core CPU, measured): 1000 samples of 112 × 112 px with 16-frame clips are drawn and
written in 6-8 s on idle cores (19 s while other jobs shared them); drawing is about 4 ms a
sample, the rest is PNG encoding. 134 MB on disk.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from predictor.dataset import (
    DatasetWriter,
    Sample,
    create_dataset,
    load_samples,
    load_trajectory,
)
from predictor.errors import DatasetError
from predictor.metrics import gaussian_blur, rms_p
from predictor.vocabulary import ACTIONS, MOTIONS, OBJECTS, TABLE_I

__all__ = [
    "GENERATOR_VERSION",
    "SPANS",
    "SyntheticSample",
    "generate_dataset",
    "generate_sample",
    "mean_trajectory_baseline",
    "mean_trajectory_rms",
    "motion_objects",
]

logger = logging.getLogger(__name__)

GENERATOR_VERSION = 1
_K = 0.35  # oblique projection: +x (away from the robot) recedes up-right by 0.35 per metre
_M = 31
_T = np.linspace(0.0, 1.0, _M)
_S = 10 * _T**3 - 15 * _T**4 + 6 * _T**5  # minimum-jerk progress 0 -> 1

SPANS: dict[str, float] = {
    "drawer": 1.0,
    "cupboard": 1.4,
    "fridge": 2.3,
    "microwave": 1.1,
    "tap": 0.45,
    "box": 0.7,
    "container": 0.4,
    "bottle": 0.5,
    "jar": 0.4,
    "plate": 0.6,
    "knife": 0.55,
    "spoon": 0.45,
    "lid": 0.55,
    "hob": 0.8,
    "kettle": 0.5,
    "carrot": 0.4,
    "sausage": 0.3,
    "pan": 1.2,
    "bowl": 0.5,
    "cup": 0.4,
}
"""Metres covered by the image height, per object category."""


def _table_pairs() -> dict[tuple[str, str], str]:
    return {(spec.name, obj): spec.action for spec in TABLE_I for obj in spec.objects}


_PAIRS = _table_pairs()


def motion_objects() -> dict[str, tuple[str, ...]]:
    """The objects each Table I motion is drawn with: ``{motion: (object, ...)}``."""
    return {spec.name: tuple(spec.objects) for spec in TABLE_I}


# --------------------------------------------------------------------------------------------
# trajectory primitives ((31, 3) [m], J[0] = 0)


def _lin(d: Sequence[float]) -> np.ndarray:
    return _S[:, None] * np.asarray(d, dtype=np.float64)[None, :]


def _arc(start_from_centre: Sequence[float], axis: Sequence[float], angle: float) -> np.ndarray:
    """The start point rotated about ``axis`` (through the centre) by ``angle * S``, re-based."""
    v = np.asarray(start_from_centre, dtype=np.float64)
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    th = angle * _S
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    rot = v * c + np.cross(a, v) * s + a * (a @ v) * (1 - c)
    return rot - v


def _strokes(d: Sequence[float], cycles: int) -> np.ndarray:
    """``cycles`` strokes out along ``d`` and back: d (1 - cos(2 pi cycles t)) / 2."""
    return ((1 - np.cos(2 * np.pi * cycles * _T)) / 2)[:, None] * np.asarray(d)[None, :]


def _hop(end: Sequence[float], height: float) -> np.ndarray:
    j = _lin(end)
    j[:, 2] += height * np.sin(np.pi * _S)
    return j


def _smooth_noise(rng: np.random.Generator, sigma: float) -> np.ndarray:
    """A smooth (31, 3) perturbation, random walk filtered by a width-5 moving average."""
    steps = rng.normal(0.0, sigma / math.sqrt(_M), size=(_M + 4, 3))
    walk = np.cumsum(steps, axis=0)
    kernel = np.ones(5) / 5
    sm = np.stack([np.convolve(walk[:, k], kernel, mode="valid") for k in range(3)], axis=1)
    return sm - sm[0]


# --------------------------------------------------------------------------------------------
# drawing


def _jit(rng: np.random.Generator, base: Sequence[int], amount: int = 22) -> tuple[int, ...]:
    return tuple(int(np.clip(c + rng.integers(-amount, amount + 1), 0, 255)) for c in base)


def _shade(color: Sequence[int], f: float) -> tuple[int, ...]:
    return tuple(int(np.clip(c * f, 0, 255)) for c in color)


def _hull(pts: np.ndarray) -> np.ndarray:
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


_CIRCLE = np.linspace(0, 2 * np.pi, 28, endpoint=False)


class _Canvas:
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
        u = self.u0 + self.s * (-p[:, 1] + _K * p[:, 0])
        v = self.v0 + self.s * (-p[:, 2] - _K * p[:, 0])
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
    def _mask(self, part: str) -> ImageDraw.ImageDraw:
        if part not in self.masks:
            m = Image.new("L", (self.w, self.h), 0)
            self.masks[part] = (m, ImageDraw.Draw(m))
        return self.masks[part][1]

    def poly(self, pts: Any, fill: Any, part: str | None = None, outline: Any = None) -> None:
        q = [tuple(x) for x in self.uv(np.asarray(pts))]
        self.draw.polygon(q, fill=fill, outline=outline)
        if part:
            self._mask(part).polygon(q, fill=255, outline=255)

    def poly2d(self, q: np.ndarray, fill: Any, part: str | None = None) -> None:
        qq = [tuple(x) for x in q]
        self.draw.polygon(qq, fill=fill)
        if part:
            self._mask(part).polygon(qq, fill=255, outline=255)

    def line(
        self, pts: Any, width_m: float, fill: Any, part: str | None = None, mask_only: bool = False
    ) -> None:
        q = [tuple(x) for x in self.uv(np.asarray(pts))]
        wpx = max(1, round(width_m * self.s))
        if not mask_only:
            self.draw.line(q, fill=fill, width=wpx)
        if part:
            self._mask(part).line(q, fill=255, width=wpx)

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
            [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)], _shade(color, 0.72), part
        )
        self.poly(
            [(x0, y0, z1), (x0, y1, z1), (x1, y1, z1), (x1, y0, z1)], _shade(color, 1.12), part
        )
        self.poly(
            [(x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1)], tuple(color), part, outline
        )

    def hdisc(self, c: Sequence[float], r: float, fill: Any, part: str | None = None) -> None:
        pts = np.stack(
            [c[0] + r * np.cos(_CIRCLE), c[1] + r * np.sin(_CIRCLE), np.full(28, c[2])], 1
        )
        self.poly(pts, fill, part)

    def vdisc(self, c: Sequence[float], r: float, fill: Any, part: str | None = None) -> None:
        pts = np.stack(
            [np.full(28, c[0]), c[1] + r * np.cos(_CIRCLE), c[2] + r * np.sin(_CIRCLE)], 1
        )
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
            [c[0] + r * np.cos(_CIRCLE), c[1] + r * np.sin(_CIRCLE), np.full(28, c[2])], 1
        )
        upper = np.stack(
            [c[0] + rt * np.cos(_CIRCLE), c[1] + rt * np.sin(_CIRCLE), np.full(28, c[2] + h)], 1
        )
        self.poly2d(_hull(np.concatenate([self.uv(bottom), self.uv(upper)])), tuple(color), part)
        self.hdisc(
            (c[0], c[1], c[2] + h),
            rt,
            _shade(color, 1.15) if top is None else top,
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
                np.stack([np.full(28, x), y + r * np.cos(_CIRCLE), z + r * np.sin(_CIRCLE)], 1)
            )
        self.poly2d(_hull(self.uv(np.concatenate(pts))), color, part)

    def part_mask(self, part: str) -> np.ndarray:
        if part not in self.masks:
            return np.zeros((self.h, self.w), dtype=bool)
        return np.asarray(self.masks[part][0]) > 0


# backgrounds ---------------------------------------------------------------------------------

_WALLS = ((214, 208, 196), (190, 200, 210), (225, 220, 205), (200, 190, 175), (180, 195, 180))
_TABLES = ((165, 130, 95), (200, 200, 195), (120, 110, 100), (185, 160, 120), (150, 160, 165))
_FLOORS = ((140, 120, 100), (110, 110, 115), (170, 150, 120))


def _bg_wall(cv: _Canvas, rng: np.random.Generator) -> None:
    wall = _jit(rng, _WALLS[rng.integers(len(_WALLS))], 12)
    floor = _jit(rng, _FLOORS[rng.integers(len(_FLOORS))], 12)
    cv.draw.rectangle([0, 0, cv.w, cv.h], fill=wall)
    big = 50.0
    cv.poly([(-big, -big, 0), (-big, big, 0), (big, big, 0), (big, -big, 0)], floor)
    # the wall's foot: the floor ends where the wall starts (x = 2 m behind the object)
    cv.poly([(2.0, -big, 0), (2.0, big, 0), (2.0, big, big), (2.0, -big, big)], wall)


def _bg_table(cv: _Canvas, rng: np.random.Generator, x_front: float) -> None:
    """Wall, table top (z = 0 for x >= x_front) and the table's darker front face."""
    wall = _jit(rng, _WALLS[rng.integers(len(_WALLS))], 12)
    table = _jit(rng, _TABLES[rng.integers(len(_TABLES))], 12)
    cv.draw.rectangle([0, 0, cv.w, cv.h], fill=wall)
    big = 50.0
    cv.poly([(x_front, -big, 0), (x_front, big, 0), (big, big, 0), (big, -big, 0)], table)
    cv.poly(
        [(x_front, -big, 0), (x_front, big, 0), (x_front, big, -big), (x_front, -big, -big)],
        _shade(table, 0.62),
    )


def _bin(cv: _Canvas, rng: np.random.Generator, c: Sequence[float], r: float, h: float) -> None:
    cv.cylinder(c, r * 0.85, h, _jit(rng, (70, 72, 78), 15), top=(25, 25, 28), r_top=r)


def _mat(cv: _Canvas, rng: np.random.Generator, c: Sequence[float], half: float) -> None:
    color = _jit(rng, (60, 120, 170), 30)
    x, y = c[0], c[1]
    cv.poly(
        [
            (x - half, y - half, 0.001),
            (x - half, y + half, 0.001),
            (x + half, y + half, 0.001),
            (x + half, y - half, 0.001),
        ],
        color,
    )


def _vessel(cv: _Canvas, rng: np.random.Generator, c: Sequence[float], r: float, h: float) -> None:
    cv.cylinder(c, r, h, _jit(rng, (175, 205, 225), 15), top=(110, 150, 185))


# --------------------------------------------------------------------------------------------
# objects: each builder draws its scene for one motion and returns what follows from it


@dataclass
class _Built:
    part: str
    anchor: np.ndarray  # (3,) [m], where the hand starts (on the part)
    traj: np.ndarray  # (31, 3) [m], J[0] = 0, before noise
    params: dict[str, Any] = field(default_factory=dict)


def _U(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _side(rng: np.random.Generator) -> int:
    return 1 if rng.random() < 0.5 else -1


def _b_drawer(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
    cw, ch, depth = _U(rng, 0.45, 0.7), _U(rng, 0.35, 0.6), _U(rng, 0.28, 0.55)
    m = 0.03
    dh = _U(rng, 0.12, min(0.22, ch - 0.1))
    z0 = _U(rng, 0.04, ch - dh - 0.04)
    hl = cw * _U(rng, 0.15, 0.4)
    hy = _U(rng, -1, 1) * (cw / 2 - m - hl / 2 - 0.01)
    hz = z0 + dh * _U(rng, 0.3, 0.7)
    out = _U(rng, 0.15, 0.85) * depth if motion == "push close" else 0.0
    cab_d = depth + 0.04
    cv.place(
        np.array([(0, -cw / 2, 0), (cab_d, cw / 2, ch), (-out, cw / 2, 0), (cab_d, -cw / 2, ch)]),
        rng,
    )
    _bg_wall(cv, rng)
    wood = _jit(rng, (150, 105, 65), 30)
    front = _jit(rng, wood, 12)
    cv.box((0, cab_d), (-cw / 2, cw / 2), (0, ch), wood)
    y0, y1 = -cw / 2 + m, cw / 2 - m
    if out > 0:
        cv.poly([(0, y0, z0), (0, y1, z0), (0, y1, z0 + dh), (0, y0, z0 + dh)], (30, 24, 20))
        cv.box((-out, 0), (y0, y1), (z0, z0 + dh - 0.02), _shade(front, 0.9))
    cv.poly(
        [(-out, y0, z0), (-out, y1, z0), (-out, y1, z0 + dh), (-out, y0, z0 + dh)],
        front,
        outline=_shade(front, 0.5),
    )
    metal = _jit(rng, (200, 200, 205), 20)
    xh = -out - 0.012
    cv.line([(xh, hy - hl / 2, hz), (xh, hy + hl / 2, hz)], 0.022, metal, "handle")
    anchor = np.array([xh, hy, hz])
    if motion == "pull open":
        traj = _lin((-0.85 * depth, 0, 0))
    else:
        traj = _lin((out, 0, 0))
    return _Built("handle", anchor, traj, {"depth_m": depth, "out_m": out, "width_m": cw})


_DOOR_SPECS = {
    "cupboard": dict(
        w=(0.35, 0.6), h=(0.5, 0.9), d=0.35, color=(150, 105, 65), open=math.radians(95)
    ),
    "fridge": dict(
        w=(0.55, 0.8), h=(1.4, 1.9), d=0.65, color=(228, 228, 226), open=math.radians(90)
    ),
    "microwave": dict(
        w=(0.42, 0.6), h=(0.24, 0.34), d=0.35, color=(60, 60, 64), open=math.radians(90)
    ),
}


def _b_door(obj: str) -> Callable[[_Canvas, np.random.Generator, str], _Built]:
    spec = _DOOR_SPECS[obj]

    def build(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
        w, h = _U(rng, *spec["w"]), _U(rng, *spec["h"])
        depth = spec["d"]
        side = _side(rng)  # hinge side: +1 = left (+y), -1 = right
        panel = _U(rng, 0.09, 0.13) if obj == "microwave" else 0.0
        # door spans y from the hinge edge yh to the free edge yf
        yh = side * w / 2
        yf = -side * (w / 2 - panel)
        wd = abs(yh - yf)
        inset = _U(rng, 0.03, 0.1) if obj != "microwave" else _U(rng, 0.015, 0.04)
        r = wd - inset
        if obj == "fridge":
            hl, hz = _U(rng, 0.25, 0.5), _U(rng, 0.45, 0.7) * h
        elif obj == "cupboard":
            hl, hz = _U(rng, 0.08, 0.18), _U(rng, 0.25, 0.75) * h
        else:
            hl, hz = 0.6 * h, 0.5 * h
        ajar = _U(rng, math.radians(35), math.radians(80)) if motion == "revolute close" else 0.0
        knob_r = _U(rng, 0.014, 0.028)
        knob = (0.0, -side * (w / 2 - panel / 2), _U(rng, 0.35, 0.7) * h)
        pts = [(0, -w / 2, 0), (0, w / 2, h), (depth, -w / 2, h), (depth, w / 2, 0)]
        if ajar:
            pts += [(-wd * math.sin(ajar), yh - side * wd * math.cos(ajar), h * 1.02)]
        cv.place(np.array(pts), rng)
        if obj == "microwave":
            _bg_table(cv, rng, x_front=-_U(rng, 0.05, 0.2))
        else:
            _bg_wall(cv, rng)
        body = _jit(rng, spec["color"], 18)
        cv.box((0, depth), (-w / 2, w / 2), (0, h), body)
        door_c = _jit(rng, body, 10) if obj != "microwave" else _jit(rng, (45, 45, 50), 10)
        metal = (
            _jit(rng, (195, 195, 200), 20) if obj != "fridge" else _jit(rng, (150, 150, 155), 15)
        )

        def on_door(phi: float, dist: float, z: float) -> np.ndarray:
            # a point `dist` from the hinge along the door leaf, leaf opened by phi
            return np.array([-dist * math.sin(phi), yh - side * dist * math.cos(phi), z])

        if ajar:
            cv.poly([(0, yh, 0), (0, yf, 0), (0, yf, h), (0, yh, h)], (28, 26, 24))
        leaf = [
            on_door(ajar, 0, 0),
            on_door(ajar, wd, 0),
            on_door(ajar, wd, h),
            on_door(ajar, 0, h),
        ]
        cv.poly(leaf, door_c, outline=_shade(door_c, 0.6))
        if obj == "microwave":
            win = [
                on_door(ajar, 0.2 * wd, 0.2 * h),
                on_door(ajar, 0.75 * wd, 0.2 * h),
                on_door(ajar, 0.75 * wd, 0.8 * h),
                on_door(ajar, 0.2 * wd, 0.8 * h),
            ]
            cv.poly(win, (20, 22, 25))
            cv.vdisc(knob, knob_r, _jit(rng, (200, 200, 200), 20), "knob")
            cv.line([knob, (knob[0] - 0.001, knob[1], knob[2] + knob_r)], 0.004, (40, 40, 40))
        for zf in (0.12, 0.88):  # hinge marks
            cv.line(
                [on_door(ajar, 0.005, zf * h - 0.03), on_door(ajar, 0.005, zf * h + 0.03)],
                0.018,
                (35, 35, 35),
            )
        hdl = [on_door(ajar, r, hz - hl / 2), on_door(ajar, r, hz + hl / 2)]
        hdl = [
            p + np.array([-0.015 * math.cos(ajar), -side * 0.015 * math.sin(ajar), 0]) for p in hdl
        ]
        cv.line(hdl, 0.028 if obj == "fridge" else 0.022, metal, "handle")
        params = {
            "width_m": w,
            "hinge": "left" if side > 0 else "right",
            "radius_m": r,
            "ajar_rad": ajar,
        }
        if motion in ("turn-on", "turn-off"):
            anchor = np.array(knob)
            ang = math.pi / 2 if motion == "turn-on" else -math.pi / 2
            traj = _arc((0, 0, knob_r), (1, 0, 0), ang)
            params["knob_radius_m"] = knob_r
            return _Built("knob", anchor, traj, params)
        anchor = (hdl[0] + hdl[1]) / 2
        hinge = np.array([0.0, yh, 0.0])
        start = anchor - hinge
        start[2] = 0.0
        if motion == "revolute open":
            traj = _arc(start, (0, 0, 1), -side * spec["open"])
        else:
            traj = _arc(start, (0, 0, 1), side * ajar)
        return _Built("handle", anchor, traj, params)

    return build


def _b_tap(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
    rb, th = _U(rng, 0.018, 0.028), _U(rng, 0.1, 0.17)
    spout = _U(rng, 0.1, 0.16)
    lever_mode = motion in ("lift open", "press close")
    side = _side(rng)
    ell = _U(rng, 0.06, 0.13)
    raised = _U(rng, math.radians(25), math.radians(50)) if motion == "press close" else 0.0
    kr = _U(rng, 0.025, 0.05)
    pivot = np.array([0.0, 0.0, th + 0.012])
    reach = (ell if lever_mode else kr) + 0.01
    cv.place(np.array([(0, -reach, 0), (0, reach, th + 0.05), (-spout, 0, th)]), rng)
    _bg_table(cv, rng, x_front=-_U(rng, 0.2, 0.3))
    sink = _jit(rng, (185, 190, 195), 10)
    cv.poly(
        [(-0.25, -0.2, 0.001), (-0.25, 0.2, 0.001), (-0.06, 0.2, 0.001), (-0.06, -0.2, 0.001)], sink
    )
    chrome = _jit(rng, (205, 208, 212), 15)
    cv.cylinder((0, 0, 0), rb, th, chrome)
    cv.line(
        [(0, 0, 0.85 * th), (-spout, 0, 0.85 * th), (-spout, 0, 0.85 * th - 0.03)],
        0.02,
        _shade(chrome, 0.92),
    )
    if motion == "turn-off":  # the tap is running
        cv.line([(-spout, 0, 0.85 * th - 0.03), (-spout, 0, 0.0)], 0.012, (120, 170, 230))
    params: dict[str, Any] = {}
    if lever_mode:
        tip = pivot + np.array([0, side * ell * math.cos(raised), ell * math.sin(raised)])
        cv.line([pivot, tip], 0.016, _shade(chrome, 0.55))
        cv.line([pivot + 0.55 * (tip - pivot), tip], 0.022, _shade(chrome, 0.55), "lever")
        anchor = pivot + 0.8 * (tip - pivot)
        lever = 0.8 * ell

        def p(alpha: np.ndarray) -> np.ndarray:
            return np.stack(
                [np.zeros_like(alpha), side * lever * np.cos(alpha), lever * np.sin(alpha)], 1
            )

        if motion == "lift open":
            path = p(math.radians(40) * _S)
        else:
            path = p(raised * (1 - _S))
        params = {
            "lever_m": ell,
            "lever_side": "left" if side > 0 else "right",
            "raised_rad": raised,
        }
        return _Built("lever", anchor, path - path[0], params)
    cv.cylinder((0, 0, th), kr * 0.35, 0.012, _shade(chrome, 0.9))
    cv.hdisc(
        (0, 0, th + 0.014), kr, _jit(rng, (190, 40, 40) if side > 0 else (40, 80, 190), 20), "knob"
    )
    for a in (0.0, 2.1, 4.2):
        cv.line(
            [(0, 0, th + 0.016), (kr * math.cos(a), kr * math.sin(a), th + 0.016)],
            0.006,
            (235, 235, 235),
        )
    anchor = np.array([-kr, 0.0, th + 0.014])
    ang = {"turn-on": -math.pi / 2, "turn": -math.pi / 2, "turn-off": math.pi / 2}[motion]
    return _Built("knob", anchor, _arc((-kr, 0, 0), (0, 0, 1), ang), {"knob_radius_m": kr})


def _b_box(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
    w, d, h = _U(rng, 0.18, 0.36), _U(rng, 0.14, 0.32), _U(rng, 0.08, 0.2)
    opened = _U(rng, math.radians(50), math.radians(110)) if motion == "press close" else 0.0
    gap = _U(rng, 0.05, 0.2)
    pts = [(0, -w / 2, 0), (d, w / 2, h), (0, w / 2, h + d * math.sin(opened))]
    bin_c = None
    if motion == "throw":
        bin_c = (d + _U(rng, 0.15, 0.35), _U(rng, -0.2, 0.2), 0.0)
        bin_r, bin_h = _U(rng, 0.07, 0.1), _U(rng, 0.12, 0.2)
        pts += [(bin_c[0], bin_c[1] - bin_r, 0), (bin_c[0], bin_c[1] + bin_r, bin_h)]
    cv.place(np.array(pts), rng)
    _bg_table(cv, rng, -gap)
    card = _jit(rng, (190, 150, 100), 20)
    if bin_c is not None:
        _bin(cv, rng, bin_c, bin_r, bin_h)
    cv.box((0, d), (-w / 2, w / 2), (0, h), card)

    def edge(theta: float) -> np.ndarray:  # front edge of the lid, hinged at the back top edge
        return np.array([d - d * math.cos(theta), 0.0, h + d * math.sin(theta)])

    if opened:
        cv.poly([(0, -w / 2, h), (0, w / 2, h), (d, w / 2, h), (d, -w / 2, h)], (60, 45, 30))
        e = edge(opened)
        cv.poly(
            [(d, -w / 2, h), (d, w / 2, h), (e[0], w / 2, e[2]), (e[0], -w / 2, e[2])],
            _shade(card, 1.08),
            outline=_shade(card, 0.6),
        )
    else:
        cv.line([(-0.001, -w / 2, h - 0.02), (-0.001, w / 2, h - 0.02)], 0.004, _shade(card, 0.6))
    e = edge(opened)
    tab = [
        (e[0] - 0.003, -0.03, e[2] - 0.022),
        (e[0] - 0.003, 0.03, e[2] - 0.022),
        (e[0] - 0.003, 0.03, e[2]),
        (e[0] - 0.003, -0.03, e[2]),
    ]
    params: dict[str, Any] = {"depth_m": d, "height_m": h, "lid_rad": opened}
    if motion == "throw":
        cv.poly(
            [(-0.001, -w / 2, 0), (-0.001, w / 2, 0), (-0.001, w / 2, h), (-0.001, -w / 2, h)],
            card,
            "body",
        )
        anchor = np.array([0.0, 0.0, h / 2])
        end = np.array([bin_c[0], bin_c[1], bin_h + 0.05]) - anchor
        params["bin_m"] = list(bin_c)
        return _Built("body", anchor, _hop(end, 0.3 * float(np.hypot(end[0], end[1]))), params)
    cv.poly(tab, _shade(card, 0.8), "tab")
    anchor = e + np.array([0.0, 0.0, -0.011])

    def path(theta: np.ndarray) -> np.ndarray:
        return np.stack([d - d * np.cos(theta), np.zeros_like(theta), h + d * np.sin(theta)], 1)

    th = math.radians(80) * _S if motion == "lift open" else opened * (1 - _S)
    p = path(th)
    return _Built("tab", anchor, p - p[0], params)


def _b_capped(obj: str) -> Callable[[_Canvas, np.random.Generator, str], _Built]:
    """container, bottle, jar: a cylinder with a screw cap (and, for bottles, a neck)."""

    def build(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
        if obj == "container":
            r, h = _U(rng, 0.06, 0.11), _U(rng, 0.05, 0.1)
            rc, ch, neck = r + 0.004, _U(rng, 0.015, 0.03), 0.0
            color = _jit(rng, (235, 235, 230), 15)
            cap_c = _jit(rng, (60, 140, 200), 40)
        elif obj == "jar":
            r, h = _U(rng, 0.04, 0.07), _U(rng, 0.07, 0.14)
            rc, ch, neck = r + 0.003, _U(rng, 0.02, 0.03), 0.0
            color = _jit(rng, (200, 140, 60), 40)
            cap_c = _jit(rng, (190, 190, 60), 40)
        else:  # bottle
            r, h = _U(rng, 0.028, 0.05), _U(rng, 0.13, 0.24)
            rn = _U(rng, 0.011, 0.017)
            rc, ch, neck = rn + 0.003, _U(rng, 0.015, 0.025), _U(rng, 0.03, 0.05)
            color = _jit(rng, (70, 150, 90), 50)
            cap_c = _jit(rng, (200, 50, 50), 40)
        shoulder = 0.03 if obj == "bottle" else 0.0
        total = h + shoulder + neck + ch
        gap = _U(rng, 0.05, 0.25)
        pts = [(0, -r, 0), (0, r, total)]
        target = None
        if motion in ("throw", "empty", "pour", "move"):
            if motion == "throw":
                target = (_U(rng, 0.2, 0.4), _U(rng, -0.15, 0.15), 0.0)
            elif motion == "move":
                target = (_U(rng, -0.05, 0.05), -_U(rng, 0.15, 0.3), 0.0)
            else:
                sd = _side(rng)
                target = (_U(rng, 0.0, 0.1), sd * (0.6 * total + _U(rng, 0.06, 0.2)), 0.0)
            pts += [(target[0], target[1] - 0.1, 0), (target[0], target[1] + 0.1, 0.15)]
        cv.place(np.array(pts), rng)
        _bg_table(cv, rng, -r - gap)
        tr, th_ = 0.0, 0.0
        if motion in ("throw", "empty"):
            tr, th_ = _U(rng, 0.07, 0.1), _U(rng, 0.12, 0.18)
            _bin(cv, rng, target, tr, th_)
        elif motion == "pour":
            tr, th_ = _U(rng, 0.03, 0.045), _U(rng, 0.07, 0.11)
            _vessel(cv, rng, target, tr, th_)
        elif motion == "move":
            _mat(cv, rng, target, 0.07)
        cv.cylinder((0, 0, 0), r, h, color, top=_shade(color, 1.1))
        # the grasped body band (drawn on the mask only, over the body silhouette)
        band_lo, band_hi = 0.35 * h, 0.85 * h
        band = np.concatenate(
            [
                cv.uv(
                    np.stack([r * np.cos(_CIRCLE), r * np.sin(_CIRCLE), np.full(28, band_lo)], 1)
                ),
                cv.uv(
                    np.stack([r * np.cos(_CIRCLE), r * np.sin(_CIRCLE), np.full(28, band_hi)], 1)
                ),
            ]
        )
        cv._mask("body").polygon([tuple(x) for x in _hull(band)], fill=255)
        z = h
        if obj == "bottle":
            cv.cylinder((0, 0, z), r, shoulder, color, r_top=rc - 0.003)
            z += shoulder
            cv.cylinder((0, 0, z), rc - 0.003, neck, _shade(color, 0.95))
            z += neck
        else:  # label band
            cv.cylinder(
                (0, 0, 0.3 * h),
                r * 1.001,
                0.35 * h,
                _jit(rng, (240, 230, 200), 15),
                top=_shade(color, 1.1),
            )
        cv.cylinder((0, 0, z), rc, ch, cap_c, part="cap", top_part="cap")
        params: dict[str, Any] = {"radius_m": r, "height_m": total, "cap_radius_m": rc}
        if motion in ("rotate open", "rotate close"):
            anchor = np.array([-rc, 0.0, z + ch / 2])
            sign = 1.0 if motion == "rotate open" else -1.0
            traj = _arc((-rc, 0, 0), (0, 0, 1), sign * math.pi / 2)
            traj[:, 2] += sign * (0.006 if sign > 0 else 0.004) * _S
            return _Built("cap", anchor, traj, params)
        anchor = np.array([-r, 0.0, 0.6 * h])
        if motion == "shake":
            return _Built("body", anchor, _strokes((0, 0, 0.25 * total), 3), params)
        params["target_m"] = list(target)
        if motion == "throw":
            end = np.array([target[0], target[1], th_ + 0.06]) - anchor
            return _Built("body", anchor, _hop(end, 0.3 * float(np.hypot(end[0], end[1]))), params)
        if motion == "move":
            end = np.array([target[0], target[1], 0.0])
            return _Built("body", anchor, _hop(end, 0.05), params)
        # empty / pour: carry the body beside the target, the top over it, and lift
        sd = 1.0 if target[1] > 0 else -1.0
        end = np.array([target[0], target[1] - sd * 0.6 * total, th_ + 0.05 + 0.3 * total]) - anchor
        end[2] = max(end[2], 0.05)
        return _Built("body", anchor, _hop(end, 0.04), params)

    return build


def _b_flat(obj: str) -> Callable[[_Canvas, np.random.Generator, str], _Built]:
    """plate, knife, spoon, lid: flat things on the table."""

    def build(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
        side = _side(rng)
        if obj in ("plate", "lid"):
            r = _U(rng, 0.09, 0.14) if obj == "plate" else _U(rng, 0.08, 0.13)
            ext_y, ext_x = r, r
        elif obj == "knife":
            bl, hl = _U(rng, 0.1, 0.2), _U(rng, 0.08, 0.11)
            ext_y, ext_x = bl + hl, 0.02
        else:  # spoon
            hl, br = _U(rng, 0.08, 0.14), _U(rng, 0.018, 0.028)
            ext_y, ext_x = hl + 2 * br, br
        gap = _U(rng, 0.03, 0.08) if motion == "put" else _U(rng, 0.05, 0.3)
        x_front = -ext_x - gap
        pts = [(-ext_x, -ext_y, 0), (ext_x, ext_y, 0.05), (x_front, 0, 0)]
        target = None
        if motion == "put":
            target = (_U(rng, 0.15, 0.35) + ext_x, _U(rng, -0.08, 0.08), 0.0)
        elif motion == "remove":
            target = (_U(rng, -0.04, 0.04), -(ext_y + _U(rng, 0.08, 0.25)), 0.0)
        elif motion == "throw":
            target = (ext_x + _U(rng, 0.12, 0.3), _U(rng, -0.15, 0.15), 0.0)
        if target is not None:
            pts += [
                (target[0] - 0.08, target[1] - 0.08, 0),
                (target[0] + 0.08, target[1] + 0.08, 0.2),
            ]
        cv.place(np.array(pts), rng)
        _bg_table(cv, rng, x_front)
        bin_h = 0.0
        if motion == "throw":
            bin_h = _U(rng, 0.12, 0.18)
            _bin(cv, rng, target, _U(rng, 0.07, 0.1), bin_h)
        elif target is not None:
            _mat(cv, rng, target, 0.08)
        params: dict[str, Any] = {"gap_m": gap}
        if obj in ("plate", "lid"):
            params["radius_m"] = r
            zt = 0.012 if obj == "plate" else 0.02
            col = (
                _jit(rng, (238, 238, 232), 12) if obj == "plate" else _jit(rng, (150, 150, 158), 20)
            )
            cv.cylinder((0, 0, 0), r, zt, _shade(col, 0.8), top=col)
            sector = np.linspace(math.pi - 0.9, math.pi + 0.9, 12)
            rim = np.concatenate(
                [
                    np.stack([r * np.cos(sector), r * np.sin(sector), np.full(12, zt)], 1),
                    np.stack(
                        [
                            0.72 * r * np.cos(sector[::-1]),
                            0.72 * r * np.sin(sector[::-1]),
                            np.full(12, zt),
                        ],
                        1,
                    ),
                ]
            )
            if obj == "plate":
                cv.hdisc((0, 0, zt + 0.001), 0.68 * r, _shade(col, 0.94), "face")
                cv.poly(rim, col, "rim")
            else:
                cv.hdisc((0, 0, zt + 0.004), 0.8 * r, _shade(col, 1.1))
                cv.cylinder(
                    (0, 0, zt + 0.004), 0.018, 0.02, (40, 40, 40), part="knob", top_part="knob"
                )
                cv.poly(rim, col, "rim")
            grip = np.array([-0.86 * r, 0.0, zt])
            if obj == "lid" and motion == "throw":
                anchor = np.array([0.0, 0.0, zt + 0.024])
                end = np.array([target[0], target[1], bin_h + 0.06]) - anchor
                params["target_m"] = list(target)
                return _Built(
                    "knob", anchor, _hop(end, 0.3 * float(np.hypot(end[0], end[1]))), params
                )
            if obj == "lid":  # turn
                return _Built("rim", grip, _arc((-0.86 * r, 0, 0), (0, 0, 1), -math.pi / 2), params)
            if motion in ("wash", "dry"):
                anchor = np.array([0.0, 0.0, zt])
                d = (0, 0.5 * r, 0) if motion == "wash" else (0.5 * r, 0, 0)
                return _Built("face", anchor, _strokes(d, 2), params)
            part, anchor = "rim", grip
        else:
            steel, handle_c = _jit(rng, (200, 202, 208), 15), _jit(rng, (50, 35, 25), 20)
            if obj == "knife":
                # handle on `side` (+y = left), blade towards the other side
                blade = [
                    (-0.012, 0, 0.004),
                    (0.012, 0, 0.004),
                    (0.004, -side * bl, 0.004),
                    (-0.012, -side * bl * 0.9, 0.004),
                ]
                cv.poly(blade, steel)
                cv.line([(0, 0, 0.01), (0, side * hl, 0.01)], 0.022, handle_c, "handle")
                params["blade_m"] = bl
            else:
                cv.line([(0, 0, 0.006), (0, side * hl, 0.006)], 0.01, steel, "handle")
                c = (0, -side * br, 0.006)
                pts_b = np.stack(
                    [
                        c[0] + br * 0.75 * np.cos(_CIRCLE),
                        c[1] + br * np.sin(_CIRCLE),
                        np.full(28, 0.006),
                    ],
                    1,
                )
                cv.poly(pts_b, _shade(steel, 0.9))
            params["handle_side"] = "left" if side > 0 else "right"
            part, anchor = "handle", np.array([0.0, side * hl * 0.6, 0.01])
            if motion == "wash":
                return _Built(part, anchor, _strokes((0, -side * 0.4 * bl, 0), 2), params)
            if motion == "dry":
                return _Built(part, anchor, _strokes((0.04 + 0.2 * bl, 0, 0), 2), params)
        if motion == "take":
            end = (x_front - 0.04 - anchor[0], 0.0, 0.0)
            return _Built(part, anchor, _hop(end, 0.05), params)
        params["target_m"] = list(target)
        end = (target[0], target[1], 0.0)
        return _Built(part, anchor, _hop(end, 0.06), params)

    return build


def _b_hob(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
    w, dpt = _U(rng, 0.45, 0.65), _U(rng, 0.4, 0.5)
    kr = _U(rng, 0.018, 0.035)
    ky, kz = _U(rng, -0.4, 0.4) * w, -_U(rng, 0.04, 0.08)
    cv.place(np.array([(0, -w / 2, -0.14), (dpt, w / 2, 0.0)]), rng)
    wall = _jit(rng, _WALLS[rng.integers(len(_WALLS))], 12)
    cv.draw.rectangle([0, 0, cv.w, cv.h], fill=wall)
    counter = _jit(rng, _TABLES[rng.integers(len(_TABLES))], 12)
    cv.box((0, 2.0), (-3, 3), (-1.0, -0.001), counter)
    glass = _jit(rng, (30, 30, 34), 8)
    cv.poly([(0.02, -w / 2, 0), (0.02, w / 2, 0), (dpt, w / 2, 0), (dpt, -w / 2, 0)], glass)
    n_burn = int(rng.integers(2, 5))
    for i in range(n_burn):
        bx = dpt * (0.3 if i % 2 == 0 else 0.7)
        by = w * (-0.25 if i < 2 else 0.25) * (1 if i % 2 == 0 else -1)
        hot = motion == "turn-off" and i == 0
        cv.hdisc((bx, by, 0.001), 0.07, (200, 60, 30) if hot else (60, 60, 66))
    panel = _shade(counter, 0.8)
    cv.poly([(0, -w / 2, -0.12), (0, w / 2, -0.12), (0, w / 2, 0), (0, -w / 2, 0)], panel)
    knob_c = (-0.012, ky, kz)
    cv.vdisc(knob_c, kr, _jit(rng, (210, 210, 210), 25), "knob")
    cv.line([knob_c, (knob_c[0] - 0.001, ky, kz + kr)], 0.005, (30, 30, 30))
    params = {"knob_radius_m": kr}
    anchor = np.array(knob_c)
    if motion == "adjust":
        return _Built("knob", anchor, _lin((0.01 + 0.6 * kr, 0, 0)), params)
    ang = math.pi / 2 if motion == "turn-on" else -math.pi / 2
    return _Built("knob", anchor, _arc((0, 0, kr), (1, 0, 0), ang), params)


def _b_kettle(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
    r, h = _U(rng, 0.065, 0.095), _U(rng, 0.14, 0.22)
    side = _side(rng)
    dh = _U(rng, 0.03, 0.05)
    cv.place(np.array([(0, -r - dh - 0.05, 0), (0, r + dh + 0.05, h + 0.03)]), rng)
    _bg_table(cv, rng, -r - _U(rng, 0.05, 0.25))
    col = _jit(rng, (180, 180, 190), 50)
    cv.poly(
        [
            (0, -side * r * 0.8, 0.55 * h),
            (0, -side * (r + 0.05), 0.85 * h),
            (0, -side * (r + 0.04), 0.9 * h),
            (0, -side * r * 0.8, 0.75 * h),
        ],
        _shade(col, 0.9),
    )
    cv.cylinder((0, 0, 0), r, h, col, r_top=0.8 * r)
    cv.cylinder((0, 0, h), 0.012, 0.015, (30, 30, 30))
    hc = _shade(col, 0.6)
    y_out = side * (r + dh)
    cv.line(
        [
            (0, side * 0.85 * r, 0.85 * h),
            (0, y_out, 0.75 * h),
            (0, y_out, 0.3 * h),
            (0, side * r, 0.22 * h),
        ],
        0.018,
        hc,
    )
    cv.line([(0, y_out, 0.72 * h), (0, y_out, 0.33 * h)], 0.022, hc, "handle")
    anchor = np.array([0.0, y_out, 0.52 * h])
    params = {"radius_m": r, "handle_side": "left" if side > 0 else "right", "handle_m": r + dh}
    return _Built("handle", anchor, _arc((0, y_out, 0), (0, 0, 1), -math.pi / 2), params)


def _b_stick(obj: str) -> Callable[[_Canvas, np.random.Generator, str], _Built]:
    """carrot, sausage: lying on the table, pointing away (along +x)."""

    def build(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
        if obj == "carrot":
            length, r0 = _U(rng, 0.12, 0.22), _U(rng, 0.012, 0.022)
            r1, col = 0.2 * r0, _jit(rng, (235, 120, 30), 20)
        else:
            length, r0 = _U(rng, 0.08, 0.16), _U(rng, 0.01, 0.018)
            r1, col = r0, _jit(rng, (175, 95, 80), 20)
        cut_at = _U(rng, 0.3, 0.7) * length
        target = None
        pts = [(0, -0.04, 0), (length, 0.04, 0.04)]
        if motion == "remove":
            target = (_U(rng, 0.0, 0.1), -_U(rng, 0.12, 0.25), 0.0)
            pts += [
                (target[0] - 0.07, target[1] - 0.07, 0),
                (target[0] + 0.07, target[1] + 0.07, 0),
            ]
        cv.place(np.array(pts), rng)
        _bg_table(cv, rng, -_U(rng, 0.05, 0.2))
        board = _jit(rng, (215, 185, 140), 15)
        cv.poly(
            [
                (-0.03, -0.09, 0.001),
                (-0.03, 0.09, 0.001),
                (length + 0.03, 0.09, 0.001),
                (length + 0.03, -0.09, 0.001),
            ],
            board,
        )
        if target is not None:
            _mat(cv, rng, target, 0.07)
        cv.tube(0, length, r0, r1, 0.0, r0, col)
        if obj == "carrot":
            for dy in (-0.01, 0.0, 0.01):
                cv.line([(0, 0, r0), (-0.04, dy, r0 + 0.01)], 0.005, (60, 150, 50))

        def radius(x: float) -> float:
            return r0 + (r1 - r0) * x / length

        params: dict[str, Any] = {"length_m": length, "radius_m": r0}
        if motion == "cut":
            rc = radius(cut_at)
            cv.line([(cut_at, 0.0, r0 + rc), (cut_at + 0.001, 0.0, r0 - rc)], 0.006, (70, 30, 10))
            cv.line(
                [(cut_at, 0.0, r0 + rc), (cut_at, 0.0, r0 - rc)], 0.016, None, "cut", mask_only=True
            )
            anchor = np.array([cut_at, 0.0, r0 + rc])
            traj = _strokes((0.03, 0, 0), 3)
            traj[:, 2] -= 2 * rc * _S
            params["cut_at_m"] = cut_at
            return _Built("cut", anchor, traj, params)
        if motion == "peel":
            cv.tube(0, 0.25 * length, r0, radius(0.25 * length), 0.0, r0, col, "near")
            anchor = np.array([0.1 * length, 0.0, r0 + radius(0.1 * length)])
            xs = 0.8 * length * _S
            z = np.array([radius(0.1 * length + x) for x in xs]) - radius(0.1 * length)
            return _Built("near", anchor, np.stack([xs, np.zeros(_M), z], 1), params)
        cv.tube(
            0.3 * length,
            0.7 * length,
            radius(0.3 * length),
            radius(0.7 * length),
            0.0,
            r0,
            col,
            "body",
        )
        anchor = np.array([0.5 * length, 0.0, r0 + radius(0.5 * length)])
        params["target_m"] = list(target)
        end = (target[0] - 0.5 * length + 0.5 * length, target[1], 0.0)
        return _Built("body", anchor, _hop(end, 0.05), params)

    return build


def _b_vessel(obj: str) -> Callable[[_Canvas, np.random.Generator, str], _Built]:
    """pan, bowl, cup: open containers."""

    def build(cv: _Canvas, rng: np.random.Generator, motion: str) -> _Built:
        side = _side(rng)
        if obj == "pan":
            r, h = _U(rng, 0.1, 0.16), 0.045
            hl = _U(rng, 0.12, 0.2)
            ext = r + hl
            col, inner = _jit(rng, (55, 55, 60), 12), _jit(rng, (95, 95, 100), 12)
        elif obj == "bowl":
            r, h = _U(rng, 0.06, 0.12), _U(rng, 0.04, 0.09)
            ext, hl = r, 0.0
            col = _jit(
                rng, (rng.integers(80, 240), rng.integers(80, 240), rng.integers(80, 240)), 0
            )
            inner = _shade(col, 0.8)
        else:  # cup
            r, h = _U(rng, 0.03, 0.045), _U(rng, 0.07, 0.11)
            hl = _U(rng, 0.02, 0.03)
            ext = r + hl
            col, inner = _jit(rng, (230, 225, 215), 20), _jit(rng, (90, 55, 30), 15)
        target = None
        pts = [(0, -ext, 0), (0, ext, h), (r, 0, h), (-r, 0, 0)]
        if motion in ("move", "remove"):
            right = ext if side < 0 else r  # how far the object reaches to the right (-y)
            target = (_U(rng, -0.04, 0.06), -(right + 0.09 + _U(rng, 0.0, 0.12)), 0.0)
        elif motion in ("empty", "pour"):
            sd = -side if obj in ("pan", "cup") else _side(rng)  # pour away from the handle
            far = (0.06, 0.14) if obj == "cup" else (0.12, 0.25)
            target = (_U(rng, 0.0, 0.1), sd * (r + _U(rng, *far)), 0.0)
        if target is not None:
            pts += [(target[0] - 0.1, target[1] - 0.1, 0), (target[0] + 0.1, target[1] + 0.1, 0.15)]
        cv.place(np.array(pts), rng)
        gap = _U(rng, 0.05, 0.25)
        _bg_table(cv, rng, -r - gap)
        tgt_h = 0.0
        if motion == "empty":
            tgt_h = _U(rng, 0.12, 0.18)
            _bin(cv, rng, target, _U(rng, 0.07, 0.1), tgt_h)
        elif motion == "pour":
            tgt_h = _U(rng, 0.06, 0.1)
            _vessel(cv, rng, target, _U(rng, 0.035, 0.05), tgt_h)
        elif target is not None:
            _mat(cv, rng, target, 0.08)
        params: dict[str, Any] = {"radius_m": r, "height_m": h}
        handle_anchor = None
        if obj == "pan":
            cv.cylinder((0, 0, 0), r, h, col, top=_shade(col, 1.3))
            cv.hdisc((0, 0, h + 0.001), 0.88 * r, inner, "inside")
            cv.line([(0, side * r, 0.8 * h), (0, side * (r + hl), 1.05 * h)], 0.028, (30, 30, 30))
            cv.line(
                [(0, side * (r + 0.4 * hl), 0.9 * h), (0, side * (r + hl), 1.05 * h)],
                0.03,
                (30, 30, 30),
                "handle",
            )
            handle_anchor = np.array([0.0, side * (r + 0.7 * hl), h])
            inner_r = 0.88 * r
        elif obj == "bowl":
            cv.cylinder((0, 0, 0), 0.55 * r, h, col, r_top=r, top=_shade(col, 1.15))
            cv.hdisc((0, 0, h + 0.001), 0.9 * r, inner, "inside")
            sector = np.linspace(math.pi - 0.9, math.pi + 0.9, 12)
            rim = np.concatenate(
                [
                    np.stack([r * np.cos(sector), r * np.sin(sector), np.full(12, h)], 1),
                    np.stack(
                        [
                            0.8 * r * np.cos(sector[::-1]),
                            0.8 * r * np.sin(sector[::-1]),
                            np.full(12, h),
                        ],
                        1,
                    ),
                ]
            )
            cv.line(
                np.stack([r * np.cos(sector), r * np.sin(sector), np.full(12, h)], 1),
                0.008,
                _shade(col, 1.2),
                "rim",
            )
            cv.poly(rim, None, "rim")
            handle_anchor = np.array([-r, 0.0, h])
            inner_r = 0.9 * r
        else:
            cv.cylinder((0, 0, 0), r, h, col, top=_shade(col, 1.1))
            cv.hdisc((0, 0, h + 0.001), 0.85 * r, inner, "inside")
            y_out = side * (r + hl)
            cv.line(
                [
                    (0, side * r, 0.8 * h),
                    (0, y_out, 0.7 * h),
                    (0, y_out, 0.35 * h),
                    (0, side * r, 0.25 * h),
                ],
                0.012,
                _shade(col, 0.85),
            )
            cv.line(
                [(0, y_out, 0.68 * h), (0, y_out, 0.37 * h)], 0.016, _shade(col, 0.85), "handle"
            )
            handle_anchor = np.array([0.0, y_out, 0.52 * h])
            inner_r = 0.85 * r
        params["handle_side"] = "left" if side > 0 else "right"
        centre = np.array([0.0, 0.0, h])
        if motion == "mix":
            rho = 0.5 * inner_r
            anchor = centre + np.array([-rho, 0.0, 0.0])
            return _Built("inside", anchor, _arc((-rho, 0, 0), (0, 0, 1), -4 * math.pi), params)
        if motion in ("wash", "dry"):
            d = (0, 0.45 * inner_r, 0) if motion == "wash" else (0.45 * inner_r, 0, 0)
            return _Built("inside", centre, _strokes(d, 2), params)
        if motion == "scoop":
            anchor = centre + np.array([0.5 * r, 0.0, 0.0])
            x = -1.1 * r * _S
            z = -0.8 * h * np.sin(np.pi * _S) + 0.02 * _S
            return _Built("inside", anchor, np.stack([x, np.zeros(_M), z], 1), params)
        part = "rim" if obj == "bowl" else "handle"
        anchor = handle_anchor
        if motion == "adjust":
            return _Built(part, anchor, _lin((0.02 + 0.4 * r, 0, 0)), params)
        if motion == "shake":
            return _Built(part, anchor, _strokes((0, 0, 0.25 * h + 0.02), 3), params)
        params["target_m"] = list(target)
        if motion in ("move", "remove"):
            return _Built(part, anchor, _hop((target[0], target[1], 0.0), 0.05), params)
        # empty / pour: bring the vessel's rim over the target, the hand stays off to the side
        over = np.array([target[0], target[1], tgt_h + 0.06])
        end = over + (anchor - centre) * np.array([1.0, 1.0, 0.0]) - anchor + np.array([0, 0, h])
        end[2] = max(end[2], 0.05)
        return _Built(part, anchor, _hop(end, 0.04), params)

    return build


_BUILDERS: dict[str, Callable[[_Canvas, np.random.Generator, str], _Built]] = {
    "drawer": _b_drawer,
    "cupboard": _b_door("cupboard"),
    "fridge": _b_door("fridge"),
    "microwave": _b_door("microwave"),
    "tap": _b_tap,
    "box": _b_box,
    "container": _b_capped("container"),
    "bottle": _b_capped("bottle"),
    "jar": _b_capped("jar"),
    "plate": _b_flat("plate"),
    "knife": _b_flat("knife"),
    "spoon": _b_flat("spoon"),
    "lid": _b_flat("lid"),
    "hob": _b_hob,
    "kettle": _b_kettle,
    "carrot": _b_stick("carrot"),
    "sausage": _b_stick("sausage"),
    "pan": _b_vessel("pan"),
    "bowl": _b_vessel("bowl"),
    "cup": _b_vessel("cup"),
}


# --------------------------------------------------------------------------------------------
# samples


@dataclass(frozen=True)
class SyntheticSample:
    """One generated sample, in memory.

    Attributes:
        action, object, motion: Table I names.
        trajectory: (31, 3) [m], interaction frame, J[0] = 0.
        clip: (T, H, W, 3) uint8, the scene with the hand moving along J.
        positive: (H, W, 3) uint8, the scene without the hand.
        negative: (H, W, 3) uint8, a scene of ``negative_object``.
        negative_object: Another category than ``object``.
        heatmap: (H, W) float32 in [0, 1], the region part's mask blurred (peak 1).
        fixations: (K, 2) int64 (row, col) pixels of the part.
        region_pixel: (row, col) [px] where the hand starts (projection of the start point).
        params: What was drawn (sizes [m], sides, angles [rad], targets [m]).
    """

    action: str
    object: str
    motion: str
    trajectory: np.ndarray
    clip: np.ndarray
    positive: np.ndarray
    negative: np.ndarray
    negative_object: str
    heatmap: np.ndarray
    fixations: np.ndarray
    region_pixel: tuple[float, float]
    params: dict[str, Any]


def _render(
    obj: str, motion: str, rng: np.random.Generator, hw: tuple[int, int], with_path: bool
) -> tuple[_Canvas, _Built]:
    """Draw ``obj`` for ``motion``. With ``with_path`` the scene is drawn twice from the same
    generator state: once to learn the hand's path, then placed so that the path stays in view
    (the draws, hence the geometry and the trajectory, are identical)."""
    builder = _BUILDERS[obj]
    extra = None
    if with_path:
        state = rng.bit_generator.state
        dry = _Canvas(hw[0], hw[1], SPANS[obj])
        built = builder(dry, rng, motion)
        extra = built.anchor[None, :] + built.traj
        rng.bit_generator.state = state
    cv = _Canvas(hw[0], hw[1], SPANS[obj])
    cv.extra = extra
    return cv, builder(cv, rng, motion)


def _hand_frames(
    scene: Image.Image,
    cv: _Canvas,
    span: float,
    built: _Built,
    traj: np.ndarray,
    frames: int,
    skin: tuple[int, ...],
) -> np.ndarray:
    pts = built.anchor[None, :] + traj
    uv = cv.uv(pts)
    base_r = 0.055 * cv.h
    out = np.empty((frames, cv.h, cv.w, 3), dtype=np.uint8)
    idx = np.linspace(0, _M - 1, frames).round().astype(int)
    dark = _shade(skin, 0.7)
    for t, i in enumerate(idx):
        im = scene.copy()
        d = ImageDraw.Draw(im)
        u, v = uv[i]
        scale = float(np.clip(1.0 - 0.8 * traj[i, 0] / span, 0.6, 1.6))
        r = base_r * scale
        arm_w = max(1, round(1.1 * r))
        d.line([(u + 0.4 * r, v + 0.6 * r), (u + 1.4 * r, cv.h + 2 * r)], fill=dark, width=arm_w)
        d.ellipse([u - r, v - 0.85 * r, u + r, v + 0.85 * r], fill=skin, outline=dark)
        out[t] = np.asarray(im)
    return out


def generate_sample(
    rng: np.random.Generator,
    *,
    motion: str | None = None,
    obj: str | None = None,
    image_size: tuple[int, int] = (112, 112),
    frames: int = 16,
    noise: float = 0.002,
    fixations: int = 12,
    motions: Sequence[str] | None = None,
) -> SyntheticSample:
    """Draw one sample with ``rng``.

    Args:
        rng: The only source of randomness.
        motion: Table I motion; ``None`` draws one uniformly from ``motions`` (default: all 26).
        obj: Object category, one of Table I's objects for that motion; ``None`` draws one.
        image_size: (height, width) [px].
        frames: T, frames of the clip.
        noise: Scale [m] of the smooth, invisible perturbation added to J.
        fixations: Number K of region pixels sampled as fixations (fewer if the part is
            smaller).
    """
    pairs = motion_objects()
    pool = list(MOTIONS if motions is None else motions)
    for m in pool:
        if m not in pairs:
            raise DatasetError(f"motion {m!r} is not a Table I motion; choose from {list(MOTIONS)}")
    if motion is None:
        motion = pool[int(rng.integers(len(pool)))]
    elif motion not in pairs:
        raise DatasetError(
            f"motion {motion!r} is not a Table I motion; choose from {list(MOTIONS)}"
        )
    if obj is None:
        obj = pairs[motion][int(rng.integers(len(pairs[motion])))]
    elif obj not in pairs[motion]:
        raise DatasetError(
            f"object {obj!r} is not listed for motion {motion!r} in Table I; use one of "
            f"{list(pairs[motion])}"
        )
    h, w = (int(v) for v in image_size)
    if h < 8 or w < 8 or frames < 1:
        raise DatasetError(
            f"image_size must be at least (8, 8) and frames >= 1, got {image_size}, {frames}"
        )
    action = _PAIRS[(motion, obj)]
    cv, built = _render(obj, motion, rng, (h, w), with_path=True)
    traj = built.traj + _smooth_noise(rng, noise)
    traj = traj - traj[0]
    scene = cv.img
    positive = np.asarray(scene).copy()
    mask = cv.part_mask(built.part)
    start_uv = cv.uv(built.anchor)[0]
    if not mask.any():  # a part too small for this resolution: mark its pixel
        rr = int(np.clip(round(start_uv[1]), 0, h - 1))
        cc = int(np.clip(round(start_uv[0]), 0, w - 1))
        mask[rr, cc] = True
    heat = gaussian_blur(mask.astype(np.float64), 0.02 * min(h, w))
    heat = (heat / heat.max()).astype(np.float32)
    rows, cols = np.nonzero(mask)
    k = min(fixations, rows.size)
    # a child generator, so that the draws after this do not depend on the part's pixel count
    pick = np.random.default_rng(rng.integers(2**63)).choice(rows.size, size=k, replace=False)
    fix = np.stack([rows[pick], cols[pick]], 1).astype(np.int64)
    skin = _jit(rng, (224, 172, 140), 25)
    clip = _hand_frames(scene, cv, SPANS[obj], built, traj, frames, skin)
    others = [o for o in OBJECTS if o != obj]
    neg_obj = others[int(rng.integers(len(others)))]
    neg_motions = [m for m, objs in pairs.items() if neg_obj in objs]
    neg_motion = neg_motions[int(rng.integers(len(neg_motions)))]
    ncv, _ = _render(neg_obj, neg_motion, rng, (h, w), with_path=False)
    negative = np.asarray(ncv.img).copy()
    params = {k2: v for k2, v in built.params.items()}
    params.update({"part": built.part, "anchor_m": [round(float(v), 6) for v in built.anchor]})
    return SyntheticSample(
        action=action,
        object=obj,
        motion=motion,
        trajectory=traj,
        clip=clip,
        positive=positive,
        negative=negative,
        negative_object=neg_obj,
        heatmap=heat,
        fixations=fix,
        region_pixel=(float(start_uv[1]), float(start_uv[0])),
        params=params,
    )


MAX_NOISE = 1.0
"""[m] The largest trajectory perturbation scale of :func:`generate_dataset`."""
MAX_IMAGE_SIDE = 4096
"""[px] The longest image side of :func:`generate_dataset` (a sample is drawn in memory)."""
MAX_CLIP_BYTES = 1 << 30
"""The largest clip (frames × H × W × 3 bytes) of :func:`generate_dataset`."""


def generate_dataset(
    folder: str | os.PathLike[str],
    n_samples: int,
    *,
    seed: int,
    image_size: tuple[int, int] = (112, 112),
    frames: int = 16,
    motions: Sequence[str] | None = None,
    test_fraction: float = 0.2,
    noise: float = 0.002,
    name: str = "synthetic",
) -> int:
    """Write a synthetic data set of ``n_samples`` to ``folder`` (created; must not hold one).

    Sample i is drawn with ``numpy.random.default_rng([seed, i])``, so a data set of n samples
    is the first n samples of any larger one with the same seed; its split is "test" with
    probability ``test_fraction`` (else "train"), drawn from the same generator. The vocabulary
    of ``dataset.json`` is Table I's (all actions, objects and motions, whatever ``motions``
    restricts), so that models trained on different subsets share label indices.

    Args:
        folder: Output folder.
        n_samples: Number of samples.
        seed: Seed of the whole data set.
        image_size: (height, width) [px] of images and frames.
        frames: T, frames per clip.
        motions: Restrict to these Table I motions (default: all 26, drawn uniformly).
        test_fraction: Probability of a sample being in the test split.
        noise: Scale [m] of the invisible trajectory perturbation.
        name: Recorded in ``dataset.json``.

    Returns:
        The number of samples written.
    """
    if n_samples < 0:
        raise DatasetError(f"n_samples must be >= 0, got {n_samples}")
    if not 0.0 <= test_fraction <= 1.0:
        raise DatasetError(f"test_fraction must be in [0, 1], got {test_fraction}")
    if not 0.0 <= noise <= MAX_NOISE:  # NaN too; checked before the folder is created
        raise DatasetError(
            f"noise must be a trajectory perturbation scale within 0..{MAX_NOISE:g} m, got {noise}"
        )
    h, w = (int(v) for v in image_size)
    if not (0 < h <= MAX_IMAGE_SIDE and 0 < w <= MAX_IMAGE_SIDE):
        raise DatasetError(
            f"image_size must be HxW with sides of 1..{MAX_IMAGE_SIDE} px, got {h}x{w}"
            " (the network reads 64..448 px)"
        )
    if not isinstance(frames, int) or frames < 1 or frames * h * w * 3 > MAX_CLIP_BYTES:
        raise DatasetError(
            f"frames must be a positive integer whose clip ({frames} x {h}x{w} RGB) fits in"
            f" {MAX_CLIP_BYTES >> 20} MiB, got {frames}"
        )
    if motions is not None:
        bad = [m for m in motions if m not in MOTIONS]
        if bad:
            raise DatasetError(
                f"motions {bad} are not Table I motions; choose from {list(MOTIONS)}"
            )
    create_dataset(
        folder,
        image_size=tuple(image_size),  # type: ignore[arg-type]
        frames=frames,
        actions=ACTIONS,
        objects=OBJECTS,
        motions=MOTIONS,
        name=name,
        description="procedural kitchen objects (predictor.synthetic); see its module docstring",
        meta={
            "generator": "predictor.synthetic",
            "version": GENERATOR_VERSION,
            "seed": int(seed),
            "motions": list(motions) if motions is not None else None,
            "test_fraction": test_fraction,
            "noise_m": noise,
        },
    )
    with DatasetWriter(folder, commit_every=500) as writer:
        for i in range(n_samples):
            rng = np.random.default_rng([int(seed), i])
            split = "test" if rng.random() < test_fraction else "train"
            s = generate_sample(
                rng, image_size=image_size, frames=frames, noise=noise, motions=motions
            )
            meta = dict(s.params)
            meta["region_pixel"] = [round(v, 2) for v in s.region_pixel]
            writer.add(
                Sample(
                    id=f"syn{i:06d}",
                    split=split,
                    action=s.action,
                    object=s.object,
                    motion=s.motion,
                    negative_object=s.negative_object,
                    source="synthetic",
                    meta=meta,
                ),
                trajectory=s.trajectory,
                clip=s.clip,
                positive=s.positive,
                negative=s.negative,
                heatmap=s.heatmap,
                fixations=s.fixations,
            )
    logger.info("wrote %d synthetic samples to %s", n_samples, folder)
    return n_samples


# --------------------------------------------------------------------------------------------
# the per-motion mean trajectory baseline


def mean_trajectory_baseline(
    folder: str | os.PathLike[str], split: str = "train"
) -> dict[str, np.ndarray]:
    """The mean trajectory of each motion over a split: ``{motion: (31, 3) [m]}``.

    This is what a model that ignores the image can do at best (in squared error): a
    prediction from the motion label alone. Samples without a trajectory are skipped.
    """
    sums: dict[str, np.ndarray] = {}
    counts: dict[str, int] = {}
    for s in load_samples(folder, split):
        if s.trajectory is None:
            continue
        j = load_trajectory(folder, s)
        sums[s.motion] = sums.get(s.motion, 0.0) + j
        counts[s.motion] = counts.get(s.motion, 0) + 1
    if not sums:
        raise DatasetError(f"{folder}: split {split!r} holds no trajectory")
    return {m: sums[m] / counts[m] for m in sums}


def mean_trajectory_rms(
    folder: str | os.PathLike[str], train_split: str = "train", test_split: str = "test"
) -> dict[str, float]:
    """RMS_p [m] (eq. 9) of the per-motion mean baseline on ``test_split``, per motion, plus
    ``"average"`` over all scored samples. Motions absent from ``train_split`` are skipped."""
    means = mean_trajectory_baseline(folder, train_split)
    per: dict[str, list[float]] = {}
    for s in load_samples(folder, test_split):
        if s.trajectory is None or s.motion not in means:
            continue
        per.setdefault(s.motion, []).append(
            float(rms_p(means[s.motion], load_trajectory(folder, s)))
        )
    if not per:
        raise DatasetError(f"{folder}: no test trajectory with a motion seen in {train_split!r}")
    out = {m: float(np.mean(v)) for m, v in per.items()}
    out["average"] = float(np.mean([x for v in per.values() for x in v]))
    return out
