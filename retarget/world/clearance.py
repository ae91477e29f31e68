"""Postures of a motion proven free by pair clearances, so that only the rest are checked.

A check along a motion visits the postures of a grid on which no arm point moves more than
``max_step`` [m] between neighbours (:meth:`CollisionWorld.any_collision` walks the
configuration-free grid of :func:`.motion.substeps`). Most of them are far from any contact,
and one distance can vouch for many: a pair of objects (A, B) at distance d at one
posture cannot come within ``margin`` of each other at a later posture of the same straight
joint-space segment while their relative displacement stays below d - margin. Two bounds on
that displacement between grid postures a < b:

- the grid's: (b - a) max_step when B is fixed in the world (the world is at rest during the
  walk), 2 (b - a) max_step when both move (each moves at most max_step a grid interval);
- the chain's (configuration-free, :func:`.motion.joint_reach_weights` restricted to the
  joints between A and B): in the frame of their deepest common ancestor joint C only the
  joints below C on the way to A or to B move them, a revolute joint j by at most
  (reach of the object from j) |Δq_j| and a prismatic one by |Δq_j|, so over fraction
  (f_b - f_a) of the segment q0 -> q1 the displacement is at most (f_b - f_a) Σ_j V_j |Δq_j|
  (a point of the Panda's hand seen from its forearm moves with the wrist joints only).

The displacement is at most the smaller, so the pair is due again at the first grid posture
where both reach d - margin; at the postures before it the pair is free. :class:`ClearanceWalk`
walks a segment's grid from posture to posture where some pair is due, computes the due
pairs' distances (coal, through ``pinocchio.computeDistance``; pairs due within
:data:`REFRESH` postures are refreshed with them, so fewer postures are visited), and runs the
full check at a posture only when a due pair is within ``margin``. Every grid posture is
either visited or proven free, and the walk goes in order: its answer is the first grid
posture in contact, as the dense check's, at a fraction of the work (the Panda's RRT-Connect
transit round the shelf of ``benchmarks/transit_speed.py``: about 1400 grid postures, some
180 visited, 600 pair distances).

Only on arms of 1-dof revolute and prismatic joints (the chain bound's premise); others, and
a world without a screen (meshes checked directly: a mesh distance costs more than it saves),
keep the dense walk.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Callable, Sequence
from heapq import heappop, heappush

import numpy as np
import pinocchio as pin

from retarget.identity_cache import IdentityCache
from retarget.lie import difference
from retarget.world.motion import bounding_sphere, chain_reach, joint_offsets

__all__ = ["REFRESH", "ClearanceWalk"]

#: Pairs due within this many grid postures of a visit are refreshed with it.
REFRESH = 4

#: [m] Taken off every distance before it vouches for anything: coal's GJK distance is exact
#: to about 1e-6 m; this is ten times that.
DISTANCE_SLACK = 1e-5


class ClearanceWalk:
    """The walk of the module doc over ``geometry``'s pairs (objects on ``model``'s joints or
    fixed in the world, joint 0), whose collision test is distance < ``margin`` [m] (the
    screen's security margin). Holds its own ``pinocchio.Data``. ``shared``: an object that
    stands for ``geometry``'s structure (its objects' shapes, joints and placements on them,
    its pairs), e.g. the screen model a world copied it from: the pair tables are cached by
    its identity, so the worlds of one scene build them once."""

    def __init__(
        self,
        model: pin.Model,
        geometry: pin.GeometryModel,
        geometry_data: pin.GeometryData,
        margin: float,
        shared: object | None = None,
    ):
        self.model, self.geometry, self.geometry_data = model, geometry, geometry_data
        self.data = model.createData()
        self.margin = float(margin) + DISTANCE_SLACK
        if shared is None:
            self._V, self._movers = _pair_tables(model, geometry)
        else:
            self._V, self._movers = _TABLES.fetch(
                (model, shared), lambda: _pair_tables(model, geometry)
            )
        self.visits = 0  # grid postures visited, over all walks

    def walk(
        self,
        q0: np.ndarray,
        q1: np.ndarray,
        fractions: np.ndarray,
        postures: np.ndarray,
        max_step: float,
        active: Sequence[int],
        check: Callable[[np.ndarray], bool],
    ) -> int | None:
        """The index into ``fractions`` (the grid of the segment q0 -> q1, in (0, 1), without
        its end; no arm point moves more than ``max_step`` [m] between neighbours) of a grid
        posture in contact, or None when none is: ``postures`` (the grid's configurations,
        (n, nq)), ``active`` the pairs to watch (indices of ``geometry``'s: those active with
        the world at rest for the walk), ``check(q)`` the full check of one posture (True:
        contact), run where a due pair is within the margin. Adds the grid postures visited
        to :attr:`visits`."""
        n = len(fractions)
        if n == 0 or not len(active):
            return None
        act = list(active)
        rate = (self._V[act] @ np.abs(difference(self.model, q0, q1))).tolist()
        grid = (self._movers[act] * float(max_step)).tolist()
        fr: list[float] = fractions.tolist()
        # due[b]: the pairs (positions in act) next due at grid posture b, b in heap (n: not
        # in the segment); buckets made as pairs land in them, not one a posture (a long
        # segment's thousand lists would each cost an allocation, and the collector's time).
        due: dict[int, list[int]] = {}
        heap: list[int] = []
        distance, place = pin.computeDistance, pin.updateGeometryPlacements
        model, data, g, gd, margin = (
            self.model,
            self.data,
            self.geometry,
            self.geometry_data,
            self.margin,
        )
        a, f_a, q = -1, 0.0, q0  # the segment's start: its row, checked by the caller
        now = list(range(len(act)))
        while True:
            place(model, data, g, gd, q)
            self.visits += a >= 0  # the row at the start is the caller's
            for b in range(a + 1, min(a + REFRESH, n - 1) + 1):  # due soon: refreshed now
                soon = due.pop(b, None)
                if soon:
                    now += soon
            contact = False
            for p in now:
                d = distance(g, gd, act[p]).min_distance - margin
                if d <= 0.0:
                    contact = True
                    b = a + 1
                else:
                    r = rate[p]
                    # The first grid posture where the chain bound reaches d, and the grid's.
                    by_chain = bisect_left(fr, f_a + d / r) if r > 0.0 else n
                    b = min(max(by_chain, a + max(1, math.ceil(d / grid[p]))), n)
                bucket = due.get(b)
                if bucket is None:
                    due[b] = [p]
                    heappush(heap, b)
                else:
                    bucket.append(p)
            if contact and a >= 0 and check(q):
                return a
            while True:  # the nearest bucket still held (one emptied by a refresh is gone)
                a = heappop(heap)
                now = due.pop(a, None)
                if now:
                    break
            if a >= n:
                return None
            f_a, q = fr[a], postures[a]


def _pair_tables(model: pin.Model, geometry: pin.GeometryModel) -> tuple[np.ndarray, np.ndarray]:
    """((pairs, nv) the chain bound's weights V per pair, (pairs,) how many of the pair's
    objects move: 1 or 2, the grid bound's factor). Read-only."""
    objs = geometry.geometryObjects
    offset = joint_offsets(model)
    chains = [_chain_weights(model, offset, go) for go in objs]
    ancestors = [set(_ancestors(model, int(go.parentJoint))) for go in objs]
    pairs = [(cp.first, cp.second) for cp in geometry.collisionPairs]
    V = np.zeros((len(pairs), model.nv))
    movers = np.empty(len(pairs))
    col_of = [model.joints[j].idx_v for j in range(1, model.njoints)]
    for k, (a, b) in enumerate(pairs):
        common = max(ancestors[a] & ancestors[b])
        for j in (ancestors[a] | ancestors[b]) - set(_ancestors(model, common)):
            V[k, col_of[j - 1]] = chains[a][j] + chains[b][j]
        movers[k] = 2.0 if objs[a].parentJoint != 0 and objs[b].parentJoint != 0 else 1.0
    V.setflags(write=False)
    movers.setflags(write=False)
    return V, movers


#: Pair tables by (model, the object standing for the geometry's structure).
_TABLES = IdentityCache(16)


def _ancestors(model: pin.Model, j: int) -> list[int]:
    """``j`` and every joint above it, down to the universe (0)."""
    out = [j]
    while j > 0:
        j = int(model.parents[j])
        out.append(j)
    return out


def _chain_weights(model: pin.Model, offset: np.ndarray, go: pin.GeometryObject) -> np.ndarray:
    """(njoints,) [m/rad, or 1 for prismatic] how far a point of ``go`` moves per unit turn of
    each joint above it (its bounding sphere's reach from the joint); 0 elsewhere and for an
    object in the world (joint 0)."""
    c, rho = bounding_sphere(go)
    return chain_reach(model, offset, int(go.parentJoint), float(np.linalg.norm(c)) + rho)
