"""Kitchen fixtures: drawer, hinged doors (cupboard, fridge, microwave), tap, hob."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from predictor.synthetic.canvas import Canvas, jitter, shade
from predictor.synthetic.objects.built import Built, random_side, uniform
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


def door_builder(obj: str) -> Callable[[Canvas, np.random.Generator, str], Built]:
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
        if obj == "fridge":
            hl, hz = uniform(rng, 0.25, 0.5), uniform(rng, 0.45, 0.7) * h
        elif obj == "cupboard":
            hl, hz = uniform(rng, 0.08, 0.18), uniform(rng, 0.25, 0.75) * h
        else:
            hl, hz = 0.6 * h, 0.5 * h
        ajar = (
            uniform(rng, math.radians(35), math.radians(80)) if motion == "revolute close" else 0.0
        )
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
        cv.poly(leaf, door_c, outline=shade(door_c, 0.6))
        if obj == "microwave":
            win = [
                on_door(ajar, 0.2 * wd, 0.2 * h),
                on_door(ajar, 0.75 * wd, 0.2 * h),
                on_door(ajar, 0.75 * wd, 0.8 * h),
                on_door(ajar, 0.2 * wd, 0.8 * h),
            ]
            cv.poly(win, (20, 22, 25))
            cv.vdisc(knob, knob_r, jitter(rng, (200, 200, 200), 20), "knob")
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
            traj = arc((0, 0, knob_r), (1, 0, 0), ang)
            params["knob_radius_m"] = knob_r
            return Built("knob", anchor, traj, params)
        anchor = (hdl[0] + hdl[1]) / 2
        hinge = np.array([0.0, yh, 0.0])
        start = anchor - hinge
        start[2] = 0.0
        if motion == "revolute open":
            traj = arc(start, (0, 0, 1), -side * spec["open"])
        else:
            traj = arc(start, (0, 0, 1), side * ajar)
        return Built("handle", anchor, traj, params)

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
