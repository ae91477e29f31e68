"""What the world looks like at one moment, and how a world is put in that state.

A :class:`WorldState` holds the fixture's joint values (the drawer pulled out, the door swung),
the poses of bodies carried by the hand, and whether the grasp is on (the grasped part may
then touch the hand). :class:`StateMixin` places a :class:`~retarget.world.CollisionWorld`'s
fixture objects for a state (in the exact model and the screen's) and switches its grasp pairs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["Follow", "StateLike", "StateMixin", "WorldState"]


@dataclass(frozen=True)
class WorldState:
    """What the world looks like at one moment.

    ``fixture_q``: fixture joint values by name [m or rad] (missing joints: the fixture's
    initial values). ``body_poses``: base-frame (4, 4) poses that override bodies' poses (a
    free body carried by the hand). ``grasping``: the grasped part may touch the hand.
    """

    fixture_q: Mapping[str, float] | None = None
    body_poses: Mapping[str, np.ndarray] | None = None
    grasping: bool = False


StateLike = WorldState | Callable[[np.ndarray], WorldState] | None


@dataclass(frozen=True)
class Follow:
    """How a state function of a world (:meth:`CollisionWorld.follower`,
    :meth:`CollisionWorld.approach_state`) depends on the configuration, for the shared-FK
    path of :meth:`CollisionWorld.first_collision`: ``body`` the body it moves (None:
    none), ``pose`` its base-frame pose from the tool's (``pin.SE3`` -> ``pin.SE3``),
    ``grasping`` a bool or a function of the tool's pose. Carried as the function's
    ``follow`` attribute."""

    body: str | None
    pose: Callable[[pin.SE3], pin.SE3] | None
    grasping: bool | Callable[[pin.SE3], bool]


class StateMixin:
    """:class:`~retarget.world.CollisionWorld`'s state: the fixture's objects placed for a
    :class:`WorldState` and the grasp pairs switched. Reads the world's ``fixture``,
    ``screen``, ``geometry_data``, ``_by_body``, ``_rest``, ``_placing_objs`` and
    ``_grasp_pairs``; keeps ``_state``, ``_grasping`` and ``_displaced``."""

    def set_state(self, state: WorldState | None) -> None:
        """Place the fixture's bodies and switch the grasp pairs for ``state``."""
        state = state if state is not None else WorldState()
        if state is self._state:
            return
        self._place(state)
        if state.grasping != self._grasping or self._state is None:
            self._activate(self._grasp_pairs, not state.grasping)
            self._grasping = state.grasping
        self._state = state

    def _place(self, state: WorldState) -> None:
        if not self._by_body:
            return
        given = state.body_poses or {}
        if state.fixture_q and not given:
            poses = self.fixture.body_poses(dict(state.fixture_q))
            given = {b: poses[b] for b in self._by_body}
        if not given and not self._displaced:  # at rest, and already there
            return
        targets = given.keys() | self._displaced if self._displaced else given.keys()
        placing = self._placing_objs
        for body in targets:
            entries = placing.get(body)
            if entries is None:
                continue
            T = given.get(body)
            M = self._rest[body] if T is None else (T if isinstance(T, pin.SE3) else pin.SE3(T))
            for obj, local in entries:
                obj.placement = M * local
        self._displaced = {b for b in given if b in placing}

    def _activate(self, pairs: Sequence[int], on: bool) -> None:
        """Switch the collision pairs ``pairs`` (indices of :attr:`geometry`'s) in the exact
        model and the screen."""
        if self.screen is not None:
            for k in pairs:
                self.screen.set_active(k, on)
        else:
            active = self.geometry_data.activeCollisionPairs
            for k in pairs:
                active[k] = on

    def _switch_grasp(self, on: bool) -> None:
        self._activate(self._grasp_pairs, not on)
        self._grasping = on
        self._state = None
