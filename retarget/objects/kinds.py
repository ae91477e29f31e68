"""The geometry of each fixture kind, in the fixture frame F.

Each builder takes the kind's parameters (``defaults.toml`` merged with overrides) and the
interaction's trajectory expressed in F (31, 3) [m] (for a closing motion F's origin is the
closed grasp point, so the trajectory ends at 0), and returns the bodies, the support slab, the
grasp feature and the task joint. Placement in the base frame is :mod:`.build`'s job.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from retarget.objects.model import Body, GraspFeature, Joint, Shape, rotation_about, transform

__all__ = ["BUILDERS", "Parts"]

_Y_TO_X = rotation_about(np.array([0.0, 1.0, 0.0]), math.pi / 2)  # a cylinder's z onto x


@dataclass(frozen=True)
class Parts:
    """What a builder returns (all in F)."""

    bodies: tuple[Body, ...]
    support: Body
    grasp: GraspFeature
    task_joint: str | None
    hinge_side: float | None = None


def _box(name: str, size, centre, role: str = "structure", rotation=None) -> Shape:
    return Shape(name, "box", tuple(size), transform(rotation, centre), role)


def _fixed(name: str, origin=None) -> Joint:
    return Joint(name, "fixed", np.eye(4) if origin is None else origin)


def _support(p: Mapping[str, float], x: tuple[float, float], y: tuple[float, float], top: float):
    """A slab under the footprint x × y (F [m]) with its top at height ``top``."""
    m, t = p["support.margin"], p["support.thickness"]
    size = (x[1] - x[0] + 2 * m, y[1] - y[0] + 2 * m, t)
    centre = ((x[0] + x[1]) / 2, (y[0] + y[1]) / 2, top - t / 2)
    shape = _box("support_slab", size, centre)
    return Body(
        "support", "world", _fixed("support_fixed"), (shape,), 50.0, p["support.friction"], "static"
    )


def _carcass(
    prefix: str,
    x0: float,
    depth: float,
    y: tuple[float, float],
    z: tuple[float, float],
    panel: float,
) -> tuple[Shape, ...]:
    """An open-fronted box of panels: sides, top, bottom and back (F [m])."""
    x1, (y0, y1), (z0, z1) = x0 + depth, y, z
    cx, cy, cz = (x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2
    w, h = y1 - y0, z1 - z0
    return (
        _box(f"{prefix}_side_left", (depth, panel, h), (cx, y1 - panel / 2, cz)),
        _box(f"{prefix}_side_right", (depth, panel, h), (cx, y0 + panel / 2, cz)),
        _box(f"{prefix}_top", (depth, w, panel), (cx, cy, z1 - panel / 2)),
        _box(f"{prefix}_bottom", (depth, w, panel), (cx, cy, z0 + panel / 2)),
        _box(f"{prefix}_back", (panel, w, h), (x1 - panel / 2, cy, cz)),
    )


def _handle(at: np.ndarray, p: Mapping[str, float], kind: str) -> tuple[Shape, ...]:
    """A vertical bar at ``at`` with two stand-offs reaching back (+x) to the front."""
    length, radius, standoff = (p[f"{kind}.handle_{k}"] for k in ("length", "radius", "standoff"))
    bar = Shape("handle_bar", "cylinder", (radius, length), transform(None, at), "handle")
    mounts = tuple(
        _box(
            f"handle_mount_{i}",
            (standoff, 0.012, 0.012),
            at + np.array([standoff / 2, 0.0, sign * (length / 2 - 0.01)]),
            "handle",
        )
        for i, sign in enumerate((-1.0, 1.0))
    )
    return (bar, *mounts)


def drawer_cabinet(p: Mapping[str, float], traj: np.ndarray) -> Parts:
    """A one-drawer cabinet. The drawer slides along -x (towards the robot), q [m] in
    [0, travel]; its vertical handle bar is at F's origin when shut."""
    k = "drawer_cabinet"
    s, ft, fw, fh = (
        p[f"{k}.{n}"] for n in ("handle_standoff", "front_thickness", "front_width", "front_height")
    )
    cw, cd, ch, panel = (
        p[f"{k}.{n}"] for n in ("cabinet_width", "cabinet_depth", "cabinet_height", "panel")
    )
    x0 = s + ft + 0.002  # the carcass's front, 2 mm behind the shut drawer front
    tray_w = min(fw, cw - 2 * panel) - 0.02
    dd = min(p[f"{k}.drawer_depth"], cd - panel - 0.01)
    tray_h = 0.7 * fh
    tz = -fh / 2 + 0.01 + tray_h / 2
    xt = s + ft + dd / 2
    drawer_shapes = (
        *_handle(np.zeros(3), p, k),
        _box("drawer_front", (ft, fw, fh), (s + ft / 2, 0.0, 0.0)),
        _box("drawer_bottom", (dd, tray_w, panel), (xt, 0.0, tz - tray_h / 2 + panel / 2)),
        _box("drawer_side_left", (dd, panel, tray_h), (xt, tray_w / 2 - panel / 2, tz)),
        _box("drawer_side_right", (dd, panel, tray_h), (xt, -tray_w / 2 + panel / 2, tz)),
        _box("drawer_back", (panel, tray_w, tray_h), (s + ft + dd - panel / 2, 0.0, tz)),
    )
    slide = Joint(
        "drawer_slide",
        "prismatic",
        np.eye(4),
        (-1.0, 0.0, 0.0),
        0.0,
        p[f"{k}.travel"],
        p[f"{k}.slide_damping"],
        p[f"{k}.slide_friction"],
    )
    cabinet = Body(
        "cabinet",
        "world",
        _fixed("cabinet_fixed"),
        _carcass("cabinet", x0, cd, (-cw / 2, cw / 2), (-ch / 2, ch / 2), panel),
        p[f"{k}.cabinet_mass"],
        p[f"{k}.friction"],
        "static",
    )
    drawer = Body(
        "drawer",
        "cabinet",
        slide,
        drawer_shapes,
        p[f"{k}.drawer_mass"],
        p[f"{k}.friction"],
        "moving",
    )
    grasp = GraspFeature(
        "drawer", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 2 * p[f"{k}.handle_radius"], "bar"
    )
    support = _support(p, (x0, x0 + cd), (-cw / 2, cw / 2), -ch / 2)
    return Parts((cabinet, drawer), support, grasp, "drawer_slide")


