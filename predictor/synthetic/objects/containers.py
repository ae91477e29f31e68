"""Things that hold something: box, capped containers (container, bottle, jar), open vessels
(pan, bowl, cup), kettle."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from predictor.synthetic.canvas import CIRCLE, Canvas, hull, jitter, shade
from predictor.synthetic.objects.built import Builder, Built, random_side, uniform
from predictor.synthetic.scenery import (
    draw_bin,
    draw_mat,
    draw_vessel,
    table_background,
)
from predictor.synthetic.trajectories import POINTS, PROGRESS, arc, hop, linear, strokes


def build_box(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
    w, d, h = uniform(rng, 0.18, 0.36), uniform(rng, 0.14, 0.32), uniform(rng, 0.08, 0.2)
    opened = uniform(rng, math.radians(50), math.radians(110)) if motion == "press close" else 0.0
    gap = uniform(rng, 0.05, 0.2)
    pts = [(0, -w / 2, 0), (d, w / 2, h), (0, w / 2, h + d * math.sin(opened))]
    bin_c = None
    if motion == "throw":
        bin_c = (d + uniform(rng, 0.15, 0.35), uniform(rng, -0.2, 0.2), 0.0)
        bin_r, bin_h = uniform(rng, 0.07, 0.1), uniform(rng, 0.12, 0.2)
        pts += [(bin_c[0], bin_c[1] - bin_r, 0), (bin_c[0], bin_c[1] + bin_r, bin_h)]
    cv.place(np.array(pts), rng)
    table_background(cv, rng, -gap)
    card = jitter(rng, (190, 150, 100), 20)
    if bin_c is not None:
        draw_bin(cv, rng, bin_c, bin_r, bin_h)
    cv.box((0, d), (-w / 2, w / 2), (0, h), card)

    def edge(theta: float) -> np.ndarray:  # front edge of the lid, hinged at the back top edge
        return np.array([d - d * math.cos(theta), 0.0, h + d * math.sin(theta)])

    if opened:
        cv.poly([(0, -w / 2, h), (0, w / 2, h), (d, w / 2, h), (d, -w / 2, h)], (60, 45, 30))
        e = edge(opened)
        cv.poly(
            [(d, -w / 2, h), (d, w / 2, h), (e[0], w / 2, e[2]), (e[0], -w / 2, e[2])],
            shade(card, 1.08),
            outline=shade(card, 0.6),
        )
    else:
        cv.line([(-0.001, -w / 2, h - 0.02), (-0.001, w / 2, h - 0.02)], 0.004, shade(card, 0.6))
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
        return Built("body", anchor, hop(end, 0.3 * float(np.hypot(end[0], end[1]))), params)
    cv.poly(tab, shade(card, 0.8), "tab")
    anchor = e + np.array([0.0, 0.0, -0.011])

    def path(theta: np.ndarray) -> np.ndarray:
        return np.stack([d - d * np.cos(theta), np.zeros_like(theta), h + d * np.sin(theta)], 1)

    th = math.radians(80) * PROGRESS if motion == "lift open" else opened * (1 - PROGRESS)
    p = path(th)
    return Built("tab", anchor, p - p[0], params)


def _capped_shape(
    rng: np.random.Generator, obj: str
) -> tuple[float, float, float, float, float, tuple[int, ...], tuple[int, ...]]:
    """Body radius r and height h, cap radius rc and height ch, neck length [m], colours."""
    if obj == "container":
        r, h = uniform(rng, 0.06, 0.11), uniform(rng, 0.05, 0.1)
        rc, ch, neck = r + 0.004, uniform(rng, 0.015, 0.03), 0.0
        color = jitter(rng, (235, 235, 230), 15)
        cap_c = jitter(rng, (60, 140, 200), 40)
    elif obj == "jar":
        r, h = uniform(rng, 0.04, 0.07), uniform(rng, 0.07, 0.14)
        rc, ch, neck = r + 0.003, uniform(rng, 0.02, 0.03), 0.0
        color = jitter(rng, (200, 140, 60), 40)
        cap_c = jitter(rng, (190, 190, 60), 40)
    else:  # bottle
        r, h = uniform(rng, 0.028, 0.05), uniform(rng, 0.13, 0.24)
        rn = uniform(rng, 0.011, 0.017)
        rc, ch, neck = rn + 0.003, uniform(rng, 0.015, 0.025), uniform(rng, 0.03, 0.05)
        color = jitter(rng, (70, 150, 90), 50)
        cap_c = jitter(rng, (200, 50, 50), 40)
    return r, h, rc, ch, neck, color, cap_c


def _capped_target(
    rng: np.random.Generator, motion: str, total: float
) -> tuple[float, float, float] | None:
    """Where a throw / empty / pour / move goes [m]; ``None`` for the other motions."""
    if motion not in ("throw", "empty", "pour", "move"):
        return None
    if motion == "throw":
        return (uniform(rng, 0.2, 0.4), uniform(rng, -0.15, 0.15), 0.0)
    if motion == "move":
        return (uniform(rng, -0.05, 0.05), -uniform(rng, 0.15, 0.3), 0.0)
    sd = random_side(rng)
    return (uniform(rng, 0.0, 0.1), sd * (0.6 * total + uniform(rng, 0.06, 0.2)), 0.0)


def _capped_props(cv: Canvas, rng: np.random.Generator, motion: str, target: Any) -> float:
    """Draw the bin, vessel or mat at ``target``; the height [m] of the bin or vessel."""
    tr, th_ = 0.0, 0.0
    if motion in ("throw", "empty"):
        tr, th_ = uniform(rng, 0.07, 0.1), uniform(rng, 0.12, 0.18)
        draw_bin(cv, rng, target, tr, th_)
    elif motion == "pour":
        tr, th_ = uniform(rng, 0.03, 0.045), uniform(rng, 0.07, 0.11)
        draw_vessel(cv, rng, target, tr, th_)
    elif motion == "move":
        draw_mat(cv, rng, target, 0.07)
    return th_


def _draw_capped(
    cv: Canvas,
    rng: np.random.Generator,
    obj: str,
    size: tuple[float, float, float, float, float, float],
    color: tuple[int, ...],
    cap_c: tuple[int, ...],
) -> float:
    """Body (its grasped band on the mask), shoulder and neck or label, cap; the cap's foot
    height [m]. ``size`` is (r, h, rc, ch, neck, shoulder) [m]."""
    r, h, rc, ch, neck, shoulder = size
    cv.cylinder((0, 0, 0), r, h, color, top=shade(color, 1.1))
    # the grasped body band (drawn on the mask only, over the body silhouette)
    band_lo, band_hi = 0.35 * h, 0.85 * h
    band = np.concatenate(
        [
            cv.uv(np.stack([r * np.cos(CIRCLE), r * np.sin(CIRCLE), np.full(28, band_lo)], 1)),
            cv.uv(np.stack([r * np.cos(CIRCLE), r * np.sin(CIRCLE), np.full(28, band_hi)], 1)),
        ]
    )
    cv.mask_draw("body").polygon([tuple(x) for x in hull(band)], fill=255)
    z = h
    if obj == "bottle":
        cv.cylinder((0, 0, z), r, shoulder, color, r_top=rc - 0.003)
        z += shoulder
        cv.cylinder((0, 0, z), rc - 0.003, neck, shade(color, 0.95))
        z += neck
    else:  # label band
        cv.cylinder(
            (0, 0, 0.3 * h),
            r * 1.001,
            0.35 * h,
            jitter(rng, (240, 230, 200), 15),
            top=shade(color, 1.1),
        )
    cv.cylinder((0, 0, z), rc, ch, cap_c, part="cap", top_part="cap")
    return z


def _capped_motion(
    motion: str,
    size: tuple[float, float, float, float],
    z: float,
    total: float,
    target: Any,
    th_: float,
    params: dict[str, Any],
) -> Built:
    """The trajectory of ``motion`` from the cap or the body; ``size`` is (r, h, rc, ch) [m]."""
    r, h, rc, ch = size
    if motion in ("rotate open", "rotate close"):
        anchor = np.array([-rc, 0.0, z + ch / 2])
        sign = 1.0 if motion == "rotate open" else -1.0
        traj = arc((-rc, 0, 0), (0, 0, 1), sign * math.pi / 2)
        traj[:, 2] += sign * (0.006 if sign > 0 else 0.004) * PROGRESS
        return Built("cap", anchor, traj, params)
    anchor = np.array([-r, 0.0, 0.6 * h])
    if motion == "shake":
        return Built("body", anchor, strokes((0, 0, 0.25 * total), 3), params)
    params["target_m"] = list(target)
    if motion == "throw":
        end = np.array([target[0], target[1], th_ + 0.06]) - anchor
        return Built("body", anchor, hop(end, 0.3 * float(np.hypot(end[0], end[1]))), params)
    if motion == "move":
        end = np.array([target[0], target[1], 0.0])
        return Built("body", anchor, hop(end, 0.05), params)
    # empty / pour: carry the body beside the target, the top over it, and lift
    sd = 1.0 if target[1] > 0 else -1.0
    end = np.array([target[0], target[1] - sd * 0.6 * total, th_ + 0.05 + 0.3 * total]) - anchor
    end[2] = max(end[2], 0.05)
    return Built("body", anchor, hop(end, 0.04), params)


def capped_builder(obj: str) -> Builder:
    """container, bottle, jar: a cylinder with a screw cap (and, for bottles, a neck)."""

    def build(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
        r, h, rc, ch, neck, color, cap_c = _capped_shape(rng, obj)
        shoulder = 0.03 if obj == "bottle" else 0.0
        total = h + shoulder + neck + ch
        gap = uniform(rng, 0.05, 0.25)
        pts = [(0, -r, 0), (0, r, total)]
        target = _capped_target(rng, motion, total)
        if target is not None:
            pts += [(target[0], target[1] - 0.1, 0), (target[0], target[1] + 0.1, 0.15)]
        cv.place(np.array(pts), rng)
        table_background(cv, rng, -r - gap)
        th_ = _capped_props(cv, rng, motion, target)
        z = _draw_capped(cv, rng, obj, (r, h, rc, ch, neck, shoulder), color, cap_c)
        params: dict[str, Any] = {"radius_m": r, "height_m": total, "cap_radius_m": rc}
        return _capped_motion(motion, (r, h, rc, ch), z, total, target, th_, params)

    return build


def build_kettle(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
    r, h = uniform(rng, 0.065, 0.095), uniform(rng, 0.14, 0.22)
    side = random_side(rng)
    dh = uniform(rng, 0.03, 0.05)
    cv.place(np.array([(0, -r - dh - 0.05, 0), (0, r + dh + 0.05, h + 0.03)]), rng)
    table_background(cv, rng, -r - uniform(rng, 0.05, 0.25))
    col = jitter(rng, (180, 180, 190), 50)
    cv.poly(
        [
            (0, -side * r * 0.8, 0.55 * h),
            (0, -side * (r + 0.05), 0.85 * h),
            (0, -side * (r + 0.04), 0.9 * h),
            (0, -side * r * 0.8, 0.75 * h),
        ],
        shade(col, 0.9),
    )
    cv.cylinder((0, 0, 0), r, h, col, r_top=0.8 * r)
    cv.cylinder((0, 0, h), 0.012, 0.015, (30, 30, 30))
    hc = shade(col, 0.6)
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
    return Built("handle", anchor, arc((0, y_out, 0), (0, 0, 1), -math.pi / 2), params)


def _vessel_shape(
    rng: np.random.Generator, obj: str
) -> tuple[float, float, float, float, tuple[int, ...], tuple[int, ...]]:
    """Radius r, height h, handle length hl, half extent along y [m], body and inside colours."""
    if obj == "pan":
        r, h = uniform(rng, 0.1, 0.16), 0.045
        hl = uniform(rng, 0.12, 0.2)
        ext = r + hl
        col, inner = jitter(rng, (55, 55, 60), 12), jitter(rng, (95, 95, 100), 12)
    elif obj == "bowl":
        r, h = uniform(rng, 0.06, 0.12), uniform(rng, 0.04, 0.09)
        ext, hl = r, 0.0
        col = jitter(rng, (rng.integers(80, 240), rng.integers(80, 240), rng.integers(80, 240)), 0)
        inner = shade(col, 0.8)
    else:  # cup
        r, h = uniform(rng, 0.03, 0.045), uniform(rng, 0.07, 0.11)
        hl = uniform(rng, 0.02, 0.03)
        ext = r + hl
        col, inner = jitter(rng, (230, 225, 215), 20), jitter(rng, (90, 55, 30), 15)
    return r, h, hl, ext, col, inner


def _vessel_target(
    rng: np.random.Generator, obj: str, motion: str, side: int, r: float, ext: float
) -> tuple[float, float, float] | None:
    """Where a move / remove / empty / pour goes [m]: a mat on the right, or beside the vessel."""
    if motion in ("move", "remove"):
        right = ext if side < 0 else r  # how far the object reaches to the right (-y)
        return (uniform(rng, -0.04, 0.06), -(right + 0.09 + uniform(rng, 0.0, 0.12)), 0.0)
    if motion in ("empty", "pour"):
        sd = -side if obj in ("pan", "cup") else random_side(rng)  # pour away from the handle
        far = (0.06, 0.14) if obj == "cup" else (0.12, 0.25)
        return (uniform(rng, 0.0, 0.1), sd * (r + uniform(rng, *far)), 0.0)
    return None


def _vessel_props(cv: Canvas, rng: np.random.Generator, motion: str, target: Any) -> float:
    """Draw the bin, vessel or mat at ``target``; the height [m] of what is poured into."""
    tgt_h = 0.0
    if motion == "empty":
        tgt_h = uniform(rng, 0.12, 0.18)
        draw_bin(cv, rng, target, uniform(rng, 0.07, 0.1), tgt_h)
    elif motion == "pour":
        tgt_h = uniform(rng, 0.06, 0.1)
        draw_vessel(cv, rng, target, uniform(rng, 0.035, 0.05), tgt_h)
    elif target is not None:
        draw_mat(cv, rng, target, 0.08)
    return tgt_h


def _draw_pan(
    cv: Canvas, r: float, h: float, hl: float, side: int, col: Any, inner: Any
) -> tuple[np.ndarray, float]:
    """The pan and its handle on ``side``; (where the hand holds it [m], inner radius [m])."""
    cv.cylinder((0, 0, 0), r, h, col, top=shade(col, 1.3))
    cv.hdisc((0, 0, h + 0.001), 0.88 * r, inner, "inside")
    cv.line([(0, side * r, 0.8 * h), (0, side * (r + hl), 1.05 * h)], 0.028, (30, 30, 30))
    cv.line(
        [(0, side * (r + 0.4 * hl), 0.9 * h), (0, side * (r + hl), 1.05 * h)],
        0.03,
        (30, 30, 30),
        "handle",
    )
    return np.array([0.0, side * (r + 0.7 * hl), h]), 0.88 * r


def _draw_bowl(cv: Canvas, r: float, h: float, col: Any, inner: Any) -> tuple[np.ndarray, float]:
    """The bowl and its near rim; (where the hand holds it [m], inner radius [m])."""
    cv.cylinder((0, 0, 0), 0.55 * r, h, col, r_top=r, top=shade(col, 1.15))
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
        shade(col, 1.2),
        "rim",
    )
    cv.poly(rim, None, "rim")
    return np.array([-r, 0.0, h]), 0.9 * r


def _draw_cup(
    cv: Canvas, r: float, h: float, hl: float, side: int, col: Any, inner: Any
) -> tuple[np.ndarray, float]:
    """The cup and its handle on ``side``; (where the hand holds it [m], inner radius [m])."""
    cv.cylinder((0, 0, 0), r, h, col, top=shade(col, 1.1))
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
        shade(col, 0.85),
    )
    cv.line([(0, y_out, 0.68 * h), (0, y_out, 0.37 * h)], 0.016, shade(col, 0.85), "handle")
    return np.array([0.0, y_out, 0.52 * h]), 0.85 * r


def _vessel_motion(
    motion: str,
    part: str,
    handle_anchor: np.ndarray,
    r: float,
    h: float,
    inner_r: float,
    target: Any,
    tgt_h: float,
    params: dict[str, Any],
) -> Built:
    """The trajectory of ``motion`` from the inside or from ``part`` (rim or handle)."""
    centre = np.array([0.0, 0.0, h])
    if motion == "mix":
        rho = 0.5 * inner_r
        anchor = centre + np.array([-rho, 0.0, 0.0])
        return Built("inside", anchor, arc((-rho, 0, 0), (0, 0, 1), -4 * math.pi), params)
    if motion in ("wash", "dry"):
        d = (0, 0.45 * inner_r, 0) if motion == "wash" else (0.45 * inner_r, 0, 0)
        return Built("inside", centre, strokes(d, 2), params)
    if motion == "scoop":
        anchor = centre + np.array([0.5 * r, 0.0, 0.0])
        x = -1.1 * r * PROGRESS
        z = -0.8 * h * np.sin(np.pi * PROGRESS) + 0.02 * PROGRESS
        return Built("inside", anchor, np.stack([x, np.zeros(POINTS), z], 1), params)
    anchor = handle_anchor
    if motion == "adjust":
        return Built(part, anchor, linear((0.02 + 0.4 * r, 0, 0)), params)
    if motion == "shake":
        return Built(part, anchor, strokes((0, 0, 0.25 * h + 0.02), 3), params)
    params["target_m"] = list(target)
    if motion in ("move", "remove"):
        return Built(part, anchor, hop((target[0], target[1], 0.0), 0.05), params)
    # empty / pour: bring the vessel's rim over the target, the hand stays off to the side
    over = np.array([target[0], target[1], tgt_h + 0.06])
    end = over + (anchor - centre) * np.array([1.0, 1.0, 0.0]) - anchor + np.array([0, 0, h])
    end[2] = max(end[2], 0.05)
    return Built(part, anchor, hop(end, 0.04), params)


def vessel_builder(obj: str) -> Builder:
    """pan, bowl, cup: open containers."""

    def build(cv: Canvas, rng: np.random.Generator, motion: str) -> Built:
        side = random_side(rng)
        r, h, hl, ext, col, inner = _vessel_shape(rng, obj)
        pts = [(0, -ext, 0), (0, ext, h), (r, 0, h), (-r, 0, 0)]
        target = _vessel_target(rng, obj, motion, side, r, ext)
        if target is not None:
            pts += [(target[0] - 0.1, target[1] - 0.1, 0), (target[0] + 0.1, target[1] + 0.1, 0.15)]
        cv.place(np.array(pts), rng)
        gap = uniform(rng, 0.05, 0.25)
        table_background(cv, rng, -r - gap)
        tgt_h = _vessel_props(cv, rng, motion, target)
        params: dict[str, Any] = {"radius_m": r, "height_m": h}
        if obj == "pan":
            handle_anchor, inner_r = _draw_pan(cv, r, h, hl, side, col, inner)
        elif obj == "bowl":
            handle_anchor, inner_r = _draw_bowl(cv, r, h, col, inner)
        else:
            handle_anchor, inner_r = _draw_cup(cv, r, h, hl, side, col, inner)
        params["handle_side"] = "left" if side > 0 else "right"
        part = "rim" if obj == "bowl" else "handle"
        return _vessel_motion(motion, part, handle_anchor, r, h, inner_r, target, tgt_h, params)

    return build
