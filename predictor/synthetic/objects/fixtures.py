"""Kitchen fixtures: drawer, hinged doors (cupboard, fridge, microwave), tap, hob."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from predictor.synthetic.canvas import Canvas, jitter, shade
from predictor.synthetic.objects.built import Builder, Built, random_side, uniform
from predictor.synthetic.scenery import (
    TABLES,
    WALLS,
    table_background,
    wall_background,
)
from predictor.synthetic.trajectories import PROGRESS, arc, linear


def build_drawer(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
    cw, ch, depth = uniform(rng, 0.45, 0.7), uniform(rng, 0.35, 0.6), uniform(rng, 0.28, 0.55)
    m = 0.03
    dh = uniform(rng, 0.12, min(0.22, ch - 0.1))
    z0 = uniform(rng, 0.04, ch - dh - 0.04)
    hl = cw * uniform(rng, 0.15, 0.4)
    hy = uniform(rng, -1, 1) * (cw / 2 - m - hl / 2 - 0.01)
    hz = z0 + dh * uniform(rng, 0.3, 0.7)
    out = uniform(rng, 0.15, 0.85) * depth if motion == "push close" else 0.0
    cab_d = depth + 0.04
    cv.place(
        np.array([(0, -cw / 2, 0), (cab_d, cw / 2, ch), (-out, cw / 2, 0), (cab_d, -cw / 2, ch)]),
        rng,
    )
    wall_background(cv, rng)
    wood = jitter(rng, (150, 105, 65), 30)
    front = jitter(rng, wood, 12)
    cv.box((0, cab_d), (-cw / 2, cw / 2), (0, ch), wood)
    y0, y1 = -cw / 2 + m, cw / 2 - m
    if out > 0:
        cv.poly([(0, y0, z0), (0, y1, z0), (0, y1, z0 + dh), (0, y0, z0 + dh)], (30, 24, 20))
        cv.box((-out, 0), (y0, y1), (z0, z0 + dh - 0.02), shade(front, 0.9))
    cv.poly(
        [(-out, y0, z0), (-out, y1, z0), (-out, y1, z0 + dh), (-out, y0, z0 + dh)],
        front,
        outline=shade(front, 0.5),
    )
    metal = jitter(rng, (200, 200, 205), 20)
    xh = -out - 0.012
    cv.line([(xh, hy - hl / 2, hz), (xh, hy + hl / 2, hz)], 0.022, metal, "handle")
    anchor = np.array([xh, hy, hz])
    if motion == "pull open":
        traj = linear((-0.85 * depth, 0, 0))
    else:
        traj = linear((out, 0, 0))
    return Built("handle", anchor, traj, {"depth_m": depth, "out_m": out, "width_m": cw})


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


@dataclass(frozen=True)
class _Leaf:
    """A door leaf from the hinge edge ``yh`` to the free edge ``yf`` [m] (y of the closed
    door), hinged on ``side`` (+1 = left, +y), ``width`` [m] wide, opened by ``ajar`` [rad]."""

    yh: float
    yf: float
    side: int
    width: float
    ajar: float

    def at(self, dist: float, z: float) -> np.ndarray:
        """The point ``dist`` [m] from the hinge along the leaf, at height ``z`` [m]."""
        phi = self.ajar
        return np.array([-dist * math.sin(phi), self.yh - self.side * dist * math.cos(phi), z])


def _door_handle(rng: np.random.Generator, obj: str, h: float) -> tuple[float, float]:
    """Handle length and height [m] on a door ``h`` [m] tall."""
    if obj == "fridge":
        return uniform(rng, 0.25, 0.5), uniform(rng, 0.45, 0.7) * h
    if obj == "cupboard":
        return uniform(rng, 0.08, 0.18), uniform(rng, 0.25, 0.75) * h
    return 0.6 * h, 0.5 * h


def _draw_leaf(
    cv: Canvas,
    rng: np.random.Generator,
    obj: str,
    leaf: _Leaf,
    h: float,
    door_c: tuple[int, ...],
    knob: tuple[float, float, float],
    knob_r: float,
) -> None:
    """The opening behind an ajar door, the leaf, a microwave's window and knob, hinge marks."""
    yh, yf, wd = leaf.yh, leaf.yf, leaf.width
    if leaf.ajar:
        cv.poly([(0, yh, 0), (0, yf, 0), (0, yf, h), (0, yh, h)], (28, 26, 24))
    corners = [leaf.at(0, 0), leaf.at(wd, 0), leaf.at(wd, h), leaf.at(0, h)]
    cv.poly(corners, door_c, outline=shade(door_c, 0.6))
    if obj == "microwave":
        win = [
            leaf.at(0.2 * wd, 0.2 * h),
            leaf.at(0.75 * wd, 0.2 * h),
            leaf.at(0.75 * wd, 0.8 * h),
            leaf.at(0.2 * wd, 0.8 * h),
        ]
        cv.poly(win, (20, 22, 25))
        cv.vdisc(knob, knob_r, jitter(rng, (200, 200, 200), 20), "knob")
        cv.line([knob, (knob[0] - 0.001, knob[1], knob[2] + knob_r)], 0.004, (40, 40, 40))
    for zf in (0.12, 0.88):  # hinge marks
        cv.line(
            [leaf.at(0.005, zf * h - 0.03), leaf.at(0.005, zf * h + 0.03)],
            0.018,
            (35, 35, 35),
        )