def _hinge_side(p: Mapping[str, float], traj: np.ndarray) -> float:
    """+1 (hinge on the left, +y) or -1: stated, or read from where the handle swings.

    Opening about a left hinge the handle ends towards +y; a closing trajectory (in F it ends
    at the shut handle, 0) starts towards +y too.
    """
    given = p["door_cupboard.hinge_side"]
    if given != 0:
        return 1.0 if given > 0 else -1.0
    lateral = float(traj[-1, 1] - traj[0, 1])
    if abs(lateral) < 1e-6:
        return 1.0
    opening = abs(float(traj[0, 1])) < abs(float(traj[-1, 1]))
    return float(np.sign(lateral)) if opening else float(-np.sign(lateral))


def door_cupboard(p: Mapping[str, float], traj: np.ndarray) -> Parts:
    """A cupboard with one door on a vertical hinge ``hinge_radius`` beside the handle, on the
    ``hinge_side``, in line with the handle bar (so the handle's circle is the template's).
    q [rad] in [0, max_angle] is the opening angle; the door swings towards the robot."""
    k = "door_cupboard"
    side = _hinge_side(p, traj)
    r, s, dt, dh, margin, panel = (
        p[f"{k}.{n}"]
        for n in (
            "hinge_radius",
            "handle_standoff",
            "door_thickness",
            "door_height",
            "door_margin",
            "panel",
        )
    )
    hinge = np.array([0.0, side * r, 0.0])
    y_free, y_hinge = -side * margin, side * (r + 0.005)
    y_c = (y_free + y_hinge) / 2
    width = abs(y_hinge - y_free)
    door_shapes = (
        *_handle(-hinge, p, k),
        _box("door_panel", (dt, width, dh), (s + dt / 2, y_c - hinge[1], 0.0)),
    )
    joint = Joint(
        "door_hinge",
        "revolute",
        transform(None, hinge),
        (0.0, 0.0, -side),
        0.0,
        p[f"{k}.max_angle"],
        p[f"{k}.hinge_damping"],
        p[f"{k}.hinge_friction"],
    )
    x0 = s + dt + 0.002
    ys = (min(y_free, y_hinge), max(y_free, y_hinge))
    zs = (-dh / 2 - 0.01, dh / 2 + 0.01)
    carcass = Body(
        "cupboard",
        "world",
        _fixed("cupboard_fixed"),
        _carcass("cupboard", x0, p[f"{k}.cupboard_depth"], ys, zs, panel),
        p[f"{k}.cupboard_mass"],
        p[f"{k}.friction"],
        "static",
    )
    door = Body(
        "door", "cupboard", joint, door_shapes, p[f"{k}.door_mass"], p[f"{k}.friction"], "moving"
    )
    grasp = GraspFeature("door", tuple(-hinge), (0.0, 0.0, 1.0), 2 * p[f"{k}.handle_radius"], "bar")
    support = _support(p, (x0, x0 + p[f"{k}.cupboard_depth"]), ys, zs[0])
    return Parts((carcass, door), support, grasp, "door_hinge", side)


