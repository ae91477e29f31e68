"""The plan's obstacles in the viewer: the boxes, cylinders, spheres and meshes of its scene
and of ``--obstacles`` (plan.json ``obstacles``, base frame), drawn as the planner checked them.

Nodes, relative to a plan's root: ``obstacles/<name>`` (the obstacle's pose), in a translucent
grey so that the arm stays visible behind a shelf.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import Any

import meshcat.geometry as mg
import numpy as np

from irmt.viz.fixture import box_corners, primitive_half, primitive_object
from irmt.viz.meshes import CompactMesh, compact_mesh_arrays
from retarget.world.obstacles import Obstacle, ObstacleError

__all__ = ["OBSTACLE_COLOR", "OBSTACLE_OPACITY", "draw_obstacles", "plan_obstacles"]

log = logging.getLogger(__name__)

OBSTACLE_COLOR = 0x7F8C99
"""A slate grey, apart from the fixture's woods and the support's grey."""
OBSTACLE_OPACITY = 0.55


def plan_obstacles(plan: Mapping[str, Any]) -> list[Any]:
    """The plan's :class:`retarget.world.Obstacle` s (its ``obstacles`` entry; [] for a plan
    without one). An entry that does not read is left out and logged: the rest are still drawn."""
    entries = plan.get("obstacles") or []
    if not isinstance(entries, Sequence) or isinstance(entries, (str, bytes)):
        log.warning("%s: obstacles not drawn (not a list)", plan.get("_origin", "plan"))
        return []
    out = []
    for i, entry in enumerate(entries):
        try:
            out.append(Obstacle.from_json(entry, index=i))
        except ObstacleError as exc:
            log.warning("%s: obstacle %d not drawn (%s)", plan.get("_origin", "plan"), i, exc)
    return out


def draw_obstacles(node: Any, obstacles: Sequence[Any], resolution: float = 0.005) -> np.ndarray:
    """Draw ``obstacles`` under ``node["obstacles"]``; returns the corners (N, 3) [m, base
    frame] of their bounding boxes, for framing the camera. A mesh that cannot be read is
    left out (logged)."""
    material = mg.MeshPhongMaterial(
        color=OBSTACLE_COLOR, opacity=OBSTACLE_OPACITY, transparent=True
    )
    corners = []
    for ob in obstacles:
        pose = np.asarray(ob.pose, float)
        drawn = _geometry(ob, resolution)
        if drawn is None:
            log.warning("obstacle %r: mesh %r not drawn (unreadable)", ob.name, ob.mesh)
            continue
        geom, inner, half, centre = drawn
        child = node["obstacles"][ob.name]
        child.set_object(geom, material)
        child.set_transform(pose @ inner)
        corners.append(box_corners(half, pose, centre))
    return np.vstack(corners) if corners else np.zeros((0, 3))


def _geometry(ob: Any, resolution: float):
    """(meshcat geometry, its transform in the obstacle frame, the half extents and centre of
    its bounding box in that frame), or None for an unreadable mesh."""
    if ob.kind != "mesh":
        geom, inner = primitive_object(ob.kind, ob.size)
        return geom, inner, primitive_half(ob.kind, ob.size), np.zeros(3)
    scale = tuple(float(v) for v in ob.scale)
    got = compact_mesh_arrays(str(ob.mesh), scale, float(resolution), (0.5, 0.55, 0.6))
    if got is None:
        return None
    v, f, c = got
    inner = np.diag([*scale, 1.0])
    lo, hi = v.min(axis=0) * scale, v.max(axis=0) * scale
    return CompactMesh(v, f, c), inner, (hi - lo) / 2, (hi + lo) / 2
