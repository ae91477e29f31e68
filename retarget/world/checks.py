"""Checks of a :class:`~retarget.world.CollisionWorld`: one posture, and motions.

Motions are checked, not only their ends: between consecutive configurations the check steps
so that no point of the arm moves more than ``max_step`` [m] between checks, by the bound of
:mod:`retarget.world.motion`. :meth:`ChecksMixin.first_collision` finds the first contact in
order; :meth:`ChecksMixin.any_collision` a contact anywhere, coarse to fine, walking by pair
clearances (:mod:`retarget.world.clearance`) where it can. The arm's fixed geometry (the base
link) is checked against the world once per world (:attr:`ChecksMixin.fixed_contacts`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from retarget.collision import HULL_MARGIN
from retarget.lie import interpolate
from retarget.world.clearance import ClearanceWalk
from retarget.world.motion import MotionBound
from retarget.world.state import Follow, StateLike, WorldState

__all__ = ["CLEARANCE", "ChecksMixin", "CollisionHit"]

#: Switch for :meth:`CollisionWorld.any_collision`'s walk by pair clearances
#: (:mod:`retarget.world.clearance`; off: every grid posture checked, the same answers).
CLEARANCE = True

#: Levels of the coarse pass of :meth:`CollisionWorld.any_collision` (1/2 ... 1/16).
_COARSE_LEVELS = 16
_DYADIC = tuple(
    (2 * k + 1) / 2**lev for lev in range(1, 5) for k in range(2 ** (lev - 1))
)  # 1/2, 1/4, 3/4, 1/8, ..., 15/16
_DYADIC_ARRAY = np.array(_DYADIC)


def _bit_reversed(n: int) -> list[int]:
    """0..n-1 in coarse-to-fine order (the midpoint first, then the quarter points, ...)."""
    if n <= 0:
        return []
    bits = max(1, (n - 1).bit_length())
    k = np.arange(n, dtype=np.int64)
    keys = np.zeros(n, np.int64)
    for b in range(bits):  # the bits of k, reversed
        keys |= ((k >> b) & 1) << (bits - 1 - b)
    return np.argsort(keys, kind="stable").tolist()


@dataclass(frozen=True)
class CollisionHit:
    """A collision found along a motion.

    ``row``: the index of the row of the checked sequence at (``fraction`` 0) or after which
    (``fraction`` in (0, 1), on the way to row + 1) the first contact was sampled; ``bodies``
    the first colliding pair (arm geometry, other body); ``pairs`` every pair in contact there;
    ``q`` the configuration.
    """

    row: int
    fraction: float
    bodies: tuple[str, str]
    pairs: tuple[tuple[str, str], ...]
    q: np.ndarray = field(repr=False)

    def describe(self) -> str:
        return ", ".join(f"{a} / {b}" for a, b in self.pairs[:3]) + " in contact"


class ChecksMixin:
    """:class:`~retarget.world.CollisionWorld`'s checks of postures and motions (its
    ``_check`` / ``_check_placed``, the exact model's broad phase ``_manager``, the motion
    ``bound``, the screen and the layout's pairs)."""

    @property
    def fixed_contacts(self) -> tuple[tuple[str, str], ...]:
        """The pairs (arm base geometry, world geometry) in contact with the world at rest:
        the geometry on no joint (the base link) never moves, so this is checked once per
        world. Any such pair makes every motion collide (:meth:`first_collision` and
        :meth:`any_collision` report it at row 0); :meth:`in_collision` and
        :meth:`contacts` check one posture's moving geometry only."""
        if self._fixed_contacts is None:
            self._fixed_contacts = self._fixed_pairs_at_rest()
        return self._fixed_contacts

    def _fixed_pairs_at_rest(self) -> tuple[tuple[str, str], ...]:
        """The base pairs in contact with the world at rest, pair by pair."""
        if not self._fixed_pairs:
            return ()
        self.set_state(WorldState())
        g, gd = self.geometry, self.geometry_data
        pin.updateGeometryPlacements(self.model, self.data, g, gd, pin.neutral(self.model))
        names = [o.name for o in g.geometryObjects]
        out = []
        for k, _ in self._fixed_pairs:
            if pin.computeCollision(g, gd, k):
                cp = g.collisionPairs[k]
                out.append((names[cp.first], names[cp.second]))
        return tuple(out)

    def _fixed_hit(self, Q: np.ndarray) -> CollisionHit | None:
        pairs = self.fixed_contacts
        if not pairs:
            return None
        return CollisionHit(0, 0.0, pairs[0], pairs, np.array(Q[0]))

    def in_collision(self, q: np.ndarray, state: WorldState | None = None) -> bool:
        """True when ``q`` (nq,) puts two bodies in contact (``state``: None keeps the
        current one)."""
        if state is not None:
            self.set_state(state)
        if not self.available:
            return False
        return bool(self._check(q))

    def contacts(self, q: np.ndarray, state: WorldState | None = None) -> list[tuple[str, str]]:
        """Every pair in contact at ``q`` (names; arm geometry first), in pair order."""
        if state is not None:
            self.set_state(state)
        if not self.available:
            return []
        g, gd = self.geometry, self.geometry_data
        # The broad phase collects the active pairs whose boxes overlap (pinocchio's
        # CollisionCallBackCollect runs no narrow phase); each of those is then tested on its
        # own: every pair in contact, as pair by pair over all pairs, in pair order.
        if self._collect is None:
            self._collect = pin.CollisionCallBackCollect(g, gd)
            self._names = [o.name for o in g.geometryObjects]
        cb = self._collect
        pin.computeCollisions(self.model, self.data, self._manager, cb, q)
        names, active, pairs = self._names, gd.activeCollisionPairs, g.collisionPairs
        out = []
        for k in sorted(cb.pair_indexes):
            if active[k] and pin.computeCollision(g, gd, k):
                cp = pairs[k]
                out.append((names[cp.first], names[cp.second]))
        return out

    def first_collision(
        self,
        Q: np.ndarray,
        state: StateLike = None,
        *,
        max_step: float | None = None,
    ) -> CollisionHit | None:
        """The first contact along the motion through the rows of ``Q`` (N, nq), checked at
        each row and between rows so that no arm point moves more than ``max_step`` [m]
        (default the world's; bound of :class:`retarget.world.motion.MotionBound`).
        ``state``: a :class:`WorldState`, or a function of the configuration giving one
        (:meth:`follower`: the fixture following the hand), or None (at rest, no grasp)."""
        Q = np.asarray(Q, float)
        if not self.available or len(Q) == 0:
            return None
        fixed = self._fixed_hit(Q)
        if fixed is not None:
            return fixed
        step = self.max_step if max_step is None else float(max_step)
        fn = state if callable(state) else None
        if fn is None:
            self.set_state(state)
        bound = getattr(fn, "bound", None) or self.bound
        fast: Follow | None = getattr(fn, "follow", None)
        if fast is None:
            hit, moved, after = self._state_hit(fn)
        else:
            hit, moved, after = self._follow_hit(fast)
        try:
            return self._first_hit(Q, bound, step, hit)
        finally:
            self._activate(moved, False)
            if after is not None:  # both models leave with the body at its last sample
                after()

    def _state_hit(self, fn: Callable[[np.ndarray], WorldState] | None):
        """(hit(q), the base pairs switched on, None) for :meth:`first_collision` with the
        state fixed (``fn`` None) or given by a caller's function ``fn`` (any body may move)."""
        moved: list[int] = []  # base pairs switched on while a body moves
        check = self._check
        if fn is not None:  # a state function of the caller's: any body may move
            moved = [k for k, e in self._fixed_pairs if e.body is not None]
            self._activate(moved, True)

        def hit(q: np.ndarray) -> bool:
            if fn is not None:
                self.set_state(fn(q))
            return bool(check(q))

        return hit, moved, None

    def _follow_hit(self, fast: Follow):
        """(hit(q), the base pairs switched on, a function placing the exact model's objects of
        the moved body or None) for :meth:`first_collision` with one of this world's state
        functions: one FK a sample, shared by the state and the check; no WorldState objects."""
        model, data = self.model, self.data
        moved: list[int] = []  # base pairs switched on while a body moves
        tool = self.robot.tool_frame_id
        placing = self._placing_first.get(fast.body, []) if fast.body else []
        # the exact model's objects of the body, moved only when the exact stage runs
        lazy = self._placing_exact.get(fast.body, []) if fast.body else []
        pose, grasp = fast.pose, fast.grasping
        self.set_state(WorldState(grasping=bool(grasp) if not callable(grasp) else False))
        if placing:
            self._state = None  # the body leaves its state's pose: re-placed next time
            self._displaced = self._displaced | {fast.body}
            moved = [k for k, e in self._fixed_pairs if e.body == fast.body]
            self._activate(moved, True)
        placed = self._check_placed
        fk, frame = pin.forwardKinematics, pin.updateFramePlacement
        at: list[pin.SE3 | None] = [None]  # the body's pose at the current sample

        def place_exact() -> None:
            B = at[0]
            if B is None:
                return
            for obj, local in lazy:
                obj.placement = B * local

        before_exact = place_exact if lazy else None

        def hit(q: np.ndarray) -> bool:
            fk(model, data, q)
            M = frame(model, data, tool)
            if callable(grasp):
                on = grasp(M)
                if on != self._grasping:
                    self._switch_grasp(on)
            if placing:
                B = at[0] = pose(M)
                for obj, local in placing:
                    obj.placement = B * local
            return bool(placed(before_exact))

        return hit, moved, before_exact

    def _first_hit(
        self, Q: np.ndarray, bound: MotionBound, step: float, hit: Callable[[np.ndarray], bool]
    ) -> CollisionHit | None:
        """The walk of :meth:`first_collision` along ``Q`` with the sample test ``hit``."""
        model = self.model

        def report(row: int, frac: float, q: np.ndarray) -> CollisionHit:
            pairs = tuple(self.contacts(q))
            if not pairs:  # the broad phase and the narrow phase disagree at the margin
                pairs = (("?", "?"),)
            return CollisionHit(row, frac, pairs[0], pairs, np.array(q))

        self.last_samples, self._proven = 1, 0
        if hit(Q[0]):
            return report(0, 0.0, Q[0])
        for i, fr in enumerate(bound.path_fractions(Q, step)):
            q1 = Q[i + 1]
            last = len(fr) - 1
            inner = interpolate(model, Q[i], q1, fr[:-1])
            for k, f in enumerate(fr):
                q = q1 if k == last else inner[k]
                self.last_samples += 1
                if hit(q):
                    return report(i if k < last else i + 1, float(f) if k < last else 0.0, q)
        return None

    @property
    def last_checked(self) -> int:
        """Of the :attr:`last_samples` configurations the last check along a motion covered,
        those at which a check or a distance ran; the rest were proven free by pair
        clearances (:mod:`retarget.world.clearance`)."""
        return self.last_samples - self._proven

    def samples(self, Q: np.ndarray, *, max_step: float | None = None, state=None) -> int:
        """How many configurations :meth:`first_collision` checks along ``Q`` (N, nq)."""
        Q = np.asarray(Q, float)
        bound = getattr(state, "bound", None) or self.bound
        step = self.max_step if max_step is None else float(max_step)
        return 1 + sum(len(fr) for fr in bound.path_fractions(Q, step))

    def any_collision(
        self, Q: np.ndarray, state: WorldState | None = None, *, max_step: float | None = None
    ) -> CollisionHit | None:
        """A contact anywhere along the motion through the rows of ``Q`` (N, nq), or None,
        ``state`` fixed. Coarse to fine, so that a motion that collides over a stretch is
        found after a few checks: the rows; then, on a long segment, 15 dyadic postures 1/2,
        1/4, 3/4, ... 15/16; then each segment's interior on a grid where no arm point moves
        more than ``max_step`` between neighbours. With the two-stage check on an arm of
        1-dof joints, that grid is the configuration-free one (:func:`.motion.substeps`),
        walked in order by pair clearances (:class:`~retarget.world.clearance.ClearanceWalk`:
        a posture that distances prove free is not checked; :attr:`last_checked` counts
        those that were); otherwise it is :meth:`first_collision`'s, checked in bit-reversed
        order. The hit is *a* contact, not the first."""
        Q = np.asarray(Q, float)
        if not self.available or len(Q) == 0:
            return None
        fixed = self._fixed_hit(Q)
        if fixed is not None:
            return fixed
        step = self.max_step if max_step is None else float(max_step)
        self.set_state(state)
        model, bound, check = self.model, self.bound, self._check
        self.last_samples, self._proven = 0, 0
        for i, q in enumerate(Q):  # the rows first
            self.last_samples += 1
            if check(q):
                pairs = tuple(self.contacts(q)) or (("?", "?"),)
                return CollisionHit(i, 0.0, pairs[0], pairs, np.array(q))
        # A coarse dyadic pass (1/2, 1/4, 3/4, ... 15/16) over the long segments, before the
        # motion bound's grid is built: a motion that collides over a stretch is found here.
        _, free, n_free = bound.free_steps(Q, step)
        for i in range(len(Q) - 1):
            if float(free[i]) <= _COARSE_LEVELS * step:
                continue
            dyadic = interpolate(model, Q[i], Q[i + 1], _DYADIC_ARRAY)
            for f, q in zip(_DYADIC, dyadic, strict=True):
                self.last_samples += 1
                if check(q):
                    pairs = tuple(self.contacts(q)) or (("?", "?"),)
                    return CollisionHit(i, f, pairs[0], pairs, np.array(q))
        # Then every segment's interior. Walked by pair clearances where the arm allows it, on
        # the configuration-free grid (each interval within max_step for every point): the
        # walk visits few of its postures, so the motion bound's tighter grid (a few FK
        # evaluations a piece) would cost more than it saves.
        walk = self._clearance()
        if walk is not None:
            active = self.screen.active_pairs()
            for i, n in enumerate(n_free.tolist()):
                if n < 2:
                    continue
                inner = np.arange(1, n) / n
                qs = interpolate(model, Q[i], Q[i + 1], inner)
                visits = walk.visits
                k = walk.walk(Q[i], Q[i + 1], inner, qs, step, active, check)
                seen = n - 1 if k is None else k + 1
                self.last_samples += seen
                self._proven += seen - (walk.visits - visits)
                if k is not None:
                    pairs = tuple(self.contacts(qs[k])) or (("?", "?"),)
                    return CollisionHit(i, float(inner[k]), pairs[0], pairs, np.array(qs[k]))
            return None
        todo = []  # per segment: its index, fractions and postures, coarse to fine
        for i, fr in enumerate(bound.path_fractions(Q, step)):
            order = _bit_reversed(len(fr) - 1)
            fr = fr[:-1][order]
            todo.append((i, fr.tolist(), interpolate(model, Q[i], Q[i + 1], fr)))
        for i, f, q in ((i, f, q) for i, fs, qs in todo for f, q in zip(fs, qs, strict=True)):
            self.last_samples += 1
            if check(q):
                pairs = tuple(self.contacts(q)) or (("?", "?"),)
                return CollisionHit(i, f, pairs[0], pairs, np.array(q))
        return None

    def _clearance(self) -> ClearanceWalk | None:
        """The screen's :class:`~retarget.world.clearance.ClearanceWalk` (built on first use),
        or None: no screen, joints other than 1-dof revolute / prismatic, or
        :data:`CLEARANCE` off."""
        if self._walk is None:
            ok = CLEARANCE and self.screen is not None and self.bound.exact
            self._walk = (
                ClearanceWalk(
                    self.model,
                    self.screen.geometry,
                    self.screen.geometry_data,
                    HULL_MARGIN,
                    self._layout.screen_model,
                )
                if ok
                else False
            )
        return self._walk or None

    def motion_free(self, q0, q1, state: WorldState | None = None) -> bool:
        """True when the straight joint-space motion ``q0`` → ``q1`` touches nothing."""
        return self.any_collision(np.array([q0, q1]), state) is None