def _held(kind: str) -> Callable[[Mapping[str, float], np.ndarray], Parts]:
    def build(p: Mapping[str, float], traj: np.ndarray) -> Parts:
        """A loose upright cylinder whose axis passes through F's origin, grasped across it."""
        r, h, g = (p[f"{kind}.{n}"] for n in ("radius", "height", "grasp_height"))
        shape = Shape(f"{kind}_body", "cylinder", (r, h), transform(None, (0, 0, h * (0.5 - g))))
        body = Body(
            kind,
            "world",
            Joint(f"{kind}_free", "free"),
            (shape,),
            p[f"{kind}.mass"],
            p[f"{kind}.friction"],
            "free",
        )
        grasp = GraspFeature(kind, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 2 * r, "body")
        support = _support(p, (-2 * r, 2 * r), (-2 * r, 2 * r), -g * h)
        return Parts((body,), support, grasp, None)

    return build


def bowl(p: Mapping[str, float], traj: np.ndarray) -> Parts:
    """A fixed bowl centred under the trajectory's horizontal centroid; its wall (``segments``
    boxes, role "rim") rises ``height`` from a bottom ``depth_below`` under the tool point."""
    k = "bowl"
    r, h, wall, below = (p[f"{k}.{n}"] for n in ("radius", "height", "wall", "depth_below"))
    n = max(6, int(p[f"{k}.segments"]))
    cx, cy = (float(v) for v in np.mean(traj[:, :2], axis=0))
    z0 = -below
    shapes = [Shape("bowl_bottom", "cylinder", (r + wall, wall), transform(None, (cx, cy, z0)))]
    chord = 2 * (r + wall) * math.tan(math.pi / n)
    for i in range(n):
        a = 2 * math.pi * i / n
        rot = rotation_about(np.array([0.0, 0.0, 1.0]), a)
        c = (cx + (r + wall / 2) * math.cos(a), cy + (r + wall / 2) * math.sin(a), z0 + h / 2)
        shapes.append(_box(f"bowl_wall_{i}", (wall, chord, h), c, "rim", rot))
    body = Body(
        "bowl",
        "world",
        _fixed("bowl_fixed"),
        tuple(shapes),
        p[f"{k}.mass"],
        p[f"{k}.friction"],
        "static",
    )
    grasp = GraspFeature("bowl", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.0, "none")
    support = _support(p, (cx - r, cx + r), (cy - r, cy + r), z0 - wall / 2)
    return Parts((body,), support, grasp, None)


def tap(p: Mapping[str, float], traj: np.ndarray) -> Parts:
    """A tap: a fixed upright base behind a knob on a revolute joint about the axis pointing
    back at the robot (-x), q [rad] in ±``knob_range``; the knob's centre is F's origin."""
    k = "tap"
    br, bh, kr, kl = (
        p[f"{k}.{n}"] for n in ("base_radius", "base_height", "knob_radius", "knob_length")
    )
    knob_shape = Shape("knob", "cylinder", (kr, kl), transform(_Y_TO_X), "handle")
    joint = Joint(
        "tap_knob",
        "revolute",
        np.eye(4),
        (-1.0, 0.0, 0.0),
        -p[f"{k}.knob_range"],
        p[f"{k}.knob_range"],
        p[f"{k}.knob_damping"],
        p[f"{k}.knob_friction"],
    )
    base_x = kl / 2 + br + 0.002
    base = Body(
        "tap_base",
        "world",
        _fixed("tap_fixed"),
        (Shape("tap_column", "cylinder", (br, bh), transform(None, (base_x, 0, 0))),),
        p[f"{k}.base_mass"],
        p[f"{k}.friction"],
        "static",
    )
    knob = Body(
        "tap_handle",
        "tap_base",
        joint,
        (knob_shape,),
        p[f"{k}.knob_mass"],
        p[f"{k}.friction"],
        "moving",
    )
    grasp = GraspFeature("tap_handle", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 2 * kr, "body")
    support = _support(p, (base_x - br, base_x + br), (-br, br), -bh / 2)
    return Parts((base, knob), support, grasp, "tap_knob")


BUILDERS: dict[str, Callable[[Mapping[str, float], np.ndarray], Parts]] = {
    "drawer_cabinet": drawer_cabinet,
    "door_cupboard": door_cupboard,
    "cup": _held("cup"),
    "bottle": _held("bottle"),
    "bowl": bowl,
    "tap": tap,
}
