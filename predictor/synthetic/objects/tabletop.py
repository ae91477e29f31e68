"""Things lying on the table: flat ones (plate, knife, spoon, lid) and sticks (carrot, sausage)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from predictor.synthetic.canvas import CIRCLE, Canvas, jitter, shade
from predictor.synthetic.objects.built import Builder, Built, random_side, uniform
from predictor.synthetic.scenery import (
    draw_bin,
    draw_mat,
    table_background,
)
from predictor.synthetic.trajectories import POINTS, PROGRESS, arc, hop, strokes


def _flat_size(rng: np.random.Generator, obj: str) -> tuple[dict[str, float], float, float]:
    """The drawn sizes [m] (``r``; ``bl``, ``hl``; or ``hl``, ``br``) and the half extents
    along y and x [m]."""
    if obj in ("plate", "lid"):
        r = uniform(rng, 0.09, 0.14) if obj == "plate" else uniform(rng, 0.08, 0.13)
        return {"r": r}, r, r
    if obj == "knife":
        bl, hl = uniform(rng, 0.1, 0.2), uniform(rng, 0.08, 0.11)
        return {"bl": bl, "hl": hl}, bl + hl, 0.02
    hl, br = uniform(rng, 0.08, 0.14), uniform(rng, 0.018, 0.028)  # spoon
    return {"hl": hl, "br": br}, hl + 2 * br, br


def _flat_target(
    rng: np.random.Generator, motion: str, ext_x: float, ext_y: float
) -> tuple[float, float, float] | None:
    """Where a put / remove / throw goes [m]; ``None`` for the other motions."""
    if motion == "put":
        return (uniform(rng, 0.15, 0.35) + ext_x, uniform(rng, -0.08, 0.08), 0.0)
    if motion == "remove":
        return (uniform(rng, -0.04, 0.04), -(ext_y + uniform(rng, 0.08, 0.25)), 0.0)
    if motion == "throw":
        return (ext_x + uniform(rng, 0.12, 0.3), uniform(rng, -0.15, 0.15), 0.0)
    return None


def _draw_round(cv: Canvas, rng: np.random.Generator, obj: str, r: float) -> float:
    """A plate (face, rim) or a lid (knob, rim) of radius ``r``; its top height [m]."""
    zt = 0.012 if obj == "plate" else 0.02
    col = jitter(rng, (238, 238, 232), 12) if obj == "plate" else jitter(rng, (150, 150, 158), 20)
    cv.cylinder((0, 0, 0), r, zt, shade(col, 0.8), top=col)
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
        cv.hdisc((0, 0, zt + 0.001), 0.68 * r, shade(col, 0.94), "face")
        cv.poly(rim, col, "rim")
    else:
        cv.hdisc((0, 0, zt + 0.004), 0.8 * r, shade(col, 1.1))
        cv.cylinder((0, 0, zt + 0.004), 0.018, 0.02, (40, 40, 40), part="knob", top_part="knob")
        cv.poly(rim, col, "rim")
    return zt


def _round_motion(
    obj: str, motion: str, r: float, zt: float, target: Any, bin_h: float, params: dict[str, Any]
) -> Built | None:
    """A lid's throw or turn, a plate's wash or dry; ``None`` when the rim is carried."""
    grip = np.array([-0.86 * r, 0.0, zt])
    if obj == "lid" and motion == "throw":
        anchor = np.array([0.0, 0.0, zt + 0.024])
        end = np.array([target[0], target[1], bin_h + 0.06]) - anchor
        params["target_m"] = list(target)
        return Built("knob", anchor, hop(end, 0.3 * float(np.hypot(end[0], end[1]))), params)
    if obj == "lid":  # turn
        return Built("rim", grip, arc((-0.86 * r, 0, 0), (0, 0, 1), -math.pi / 2), params)
    if motion in ("wash", "dry"):
        anchor = np.array([0.0, 0.0, zt])
        d = (0, 0.5 * r, 0) if motion == "wash" else (0.5 * r, 0, 0)
        return Built("face", anchor, strokes(d, 2), params)
    return None


def _draw_long(
    cv: Canvas,
    rng: np.random.Generator,
    obj: str,
    side: int,
    size: dict[str, float],
    params: dict[str, Any],
) -> None:
    """A knife (blade, handle) or a spoon (handle, bowl), the handle on ``side``."""
    hl = size["hl"]
    steel, handle_c = jitter(rng, (200, 202, 208), 15), jitter(rng, (50, 35, 25), 20)
    if obj == "knife":
        bl = size["bl"]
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
        br = size["br"]
        cv.line([(0, 0, 0.006), (0, side * hl, 0.006)], 0.01, steel, "handle")
        c = (0, -side * br, 0.006)
        pts_b = np.stack(
            [
                c[0] + br * 0.75 * np.cos(CIRCLE),
                c[1] + br * np.sin(CIRCLE),
                np.full(28, 0.006),
            ],
            1,
        )
        cv.poly(pts_b, shade(steel, 0.9))
    params["handle_side"] = "left" if side > 0 else "right"


def flat_builder(obj: str) -> Builder:
    """plate, knife, spoon, lid: flat things on the table."""

    def build(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
        side = random_side(rng)
        size, ext_y, ext_x = _flat_size(rng, obj)
        gap = uniform(rng, 0.03, 0.08) if motion == "put" else uniform(rng, 0.05, 0.3)
        x_front = -ext_x - gap
        pts = [(-ext_x, -ext_y, 0), (ext_x, ext_y, 0.05), (x_front, 0, 0)]
        target = _flat_target(rng, motion, ext_x, ext_y)
        if target is not None:
            pts += [
                (target[0] - 0.08, target[1] - 0.08, 0),
                (target[0] + 0.08, target[1] + 0.08, 0.2),
            ]
        cv.place(np.array(pts), rng)
        table_background(cv, rng, x_front)
        bin_h = 0.0
        if motion == "throw":
            bin_h = uniform(rng, 0.12, 0.18)
            draw_bin(cv, rng, target, uniform(rng, 0.07, 0.1), bin_h)
        elif target is not None:
            draw_mat(cv, rng, target, 0.08)
        params: dict[str, Any] = {"gap_m": gap}
        if obj in ("plate", "lid"):
            r = size["r"]
            params["radius_m"] = r
            zt = _draw_round(cv, rng, obj, r)
            done = _round_motion(obj, motion, r, zt, target, bin_h, params)
            if done is not None:
                return done
            part, anchor = "rim", np.array([-0.86 * r, 0.0, zt])
        else:
            _draw_long(cv, rng, obj, side, size, params)
            part, anchor = "handle", np.array([0.0, side * size["hl"] * 0.6, 0.01])
            if motion == "wash":
                return Built(part, anchor, strokes((0, -side * 0.4 * size["bl"], 0), 2), params)
            if motion == "dry":
                return Built(part, anchor, strokes((0.04 + 0.2 * size["bl"], 0, 0), 2), params)
        if motion == "take":
            end = (x_front - 0.04 - anchor[0], 0.0, 0.0)
            return Built(part, anchor, hop(end, 0.05), params)
        params["target_m"] = list(target)
        end = (target[0], target[1], 0.0)
        return Built(part, anchor, hop(end, 0.06), params)

    return build


def stick_builder(obj: str) -> Builder:
    """carrot, sausage: lying on the table, pointing away (along +x)."""

    def build(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
        if obj == "carrot":
            length, r0 = uniform(rng, 0.12, 0.22), uniform(rng, 0.012, 0.022)
            r1, col = 0.2 * r0, jitter(rng, (235, 120, 30), 20)
        else:
            length, r0 = uniform(rng, 0.08, 0.16), uniform(rng, 0.01, 0.018)
            r1, col = r0, jitter(rng, (175, 95, 80), 20)
        cut_at = uniform(rng, 0.3, 0.7) * length
        target = None
        pts = [(0, -0.04, 0), (length, 0.04, 0.04)]
        if motion == "remove":
            target = (uniform(rng, 0.0, 0.1), -uniform(rng, 0.12, 0.25), 0.0)
            pts += [
                (target[0] - 0.07, target[1] - 0.07, 0),
                (target[0] + 0.07, target[1] + 0.07, 0),
            ]
        cv.place(np.array(pts), rng)
        table_background(cv, rng, -uniform(rng, 0.05, 0.2))
        board = jitter(rng, (215, 185, 140), 15)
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
            draw_mat(cv, rng, target, 0.07)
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
            traj = strokes((0.03, 0, 0), 3)
            traj[:, 2] -= 2 * rc * PROGRESS
            params["cut_at_m"] = cut_at
            return Built("cut", anchor, traj, params)
        if motion == "peel":
            cv.tube(0, 0.25 * length, r0, radius(0.25 * length), 0.0, r0, col, "near")
            anchor = np.array([0.1 * length, 0.0, r0 + radius(0.1 * length)])
            xs = 0.8 * length * PROGRESS
            z = np.array([radius(0.1 * length + x) for x in xs]) - radius(0.1 * length)
            return Built("near", anchor, np.stack([xs, np.zeros(POINTS), z], 1), params)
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
        return Built("body", anchor, hop(end, 0.05), params)

    return build
