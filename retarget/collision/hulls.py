"""Convex hulls of the arm's meshes and of shapes, the screen's geometry
(:mod:`retarget.collision.screen`): a mesh's qhull hull, a shape's hull points, the hull of a
group of objects in its first member's frame; cached per collision model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from retarget.identity_cache import IdentityCache

__all__ = [
    "HULL_MODELS",
    "arm_group_hull",
    "arm_hull_of",
    "bvh_vertices",
    "convex_hull",
    "hull_of_group",
    "shape_points",
]

#: Hulls kept for this many collision models (a robot's), the oldest dropped first.
HULL_MODELS = 16
_HULLS = IdentityCache(HULL_MODELS)


def _hull_entry(source: pin.GeometryModel) -> tuple[Any, dict]:
    """The cache entry of ``source``: (the model, {object index or key: value})."""
    return _HULLS.fetch((source,), lambda: (source, {}))


def convex_hull(source: pin.GeometryModel, index: int):
    """The convex hull (``coal.ConvexBase``, by qhull) of the BVH mesh of ``source``'s
    geometry object ``index``, in the mesh's frame, cached per model (the last
    :data:`HULL_MODELS`); None when that geometry is not a BVH mesh, qhull finds no hull (a
    flat mesh) or the hull's local bounding box does not contain the mesh's (the broad phase
    must never skip a pair for the hull that it would test for the mesh)."""
    hulls = _hull_entry(source)[1]
    if index not in hulls:
        geom = source.geometryObjects[index].geometry
        hull = None
        if type(geom).__name__.startswith("BVHModel") and geom.num_vertices >= 4:
            mesh = geom.clone()
            mesh.computeLocalAABB()
            try:  # qhull's hull (buildConvexRepresentation would take the mesh as convex)
                mesh.buildConvexHull(True, "Qt")
                hull = mesh.convex
            except Exception:  # qhull fails on a flat mesh: that object keeps its mesh
                hull = None
            if hull is not None:
                hull.computeLocalAABB()
                a, b = mesh.aabb_local, hull.aabb_local
                if not (np.all(b.min_ <= a.min_) and np.all(b.max_ >= a.max_)):
                    hull = None
        hulls[index] = hull
    return hulls[index]


def bvh_vertices(source: pin.GeometryModel) -> int:
    """The vertices of ``source``'s BVH meshes, all told (cached with its hulls)."""
    cache = _hull_entry(source)[1]
    if "vertices" not in cache:
        cache["vertices"] = sum(
            int(go.geometry.num_vertices)
            for go in source.geometryObjects
            if type(go.geometry).__name__.startswith("BVHModel")
        )
    return cache["vertices"]


def shape_points(geometry) -> np.ndarray | None:
    """(P, 3) points in a geometry's own frame whose convex hull contains it: a box's corners,
    a cylinder's circumscribed 16-gon prism, a sphere's circumscribed cube, a convex's
    vertices; None for other kinds (a BVH mesh: take its :func:`convex_hull`)."""
    kind = type(geometry).__name__
    if kind == "Box":
        h = np.asarray(geometry.halfSide, float)
        return _CUBE * h
    if kind == "Cylinder":
        r = float(geometry.radius) / math.cos(math.pi / _SIDES)  # the 16-gon holds the circle
        ring = np.c_[r * np.cos(_ANGLES), r * np.sin(_ANGLES)]
        h = float(geometry.halfLength)
        return np.vstack([np.c_[ring, np.full(_SIDES, -h)], np.c_[ring, np.full(_SIDES, h)]])
    if kind == "Sphere":
        return _CUBE * float(geometry.radius)
    if kind.startswith("Convex"):
        return np.asarray(geometry.points(), float).reshape(-1, 3)
    return None


_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_SIDES = 16
_ANGLES = np.arange(_SIDES) * (2 * math.pi / _SIDES)


def _hull_of_points(points: np.ndarray):
    """The convex hull (``coal.ConvexBase``, qhull) of (P, 3) points, local AABB computed.

    Cached by the points rounded to 1 nm (a fixture body's shapes, in its first shape's frame,
    are the same for every plan of that fixture up to rounding): a cached hull may miss a
    point by 1 nm, far inside the screen's :data:`HULL_MARGIN`, so it still screens."""
    P = np.asarray(points, float)
    key = np.round(P, 9).tobytes()
    hull = _POINT_HULLS.get(key)
    if hull is None:
        hull = coal.Convex.convexHull(list(P), False, "Qt")
        hull.computeLocalAABB()
        _POINT_HULLS[key] = hull
        while len(_POINT_HULLS) > 64:
            _POINT_HULLS.pop(next(iter(_POINT_HULLS)))
    return hull


_POINT_HULLS: dict[bytes, Any] = {}


def hull_of_group(geometry: pin.GeometryModel, members: Sequence[int], points):
    """(the objects of ``members`` that have hull points, the hull of those in the first's
    frame; None when fewer than two have): ``points(i)`` gives object ``i``'s hull points in
    its frame, or None."""
    objs = geometry.geometryObjects
    found = [(i, P) for i in members if (P := points(i)) is not None]
    kept = [i for i, _ in found]
    if len(found) < 2:
        return kept, None
    inv = objs[kept[0]].placement.inverse()
    parts = []
    for i, P in found:
        M = inv * objs[i].placement
        parts.append(P @ np.asarray(M.rotation).T + np.asarray(M.translation))
    return kept, _hull_of_points(np.vstack(parts))


def arm_group_hull(source: pin.GeometryModel):
    """group_hull(members) of :class:`ScreenModel` for ``source``'s objects, cached with its
    hulls (a robot's groups are built once per process)."""
    cache, points = _hull_entry(source)[1], _arm_points(source)

    def group_hull(members: Sequence[int]):
        key = ("group", tuple(members))
        if key not in cache:
            cache[key] = hull_of_group(source, members, points)
        kept, hull = cache[key]
        return list(kept), hull

    return group_hull


def _arm_points(source: pin.GeometryModel):
    """points(i) of :class:`ScreenModel` for ``source``'s objects: a BVH mesh's hull
    vertices (:func:`convex_hull`), a shape's :func:`shape_points`, None otherwise."""

    def points(i: int) -> np.ndarray | None:
        geom = source.geometryObjects[i].geometry
        if type(geom).__name__.startswith("BVHModel"):
            hull = convex_hull(source, i)
            return None if hull is None else np.asarray(hull.points(), float).reshape(-1, 3)
        return shape_points(geom)

    return points


def arm_hull_of(source: pin.GeometryModel):
    """hull_of(i) of :class:`ScreenModel`: a mesh's hull, a shape itself."""

    def hull_of(i: int):
        geom = source.geometryObjects[i].geometry
        return convex_hull(source, i) if type(geom).__name__.startswith("BVHModel") else geom

    return hull_of
