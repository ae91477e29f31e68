"""The two-stage check (:class:`HullScreen`): the screen's hulls first, the meshes only where
those touch, with exactly the mesh check's answer.

A hull contains what it screens, so hull-free means mesh-free; a contact of the hulls is
decided by the meshes, so the answer is the mesh answer at every configuration.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.collision.exact import broad_phase, exact_check
from retarget.collision.hulls import bvh_vertices
from retarget.collision.screen_model import HULL_MARGIN, ScreenModel, build_screen_model

__all__ = ["HULL_VERTEX_BUDGET", "TWO_STAGE", "HullScreen", "make_screen", "screen_pays"]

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


def screen_pays(source: pin.GeometryModel | None) -> bool:
    """Whether a :class:`HullScreen` pays for arm geometry ``source``: it has meshes, at most
    :data:`HULL_VERTEX_BUDGET` vertices of them, and :data:`TWO_STAGE` is on."""
    return source is not None and TWO_STAGE and bvh_vertices(source) <= HULL_VERTEX_BUDGET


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
    screen_model: ScreenModel | None = None,
):
    """A :class:`HullScreen` for the exact check given (arguments as its), or None when it
    would not pay (:func:`screen_pays`, or no hull in it)."""
    if not screen_pays(source):
        return None
    screen = HullScreen(
        model, data, geometry, geometry_data, manager, source, ids, groups, pairs, screen_model
    )
    return screen if screen.hulls else None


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
        screen_model: ScreenModel | None = None,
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