def _door_motion(
    motion: str,
    open_angle: float,
    leaf: _Leaf,
    knob: tuple[float, float, float],
    knob_r: float,
    hdl: list[np.ndarray],
    params: dict[str, Any],
) -> Built:
    """A microwave knob's turn, or the handle's arc about the hinge (open or close)."""
    if motion in ("turn-on", "turn-off"):
        anchor = np.array(knob)
        ang = math.pi / 2 if motion == "turn-on" else -math.pi / 2
        traj = arc((0, 0, knob_r), (1, 0, 0), ang)
        params["knob_radius_m"] = knob_r
        return Built("knob", anchor, traj, params)
    anchor = (hdl[0] + hdl[1]) / 2
    hinge = np.array([0.0, leaf.yh, 0.0])
    start = anchor - hinge
    start[2] = 0.0
    if motion == "revolute open":
        traj = arc(start, (0, 0, 1), -leaf.side * open_angle)
    else:
        traj = arc(start, (0, 0, 1), leaf.side * leaf.ajar)
    return Built("handle", anchor, traj, params)


def door_builder(obj: str) -> Builder:
    """cupboard, fridge, microwave: a body with a hinged door (a microwave: and a knob)."""
    spec = _DOOR_SPECS[obj]

    def build(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
        w, h = uniform(rng, *spec["w"]), uniform(rng, *spec["h"])
        depth = spec["d"]
        side = random_side(rng)  # hinge side: +1 = left (+y), -1 = right
        panel = uniform(rng, 0.09, 0.13) if obj == "microwave" else 0.0
        # door spans y from the hinge edge yh to the free edge yf
        yh = side * w / 2
        yf = -side * (w / 2 - panel)
        wd = abs(yh - yf)
        inset = uniform(rng, 0.03, 0.1) if obj != "microwave" else uniform(rng, 0.015, 0.04)
        r = wd - inset
        hl, hz = _door_handle(rng, obj, h)
        ajar = (
            uniform(rng, math.radians(35), math.radians(80)) if motion == "revolute close" else 0.0
        )
        leaf = _Leaf(yh, yf, side, wd, ajar)
        knob_r = uniform(rng, 0.014, 0.028)
        knob = (0.0, -side * (w / 2 - panel / 2), uniform(rng, 0.35, 0.7) * h)
        pts = [(0, -w / 2, 0), (0, w / 2, h), (depth, -w / 2, h), (depth, w / 2, 0)]
        if ajar:
            pts += [(-wd * math.sin(ajar), yh - side * wd * math.cos(ajar), h * 1.02)]
        cv.place(np.array(pts), rng)
        if obj == "microwave":
            table_background(cv, rng, x_front=-uniform(rng, 0.05, 0.2))
        else:
            wall_background(cv, rng)
        body = jitter(rng, spec["color"], 18)
        cv.box((0, depth), (-w / 2, w / 2), (0, h), body)
        door_c = jitter(rng, body, 10) if obj != "microwave" else jitter(rng, (45, 45, 50), 10)
        metal = (
            jitter(rng, (195, 195, 200), 20)
            if obj != "fridge"
            else jitter(rng, (150, 150, 155), 15)
        )
        _draw_leaf(cv, rng, obj, leaf, h, door_c, knob, knob_r)
        hdl = [leaf.at(r, hz - hl / 2), leaf.at(r, hz + hl / 2)]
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
        return _door_motion(motion, spec["open"], leaf, knob, knob_r, hdl, params)

    return build


def build_tap(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
    rb, th = uniform(rng, 0.018, 0.028), uniform(rng, 0.1, 0.17)
    spout = uniform(rng, 0.1, 0.16)
    lever_mode = motion in ("lift open", "press close")
    side = random_side(rng)
    ell = uniform(rng, 0.06, 0.13)
    raised = uniform(rng, math.radians(25), math.radians(50)) if motion == "press close" else 0.0
    kr = uniform(rng, 0.025, 0.05)
    pivot = np.array([0.0, 0.0, th + 0.012])
    reach = (ell if lever_mode else kr) + 0.01
    cv.place(np.array([(0, -reach, 0), (0, reach, th + 0.05), (-spout, 0, th)]), rng)
    table_background(cv, rng, x_front=-uniform(rng, 0.2, 0.3))
    sink = jitter(rng, (185, 190, 195), 10)
    cv.poly(
        [(-0.25, -0.2, 0.001), (-0.25, 0.2, 0.001), (-0.06, 0.2, 0.001), (-0.06, -0.2, 0.001)], sink
    )
    chrome = jitter(rng, (205, 208, 212), 15)
    cv.cylinder((0, 0, 0), rb, th, chrome)
    cv.line(
        [(0, 0, 0.85 * th), (-spout, 0, 0.85 * th), (-spout, 0, 0.85 * th - 0.03)],
        0.02,
        shade(chrome, 0.92),
    )
    if motion == "turn-off":  # the tap is running
        cv.line([(-spout, 0, 0.85 * th - 0.03), (-spout, 0, 0.0)], 0.012, (120, 170, 230))
    params: dict[str, Any] = {}
    if lever_mode:
        tip = pivot + np.array([0, side * ell * math.cos(raised), ell * math.sin(raised)])
        cv.line([pivot, tip], 0.016, shade(chrome, 0.55))
        cv.line([pivot + 0.55 * (tip - pivot), tip], 0.022, shade(chrome, 0.55), "lever")
        anchor = pivot + 0.8 * (tip - pivot)
        lever = 0.8 * ell

        def p(alpha: np.ndarray) -> np.ndarray:
            return np.stack(
                [np.zeros_like(alpha), side * lever * np.cos(alpha), lever * np.sin(alpha)], 1
            )

        if motion == "lift open":
            path = p(math.radians(40) * PROGRESS)
        else:
            path = p(raised * (1 - PROGRESS))
        params = {
            "lever_m": ell,
            "lever_side": "left" if side > 0 else "right",
            "raised_rad": raised,
        }
        return Built("lever", anchor, path - path[0], params)
    cv.cylinder((0, 0, th), kr * 0.35, 0.012, shade(chrome, 0.9))
    cv.hdisc(
        (0, 0, th + 0.014),
        kr,
        jitter(rng, (190, 40, 40) if side > 0 else (40, 80, 190), 20),
        "knob",
    )
    for a in (0.0, 2.1, 4.2):
        cv.line(
            [(0, 0, th + 0.016), (kr * math.cos(a), kr * math.sin(a), th + 0.016)],
            0.006,
            (235, 235, 235),
        )
    anchor = np.array([-kr, 0.0, th + 0.014])
    ang = {"turn-on": -math.pi / 2, "turn": -math.pi / 2, "turn-off": math.pi / 2}[motion]
    return Built("knob", anchor, arc((-kr, 0, 0), (0, 0, 1), ang), {"knob_radius_m": kr})


def build_hob(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
    w, dpt = uniform(rng, 0.45, 0.65), uniform(rng, 0.4, 0.5)
    kr = uniform(rng, 0.018, 0.035)
    ky, kz = uniform(rng, -0.4, 0.4) * w, -uniform(rng, 0.04, 0.08)
    cv.place(np.array([(0, -w / 2, -0.14), (dpt, w / 2, 0.0)]), rng)
    wall = jitter(rng, WALLS[rng.integers(len(WALLS))], 12)
    cv.draw.rectangle([0, 0, cv.w, cv.h], fill=wall)
    counter = jitter(rng, TABLES[rng.integers(len(TABLES))], 12)
    cv.box((0, 2.0), (-3, 3), (-1.0, -0.001), counter)
    glass = jitter(rng, (30, 30, 34), 8)
    cv.poly([(0.02, -w / 2, 0), (0.02, w / 2, 0), (dpt, w / 2, 0), (dpt, -w / 2, 0)], glass)
    n_burn = int(rng.integers(2, 5))
    for i in range(n_burn):
        bx = dpt * (0.3 if i % 2 == 0 else 0.7)
        by = w * (-0.25 if i < 2 else 0.25) * (1 if i % 2 == 0 else -1)
        hot = motion == "turn-off" and i == 0
        cv.hdisc((bx, by, 0.001), 0.07, (200, 60, 30) if hot else (60, 60, 66))
    panel = shade(counter, 0.8)
    cv.poly([(0, -w / 2, -0.12), (0, w / 2, -0.12), (0, w / 2, 0), (0, -w / 2, 0)], panel)
    knob_c = (-0.012, ky, kz)
    cv.vdisc(knob_c, kr, jitter(rng, (210, 210, 210), 25), "knob")
    cv.line([knob_c, (knob_c[0] - 0.001, ky, kz + kr)], 0.005, (30, 30, 30))
    params = {"knob_radius_m": kr}
    anchor = np.array(knob_c)
    if motion == "adjust":
        return Built("knob", anchor, linear((0.01 + 0.6 * kr, 0, 0)), params)
    ang = math.pi / 2 if motion == "turn-on" else -math.pi / 2
    return Built("knob", anchor, arc((0, 0, kr), (1, 0, 0), ang), params)
