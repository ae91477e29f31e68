"""The screen's geometry: the arm's objects on each joint as one convex hull, a fixture body's
shapes as one hull, one screen pair per pair of those that some collision pair joins; and the
self pairs whose hulls touch too often to be worth screening (checked mesh to mesh instead).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from retarget.collision.hulls import (
    HULL_MODELS,
    arm_group_hull,
    arm_hull_of,
    hull_of_group,
    shape_points,
)
from retarget.collision.pairs import non_adjacent_pairs
from retarget.identity_cache import IdentityCache

__all__ = [
    "FALSE_CONTACT_LIMIT",
    "GROUP_BY_JOINT",
    "HULL_MARGIN",
    "ScreenModel",
    "build_screen_model",
    "mesh_only_pairs",
]

#: Security margin [m] of the hull stage: hulls closer than this count as touching, so that
#: GJK's tolerance at a grazing hull can never hide a contact of the meshes inside it.
HULL_MARGIN = 1e-4

#: A self pair whose hulls touch while the meshes do not at more than this fraction of
#: sampled postures (UR arms' base / upper arm, forearm / wrist 2: a fifth to a quarter) is
#: checked mesh to mesh in the screen too: screening it would send most checks to both stages.
FALSE_CONTACT_LIMIT = 0.1

#: The screen hulls the arm's objects on one joint together (one object a joint: fewer
#: objects for the broad phase, 17 -> 8 on the Panda, whose hand and 8 finger boxes share
#: its last joint). Off: one hull per mesh. Either way the same answers.
GROUP_BY_JOINT = True


def _sample_postures(model: pin.Model, n: int) -> np.ndarray:
    """(n, nq) configurations spread over the joint space: each 1-dof joint within its limits
    (±pi where a limit is infinite, a continuous joint by its angle), other joints neutral.
    A quasi-random (R_d, golden-ratio) sequence: deterministic, and no numpy.random import on
    a plan's start-up path."""
    one, lo, hi, cont = [], [], [], []
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    for jm in model.joints[1:]:
        i = jm.idx_q
        if jm.nq == 1:
            one.append(i)
            lo.append(lower[i] if np.isfinite(lower[i]) and lower[i] > -1e10 else -np.pi)
            hi.append(upper[i] if np.isfinite(upper[i]) and upper[i] < 1e10 else np.pi)
        elif jm.nq == 2 and jm.nv == 1:  # continuous: (cos, sin)
            cont.append(i)
    d = len(one) + len(cont)
    phi = 2.0
    for _ in range(30):  # the root of x^(d+1) = x + 1
        phi = (1.0 + phi) ** (1.0 / (d + 1))
    alpha = (1.0 / phi) ** np.arange(1, d + 1)
    U = (0.5 + np.arange(1, n + 1)[:, None] * alpha) % 1.0  # (n, d) in [0, 1)
    Q = np.tile(pin.neutral(model), (n, 1))
    if one:
        Q[:, one] = np.array(lo) + U[:, : len(one)] * (np.array(hi) - np.array(lo))
    if cont:
        a = -np.pi + 2 * np.pi * U[:, len(one) :]
        c = np.array(cont)
        Q[:, c], Q[:, c + 1] = np.cos(a), np.sin(a)
    return Q


class ScreenModel:
    """The geometry of a screen: one object per group of ``geometry``'s objects (the convex
    hull of its members, in its first member's frame and on its joint; a group of one keeps
    its member's hull or shape) and one screen pair per distinct pair of groups that some
    collision pair of ``geometry`` joins (``members``: those pairs' indices; ``owner``: each
    pair's screen pair). Pairs of ``mesh_pairs`` (object indices, smaller first) are screened
    between mesh copies of their two objects instead, one screen pair each.

    ``hull_of(i)``: the geometry screening object ``i`` alone (its hull, or a shape itself),
    None when it has none (it stays itself); ``group_hull(members)``: (the members that have
    hull points, their hull or None when fewer than two have).
    ``pairs``: ``geometry``'s collision pairs as (first, second) (default: read from it).
    """

    def __init__(self, geometry, groups, hull_of, group_hull, mesh_pairs=frozenset(), pairs=None):
        objs = geometry.geometryObjects
        sg = pin.GeometryModel()
        self.obj_of: dict[int, int] = {}
        self.leader: list[int] = []  # screen object -> the object whose placement it shares
        self.hulls = 0
        grouped = set()
        for members in groups:
            geom = None
            if len(members) > 1:
                members, geom = group_hull(list(members))
            if geom is None:  # one member (or one with hull points): its own hull or shape
                members = [i for i in members[:1] if hull_of(i) is not None]
                if not members:
                    continue
                geom = hull_of(members[0])
            lead = objs[members[0]]
            s = sg.addGeometryObject(
                pin.GeometryObject(
                    lead.name if len(members) == 1 else lead.name + "/group",
                    lead.parentJoint,
                    lead.parentFrame,
                    lead.placement,
                    geom,
                )
            )
            self.leader.append(members[0])
            self.hulls += any(
                type(objs[i].geometry).__name__.startswith("BVHModel") for i in members
            )
            for i in members:
                self.obj_of[i] = s
                grouped.add(i)
        for i in range(geometry.ngeoms):  # the rest as they are
            if i not in grouped:
                o = objs[i]
                same = pin.GeometryObject(
                    o.name, o.parentJoint, o.parentFrame, o.placement, o.geometry
                )
                self.obj_of[i] = sg.addGeometryObject(same)
                self.leader.append(i)
        copies: dict[int, int] = {}

        def copy(i: int) -> int:
            if i not in copies:
                o = objs[i]
                copies[i] = sg.addGeometryObject(
                    pin.GeometryObject(
                        o.name + "/mesh", o.parentJoint, o.parentFrame, o.placement, o.geometry
                    )
                )
                self.leader.append(i)
            return copies[i]

        self.members: list[list[int]] = []
        self.owner: list[int] = []
        self.mesh_pairs: list[tuple[int, int]] = []
        keys: dict[tuple, int] = {}
        if pairs is None:
            pairs = [(cp.first, cp.second) for cp in geometry.collisionPairs]
        obj_of = self.obj_of
        for k, (a, b) in enumerate(pairs):
            A, B = obj_of[a], obj_of[b]
            if A == B or (mesh_pairs and (min(a, b), max(a, b)) in mesh_pairs):
                key: tuple = ("mesh", k)
                A, B = copy(a), copy(b)
                self.mesh_pairs.append((a, b))
            else:
                key = (A, B) if A < B else (B, A)
            if key not in keys:
                keys[key] = len(self.members)
                self.members.append([])
                sg.addCollisionPair(pin.CollisionPair(A, B))
            self.owner.append(keys[key])
            self.members[keys[key]].append(k)
        self.mesh_copies = copies
        self.geometry = sg


