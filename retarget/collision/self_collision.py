"""Self-collision of the robot, through Pinocchio's collision model and coal.

Checks go through coal's naive broad phase (``pinocchio.BroadPhaseManager_NaiveCollisionManager``):
about 9 µs a configuration for the Panda's 75 mesh pairs, against 18 µs with the dynamic AABB tree
and 33 µs pair by pair (the same answers: a broad phase only skips pairs whose boxes are apart),
and through the two-stage :class:`~retarget.collision.screen.HullScreen` where it pays.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from retarget.collision.exact import exact_check
from retarget.collision.pairs import non_adjacent_pairs
from retarget.collision.screen import HullScreen, make_screen
from robots import Robot

__all__ = ["SelfCollisionChecker"]


class SelfCollisionChecker:
    """Answers whether a configuration puts two (non-adjacent) bodies of the robot in contact.

    ``robot`` needs ``model`` and ``collision_model`` (None: every check answers False and
    :attr:`available` is False). Holds its own ``pinocchio.Data`` / ``GeometryData``: one
    checker per thread.
    """

    def __init__(self, robot: Robot):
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
