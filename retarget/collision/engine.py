"""Self-collision of the robot, through Pinocchio's collision model and coal.

The robot's collision pairs are used as loaded (``robots`` already drops the pairs on the same
or adjacent joints and those touching at home, an SRDF's "adjacent" and "default"); pairs on the
same or adjacent joints are dropped again here, on a copy, for models built elsewhere. Checks go
through coal's naive broad phase (``pinocchio.BroadPhaseManager_NaiveCollisionManager``): about
9 µs a configuration for the Panda's 75 mesh pairs, against 18 µs with the dynamic AABB tree and
33 µs pair by pair (the same answers: a broad phase only skips pairs whose boxes are apart).

:class:`HullScreen` makes such a check cheaper with the same answer: first a smaller model
in which the arm's objects on each joint are one convex hull (GJK on a convex shape is cheaper
than a BVH traversal, and fewer objects make a cheaper broad phase: the Panda's 17 objects are
8) and a fixture body's shapes one hull, then, only where that model reports a contact, the
meshes themselves. A hull contains what it screens, so hull-free means mesh-free; a contact of
the hulls is decided by the meshes, so the answer is the mesh answer at every configuration.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.identity_cache import IdentityCache

__all__ = [
    "HULL_MARGIN",
    "HullScreen",
    "SelfCollisionChecker",
    "broad_phase",
    "build_screen_model",
    "convex_hull",
    "exact_check",
    "make_screen",
    "mesh_only_pairs",
    "non_adjacent_pairs",
    "screen_pays",
]

#: Security margin [m] of the hull stage: hulls closer than this count as touching, so that
#: GJK's tolerance at a grazing hull can never hide a contact of the meshes inside it.
HULL_MARGIN = 1e-4

#: Switch for the two-stage check (:class:`HullScreen`) in :class:`SelfCollisionChecker` and
#: :class:`retarget.world.CollisionWorld` (off: the mesh check alone; the same answers).
TWO_STAGE = True

#: After a hull contact the meshes did not confirm, this many checks go straight to the meshes
#: (a cost heuristic: false contacts come in runs, e.g. the hand beside the drawer's front; it
#: changes no answer, both ways give the mesh answer).
_MESH_RUN = 8

#: A robot gets the two-stage check when its BVH meshes have at most this many vertices in
#: all: qhull builds their hulls once per process, about 1.2 µs a vertex (Panda's 1.2k: 5 ms;
#: so101's 199k would cost 0.34 s, more than a one-shot plan saves).
HULL_VERTEX_BUDGET = 25_000

#: A self pair whose hulls touch while the meshes do not at more than this fraction of
#: sampled postures (UR arms' base / upper arm, forearm / wrist 2: a fifth to a quarter) is
#: checked mesh to mesh in the screen too: screening it would send most checks to both stages.
FALSE_CONTACT_LIMIT = 0.1

#: The screen hulls the arm's objects on one joint together (one object a joint: fewer
#: objects for the broad phase, 17 -> 8 on the Panda, whose hand and 8 finger boxes share
#: its last joint). Off: one hull per mesh (round 4's screen). Either way the same answers.
GROUP_BY_JOINT = True

#: Hulls kept for this many collision models (a robot's), the oldest dropped first.
_HULL_MODELS = 16
_HULLS = IdentityCache(_HULL_MODELS)


def non_adjacent_pairs(model: pin.Model, geometry: pin.GeometryModel) -> list:
    """The collision pairs of ``geometry`` whose bodies hang on joints that are neither the
    same nor parent and child (cached per model and geometry: a world is built per plan)."""
    pairs = _PAIRS.fetch(
        (model, geometry),
        lambda: tuple(_non_adjacent_pairs(model, geometry)),
        (len(geometry.collisionPairs),),
    )
    return list(pairs)


_PAIRS = IdentityCache(16)


def _non_adjacent_pairs(model: pin.Model, geometry: pin.GeometryModel) -> list:
    keep = []
    for cp in geometry.collisionPairs:
        ja = geometry.geometryObjects[cp.first].parentJoint
        jb = geometry.geometryObjects[cp.second].parentJoint
        if ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
            continue
        keep.append(cp)
    return keep


def _hull_entry(source: pin.GeometryModel) -> tuple[Any, dict]:
    """The cache entry of ``source``: (the model, {object index or key: value})."""
    return _HULLS.fetch((source,), lambda: (source, {}))


def convex_hull(source: pin.GeometryModel, index: int):
    """The convex hull (``coal.ConvexBase``, by qhull) of the BVH mesh of ``source``'s
    geometry object ``index``, in the mesh's frame, cached per model (the last
    :data:`_HULL_MODELS`); None when that geometry is not a BVH mesh, qhull finds no hull (a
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


def _bvh_vertices(source: pin.GeometryModel) -> int:
    """The vertices of ``source``'s BVH meshes, all told (cached with its hulls)."""
    cache = _hull_entry(source)[1]
    if "vertices" not in cache:
        cache["vertices"] = sum(
            int(go.geometry.num_vertices)
            for go in source.geometryObjects
            if type(go.geometry).__name__.startswith("BVHModel")
        )
    return cache["vertices"]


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
    import coal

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


class _ScreenModel:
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


def _group_hull(geometry: pin.GeometryModel, members: Sequence[int], points):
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


def _arm_group_hull(source: pin.GeometryModel):
    """group_hull(members) of :class:`_ScreenModel` for ``source``'s objects, cached with its
    hulls (a robot's groups are built once per process)."""
    cache, points = _hull_entry(source)[1], _arm_points(source)

    def group_hull(members: Sequence[int]):
        key = ("group", tuple(members))
        if key not in cache:
            cache[key] = _group_hull(source, members, points)
        kept, hull = cache[key]
        return list(kept), hull

    return group_hull


def _arm_groups(source: pin.GeometryModel, ids) -> list[list[int]]:
    """``ids`` (objects of ``source``) by joint: one group per joint (:data:`GROUP_BY_JOINT`),
    else one per object."""
    if not GROUP_BY_JOINT:
        return [[i] for i in ids]
    by_joint: dict[int, list[int]] = {}
    for i in ids:
        by_joint.setdefault(int(source.geometryObjects[i].parentJoint), []).append(i)
    return list(by_joint.values())


def _arm_points(source: pin.GeometryModel):
    """points(i) of :class:`_ScreenModel` for ``source``'s objects: a BVH mesh's hull
    vertices (:func:`convex_hull`), a shape's :func:`shape_points`, None otherwise."""

    def points(i: int) -> np.ndarray | None:
        geom = source.geometryObjects[i].geometry
        if type(geom).__name__.startswith("BVHModel"):
            hull = convex_hull(source, i)
            return None if hull is None else np.asarray(hull.points(), float).reshape(-1, 3)
        return shape_points(geom)

    return points


def _arm_hull_of(source: pin.GeometryModel):
    """hull_of(i) of :class:`_ScreenModel`: a mesh's hull, a shape itself."""

    def hull_of(i: int):
        geom = source.geometryObjects[i].geometry
        return convex_hull(source, i) if type(geom).__name__.startswith("BVHModel") else geom

    return hull_of


def mesh_only_pairs(model: pin.Model, source: pin.GeometryModel) -> frozenset:
    """The self pairs (object indices of ``source``, smaller first) whose screen objects (the
    hulls of their joints' objects, :class:`HullScreen`) touch at more than
    :data:`FALSE_CONTACT_LIMIT` of 32 quasi-random self-collision-free postures (every
    contact there is a false one): :class:`HullScreen` checks them mesh to mesh. Cached per
    model and collision model."""
    return _MESH_ONLY.fetch(
        (model, source), lambda: _mesh_only_pairs(model, source), (GROUP_BY_JOINT,)
    )


_MESH_ONLY = IdentityCache(_HULL_MODELS)


def _mesh_only_pairs(model: pin.Model, source: pin.GeometryModel) -> frozenset:
    pairs = non_adjacent_pairs(model, source)
    if not pairs:
        return frozenset()
    mesh = source.copy()
    mesh.removeAllCollisionPairs()
    for cp in pairs:
        mesh.addCollisionPair(cp)
    sm = _ScreenModel(
        mesh,
        _arm_groups(source, range(source.ngeoms)),
        _arm_hull_of(source),
        _arm_group_hull(source),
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


def screen_pays(source: pin.GeometryModel | None) -> bool:
    """Whether a :class:`HullScreen` pays for arm geometry ``source``: it has meshes, at most
    :data:`HULL_VERTEX_BUDGET` vertices of them, and :data:`TWO_STAGE` is on."""
    return source is not None and TWO_STAGE and _bvh_vertices(source) <= HULL_VERTEX_BUDGET


def make_screen(
    model,
    data,
    geometry,
    geometry_data,
    manager,
    source,
    ids,
    groups=(),
    pairs=None,
    screen_model: _ScreenModel | None = None,
):
    """A :class:`HullScreen` for the exact check given (arguments as its), or None when it
    would not pay (:func:`screen_pays`, or no hull in it)."""
    if not screen_pays(source):
        return None
    screen = HullScreen(
        model, data, geometry, geometry_data, manager, source, ids, groups, pairs, screen_model
    )
    return screen if screen.hulls else None


def build_screen_model(
    model: pin.Model,
    geometry: pin.GeometryModel,
    source: pin.GeometryModel,
    ids: Sequence[int],
    groups: Sequence[Sequence[int]] = (),
    pairs: Sequence[tuple[int, int]] | None = None,
) -> _ScreenModel:
    """The screen geometry of :class:`HullScreen` for ``geometry`` (its arguments): read-only
    once built, so one can serve every screen of the same geometry (each copies its objects)."""
    ids = list(ids)
    arm_hull = _arm_hull_of(source)
    own = set(ids)
    objs = geometry.geometryObjects

    def hull_of(i: int):
        return arm_hull(i) if i in own else objs[i].geometry

    arm_group = _arm_group_hull(source)

    def world_points(i: int):
        return shape_points(objs[i].geometry)

    def group_hull(members: list[int]):
        if all(i in own for i in members):
            return arm_group(members)
        return _group_hull(geometry, members, world_points)

    return _ScreenModel(
        geometry,
        _arm_groups(source, ids) + [list(g) for g in groups],
        hull_of,
        group_hull,
        mesh_only_pairs(model, source),
        pairs,
    )


class HullScreen:
    """A two-stage collision check with exactly the answer of a mesh check.

    ``geometry`` / ``geometry_data`` / ``manager``: the exact check (a naive broad phase over
    ``geometry``'s pairs). The screen is a smaller geometry model: the arm's objects ``ids``
    (of ``source``, the model they were copied from, at the same indices) as one convex hull
    per joint (the hull of that joint's mesh hulls and shapes; :data:`GROUP_BY_JOINT`), each
    of ``groups`` (lists of other objects of ``geometry`` that move together, e.g. one fixture
    body's shapes) as one hull, every other object as it is. Its pairs: one per pair of screen
    objects that some pair of ``geometry`` joins, active while any of those is, each with a
    security margin of :data:`HULL_MARGIN` [m]; the self pairs of :func:`mesh_only_pairs`
    (their hulls touch at most free postures) are screened between mesh copies of their
    objects (:attr:`mesh_pairs`). :meth:`check` runs the screen (with the forward kinematics,
    into ``data``) and, only when it reports a contact, the exact check at the same
    placements (no second FK). Build it with :func:`make_screen`, which declines robots whose
    meshes are too big to hull cheaply.

    The answers are the exact check's: a screen object contains its members and has the same
    (or a larger) local bounding box, so a pair of screen objects apart means every pair of
    their members apart; a contact in the screen is decided by the meshes. Whoever moves an
    object of ``geometry`` (a fixture body) moves its screen object too
    (:meth:`objects_of`: the screen objects of given objects, with the object whose
    placement each shares), and switches pairs through :meth:`set_active`.
    ``check_placed(before_exact)`` calls ``before_exact()`` (when given) just before the exact
    stage runs, for a caller that moves the exact model's objects only when they are needed.
    """

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        geometry: pin.GeometryModel,
        geometry_data: pin.GeometryData,
        manager,
        source: pin.GeometryModel,
        ids: Sequence[int],
        groups: Sequence[Sequence[int]] = (),
        pairs: Sequence[tuple[int, int]] | None = None,
        screen_model: _ScreenModel | None = None,
    ):
        if screen_model is None:
            sm = build_screen_model(model, geometry, source, ids, groups, pairs)
            hg = sm.geometry
        else:  # built before for this same geometry: its objects copied, the rest shared
            sm = screen_model
            hg = sm.geometry.copy()
        self.hulls = sm.hulls  # screen objects that hull meshes (0: nothing to gain)
        self.mesh_pairs = sm.mesh_pairs
        hd = pin.GeometryData(hg)
        self._model = sm
        self._fine = fine = list(geometry_data.activeCollisionPairs)
        # Per screen pair, how many of the pairs it screens are active (it is while any is).
        self._on = on = [0] * len(sm.members)
        for k, s in enumerate(sm.owner):
            on[s] += fine[k]
        active = hd.activeCollisionPairs
        for s, n_on in enumerate(self._on):
            active[s] = n_on > 0
        n = hg.ngeoms
        hd.setSecurityMargins(hg, np.full((n, n), HULL_MARGIN), True, False)
        self.geometry, self.geometry_data = hg, hd
        self._exact_data = geometry_data
        self.manager = pin.BroadPhaseManager_NaiveCollisionManager(model, hg, hd)
        self.hull_hits = 0  # screen contacts (configurations the meshes were asked about)
        self.false_hits = 0  # of those, the meshes found free
        upd = pin.updateGeometryPlacements
        hman = self.manager
        screen_collide = broad_phase(hman, hg, hd)
        # The mesh stage: exact_check's own (``exact_placed`` at data's current FK).
        mesh_check, exact_placed = exact_check(model, data, geometry, geometry_data, manager)
        run = [0]  # checks left to send straight to the meshes
        screen = self

        def screened(before_exact=None) -> bool:  # the screen placed: its test, then meshes
            hman.update(False)
            if not screen_collide():
                return False
            hit = exact_placed(before_exact)
            screen.hull_hits += 1
            if not hit:
                screen.false_hits += 1
                run[0] = _MESH_RUN
            return hit

        def check(q: np.ndarray) -> bool:
            if run[0]:
                run[0] -= 1
                return mesh_check(q)
            upd(model, data, hg, hd, q)  # the forward kinematics, and the screen placed
            return screened()

        def check_placed(before_exact=None) -> bool:  # data holds the configuration's FK
            if run[0]:
                run[0] -= 1
                return exact_placed(before_exact)
            upd(model, data, hg, hd)
            return screened(before_exact)

        self.check: Callable[[np.ndarray], bool] = check
        self.check_placed: Callable[..., bool] = check_placed

    def set_active(self, k: int, on: bool) -> None:
        """Switch pair ``k`` of the exact model, and its screen pair: active while any of
        the pairs it screens is."""
        self._exact_data.activeCollisionPairs[k] = on
        if self._fine[k] == on:
            return
        self._fine[k] = on
        s = self._model.owner[k]
        self._on[s] += 1 if on else -1
        self.geometry_data.activeCollisionPairs[s] = self._on[s] > 0

    def active_pairs(self) -> list[int]:
        """The screen pairs active now (indices of :attr:`geometry`'s)."""
        return [s for s, n_on in enumerate(self._on) if n_on > 0]

    def objects_of(self, ids: Sequence[int]) -> list[tuple[Any, int]]:
        """The screen objects holding the objects ``ids`` of the exact model (each once), with
        the object (of ``ids``' model) whose placement each takes: (GeometryObject, index)."""
        sm, objs = self._model, self.geometry.geometryObjects
        out, seen = [], set()
        for i in ids:
            for s in [sm.obj_of[i]] + ([sm.mesh_copies[i]] if i in sm.mesh_copies else []):
                if s not in seen:
                    seen.add(s)
                    out.append((objs[s], sm.leader[s]))
        return out


def broad_phase(manager, geometry: pin.GeometryModel, geometry_data: pin.GeometryData):
    """A function running ``manager``'s collision test at the placements it holds (after its
    ``update``), stopping at the first contact: what ``pinocchio.computeCollisions(manager,
    True)`` does, called as the manager's own ``collide`` with one reused callback. The module
    function resolves its argument among some fifty overloads (one per broad-phase type) on
    every call, about a tenth of a whole check's instructions. The manager's ``collide``
    resets the callback itself (coal calls its ``init``) and returns its verdict: no
    ``init()`` or ``collision`` read from Python, each a conversion of the callback to its
    base class through Boost.Python's type graph (about a thousand instructions)."""
    callback = pin.CollisionCallBackDefault(geometry, geometry_data, True)
    collide = manager.collide

    def run() -> bool:
        return collide(callback)

    return run


def exact_check(model, data, geometry, geometry_data, manager):
    """The one-stage (mesh) check as :class:`HullScreen`'s ``check`` / ``check_placed``."""
    upd = pin.updateGeometryPlacements
    collide = broad_phase(manager, geometry, geometry_data)

    def check(q: np.ndarray) -> bool:
        upd(model, data, geometry, geometry_data, q)
        manager.update(False)
        return collide()

    def check_placed(before_exact=None) -> bool:
        if before_exact is not None:
            before_exact()
        upd(model, data, geometry, geometry_data)
        manager.update(False)
        return collide()

    return check, check_placed


class SelfCollisionChecker:
    """Answers whether a configuration puts two (non-adjacent) bodies of the robot in contact.

    ``robot`` needs ``model`` and ``collision_model`` (None: every check answers False and
    :attr:`available` is False). Holds its own ``pinocchio.Data`` / ``GeometryData``: one
    checker per thread.
    """

    def __init__(self, robot):
        self.model: pin.Model = robot.model
        geometry = source = getattr(robot, "collision_model", None)
        self.available = geometry is not None and len(geometry.collisionPairs) > 0
        if not self.available:
            self.geometry = geometry
            return
        pairs = non_adjacent_pairs(self.model, geometry)
        if len(pairs) != len(geometry.collisionPairs):
            geometry = geometry.copy()
            geometry.removeAllCollisionPairs()
            for cp in pairs:
                geometry.addCollisionPair(cp)
        self.geometry = geometry
        self.available = len(pairs) > 0
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(geometry)
        self._manager = pin.BroadPhaseManager_NaiveCollisionManager(
            self.model, self.geometry, self.geometry_data
        )
        # The hulls are cached per the robot's model (a copy keeps its objects' indices).
        self.screen: HullScreen | None = make_screen(
            self.model,
            self.data,
            geometry,
            self.geometry_data,
            self._manager,
            source,
            range(geometry.ngeoms),
        )
        self._check = (
            self.screen.check
            if self.screen is not None
            else exact_check(self.model, self.data, geometry, self.geometry_data, self._manager)[0]
        )
        # Pair-by-pair checks (for the names) get their own GeometryData, built once.
        self._pair_data = pin.GeometryData(geometry)
        self._pair_names = [
            (geometry.geometryObjects[cp.first].name, geometry.geometryObjects[cp.second].name)
            for cp in geometry.collisionPairs
        ]

    def in_collision(self, q: np.ndarray) -> bool:
        """True when any pair collides at ``q`` (nq,)."""
        if not self.available:
            return False
        return bool(self._check(q))

    def colliding_pairs(self, q: np.ndarray) -> list[tuple[str, str]]:
        """The names of the geometry pairs in collision at ``q`` (pair by pair, slower)."""
        if not self.available:
            return []
        gd = self._pair_data
        pin.computeCollisions(self.model, self.data, self.geometry, gd, q, False)
        results = gd.collisionResults
        return [self._pair_names[k] for k, r in enumerate(results) if r.isCollision()]

    def first_collision(self, qs: np.ndarray) -> int | None:
        """Index of the first row of ``qs`` (N, nq) in collision, None if none is."""
        if not self.available:
            return None
        check = self._check
        for i, q in enumerate(qs):
            if check(q):
                return i
        return None