def _arm_groups(source: pin.GeometryModel, ids) -> list[list[int]]:
    """``ids`` (objects of ``source``) by joint: one group per joint (:data:`GROUP_BY_JOINT`),
    else one per object."""
    if not GROUP_BY_JOINT:
        return [[i] for i in ids]
    by_joint: dict[int, list[int]] = {}
    for i in ids:
        by_joint.setdefault(int(source.geometryObjects[i].parentJoint), []).append(i)
    return list(by_joint.values())


def mesh_only_pairs(model: pin.Model, source: pin.GeometryModel) -> frozenset:
    """The self pairs (object indices of ``source``, smaller first) whose screen objects (the
    hulls of their joints' objects, :class:`HullScreen`) touch at more than
    :data:`FALSE_CONTACT_LIMIT` of 32 quasi-random self-collision-free postures (every
    contact there is a false one): :class:`HullScreen` checks them mesh to mesh. Cached per
    model and collision model."""
    return _MESH_ONLY.fetch(
        (model, source), lambda: _mesh_only_pairs(model, source), (GROUP_BY_JOINT,)
    )


_MESH_ONLY = IdentityCache(HULL_MODELS)


def _mesh_only_pairs(model: pin.Model, source: pin.GeometryModel) -> frozenset:
    pairs = non_adjacent_pairs(model, source)
    if not pairs:
        return frozenset()
    mesh = source.copy()
    mesh.removeAllCollisionPairs()
    for cp in pairs:
        mesh.addCollisionPair(cp)
    sm = ScreenModel(
        mesh,
        _arm_groups(source, range(source.ngeoms)),
        arm_hull_of(source),
        arm_group_hull(source),
    )
    hulls = sm.geometry
    md, hd = pin.GeometryData(mesh), pin.GeometryData(hulls)
    n = hulls.ngeoms
    hd.setSecurityMargins(hulls, np.full((n, n), HULL_MARGIN), True, False)
    exact = pin.BroadPhaseManager_NaiveCollisionManager(model, mesh, md)
    data = model.createData()
    touch = np.zeros(len(sm.members))
    results = hd.collisionResults
    free = 0
    for q in _sample_postures(model, 256):
        if pin.computeCollisions(model, data, exact, q, True):
            continue  # a posture in self-collision: no plan stays there
        free += 1
        pin.computeCollisions(model, data, hulls, hd, q, False)
        touch += [r.isCollision() for r in results]
        if free == 32:
            break
    found: set[tuple[int, int]] = set()
    for s in np.flatnonzero(touch > FALSE_CONTACT_LIMIT * max(free, 1)):
        for k in sm.members[int(s)]:
            a, b = pairs[k].first, pairs[k].second
            found.add((min(a, b), max(a, b)))
    return frozenset(found)


def build_screen_model(
    model: pin.Model,
    geometry: pin.GeometryModel,
    source: pin.GeometryModel,
    ids: Sequence[int],
    groups: Sequence[Sequence[int]] = (),
    pairs: Sequence[tuple[int, int]] | None = None,
) -> ScreenModel:
    """The screen geometry of :class:`HullScreen` for ``geometry`` (its arguments): read-only
    once built, so one can serve every screen of the same geometry (each copies its objects)."""
    ids = list(ids)
    arm_hull = arm_hull_of(source)
    own = set(ids)
    objs = geometry.geometryObjects

    def hull_of(i: int):
        return arm_hull(i) if i in own else objs[i].geometry

    arm_group = arm_group_hull(source)

    def world_points(i: int):
        return shape_points(objs[i].geometry)

    def group_hull(members: list[int]):
        if all(i in own for i in members):
            return arm_group(members)
        return hull_of_group(geometry, members, world_points)

    return ScreenModel(
        geometry,
        _arm_groups(source, ids) + [list(g) for g in groups],
        hull_of,
        group_hull,
        mesh_only_pairs(model, source),
        pairs,
    )
