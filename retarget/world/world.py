"""The collision world: the arm's own geometry beside the fixture, its support and obstacles.

One ``pinocchio.GeometryModel`` holds the arm's collision geometry (``robot.collision_model``)
and, attached to the universe joint, coal geometry for every fixture shape (``fx.shapes``), the
fixture's support slab and every user :class:`~retarget.world.obstacles.Obstacle`. Its
collision pairs: the arm's non-adjacent self pairs (as :mod:`retarget.collision.engine` builds
them) and every moving arm geometry against every world geometry. Checks go through coal's
naive broad phase (faster than an AABB tree at this size), which honours
``GeometryData.activeCollisionPairs``.

What the world looks like at a moment is a :class:`WorldState`: the fixture's joint values
(the drawer pulled out, the door swung), the poses of bodies carried by the hand, and whether
the grasp is on — from the grasp waypoint on, the grasped part (the shapes of role "handle",
or the whole grasped body for a body grasp) may touch the hand's links (the geometry on the
tool frame's joint); nothing else may. :meth:`CollisionWorld.approach_state` turns the grasp
on in the approach's last few centimetres (the fingers, or a bare flange, closing in on the
handle), :meth:`CollisionWorld.follower` moves the grasped body with the hand.

Motions are checked, not only their ends: between consecutive configurations the check steps
so that no point of the arm moves more than ``max_step`` [m] (default 5 mm) between checks,
by the bound of :mod:`retarget.world.motion`. The arm's fixed geometry (the base link, on no
joint) is checked against the world once per world (:attr:`CollisionWorld.fixed_contacts`:
a contact there fails every motion, reported at its first row), and against a body the hand
moves while it moves. The world's own state functions carry a description (``_Follow``)
that lets :meth:`CollisionWorld.first_collision` share one FK per sample between the state
and the check.

Every check of one posture (:meth:`~CollisionWorld.in_collision`, the checks along motions,
the transit's OMPL validity checks) is two-stage (:class:`retarget.collision.engine.HullScreen`):
first the arm's objects as one convex hull a joint and each fixture body's shapes (its grasped
part apart) as one hull, the meshes only at a posture where those touch, with exactly the mesh
check's answer (a hull contains what it screens).
:meth:`~CollisionWorld.contacts` names the mesh pairs in contact: the broad phase's overlapping
pairs, each tested on its own.

What does not change between worlds of one scene (the robot's models, the fixture's shapes and
poses, the obstacles) is built once per process and shared (:class:`_Layout`: the geometry
model at rest with its collision pairs and the screen's hulls; on the Panda's drawer scene with
the shelf and box, a world costs about 5 ms built afresh and under 1 ms on a shared layout): a
study over start postures, or a re-plan, reuses it. Each world
copies the geometry models it moves and holds its own data and state, so worlds never see each
other's fixture placements or grasp pairs; a changed scene (an obstacle moved, a mesh file
rewritten, another fixture) builds its own layout.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.collision.engine import (
    HULL_MARGIN,
    HullScreen,
    build_screen_model,
    convex_hull,
    exact_check,
    make_screen,
    non_adjacent_pairs,
    screen_pays,
)
from retarget.identity_cache import IdentityCache
from retarget.lie import interpolate
from retarget.world.clearance import ClearanceWalk
from retarget.world.motion import MotionBound
from retarget.world.obstacles import Obstacle

__all__ = ["MAX_STEP", "CollisionHit", "CollisionWorld", "WorldState"]

log = logging.getLogger(__name__)

#: Largest motion [m] of any arm point between two collision checks along a motion.
MAX_STEP = 0.005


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


@dataclass(frozen=True)
class _Follow:
    """How a state function of this world (:meth:`CollisionWorld.follower`,
    :meth:`CollisionWorld.approach_state`) depends on the configuration, for the shared-FK
    path of :meth:`CollisionWorld.first_collision`: ``body`` the body it moves (None:
    none), ``pose`` its base-frame pose from the tool's (``pin.SE3`` -> ``pin.SE3``),
    ``grasping`` a bool or a function of the tool's pose."""

    body: str | None
    pose: Callable[[pin.SE3], pin.SE3] | None
    grasping: bool | Callable[[pin.SE3], bool]


@dataclass
class _Entry:
    """One world geometry: its name, the body it belongs to (None: static obstacle), its pose
    in that body's frame, and whether the hand may touch it while grasping."""

    name: str
    body: str | None
    local: np.ndarray
    geom_id: int
    graspable: bool = False


class CollisionWorld:
    """The arm and everything around it, as one Pinocchio geometry model.

    ``robot``: a :class:`robots.Robot` (its ``collision_model`` may be None: then there is
    no arm geometry to check and every check answers False). ``fixture``: a
    :class:`retarget.objects.Fixture` or None. ``obstacles``: user obstacles.
    ``support``: include the fixture's support slab. ``max_step`` [m]: see the module doc.
    Holds its own Pinocchio data: one world per thread.
    """

    def __init__(
        self,
        robot,
        fixture: Any = None,
        obstacles: Sequence[Obstacle] = (),
        *,
        support: bool = True,
        max_step: float = MAX_STEP,
    ):
        self.robot = robot
        self.model: pin.Model = robot.model
        self.fixture = fixture
        self.obstacles = tuple(obstacles)
        self.max_step = float(max_step)
        arm = robot.collision_model
        lay = _layout(robot, fixture, self.obstacles, support)
        self._layout = lay
        g = lay.geometry.copy()  # this world's: it moves the fixture's objects
        n_arm = lay.n_arm
        tool_joint = self.model.frames[robot.tool_frame_id].parentJoint
        self.arm_names = lay.arm_names
        self._hand = lay.hand
        self._moving_arm = lay.moving_arm
        self._fixed_arm = lay.fixed_arm
        self.entries = list(lay.entries)
        self._body_pose0 = lay.body_pose0
        self._grasp_pairs = list(lay.grasp_pairs)
        self._fixed_pairs = list(lay.fixed_pairs)
        pairs = lay.pairs
        self.geometry = g
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(g)
        for k, _ in self._fixed_pairs:
            self.geometry_data.activeCollisionPairs[k] = False
        self.available = lay.n_moving > 0 or bool(self._fixed_pairs)
        self._fixed_contacts: tuple[tuple[str, str], ...] | None = None
        # The naive broad phase (every active pair's AABBs compared): for a world of a few
        # dozen geometries it beats the dynamic AABB tree, whose rebuild per posture costs
        # more than it saves (Panda + drawer + 2 boxes: 15 vs 25 µs a check).
        self._manager = (
            pin.BroadPhaseManager_NaiveCollisionManager(self.model, g, self.geometry_data)
            if self.available
            else None
        )
        # The two-stage check (retarget.collision.engine.HullScreen): the arm's meshes as convex
        # hulls (one a joint) and each fixture body's shapes as one hull first, the meshes
        # only where those touch; the same answers, cheaper. Its geometry comes with the
        # layout, built once per scene.
        self.screen: HullScreen | None = None
        if self.available and lay.screen_model is not None:
            self.screen = make_screen(
                self.model,
                self.data,
                g,
                self.geometry_data,
                self._manager,
                arm,
                range(n_arm),
                lay.body_groups,
                pairs,
                screen_model=lay.screen_model,
            )
        if self.screen is not None:
            self._check, self._check_placed = self.screen.check, self.screen.check_placed
        else:
            self._check, self._check_placed = (
                exact_check(self.model, self.data, g, self.geometry_data, self._manager)
                if self.available
                else (None, None)
            )
        self._by_body = lay.by_body
        self._arm_geometry = arm
        self._tool_joint = tool_joint
        self.bound = MotionBound(self.model, arm)
        self._rest = lay.rest
        self._local = lay.local
        self._placing = lay.placing
        self._displaced: set[str] = set()
        self._state: WorldState | None = None
        self._grasping = False
        self.last_samples = 0  # configurations covered by the last check along a motion
        self._proven = 0  # of those, proven free by pair clearances (not checked)
        self._names: list[str] | None = None  # geometry names, for contacts
        self._collect = None  # contacts' broad-phase callback, built on first use
        self._walk: ClearanceWalk | bool | None = None  # any_collision's, built on first use
        # References held once (the models are not resized again): a moved world object is
        # moved in the exact model and in the screen's (_placing_objs); first_collision's
        # shared-FK path moves it in the model checked first (the screen's, when there is
        # one) at every sample, in the exact one only when the exact stage runs.
        self._placing_objs, self._placing_first, self._placing_exact = {}, {}, {}
        exact_objs = g.geometryObjects
        for b, es in self._placing.items():
            exact = [(exact_objs[gid], local) for gid, local in es]
            if self.screen is None:
                first, rest = exact, []
            else:  # the screen's objects of the body: each at its leader's placement
                held = self.screen.objects_of([gid for gid, _ in es])
                first, rest = [(o, self._local[i]) for o, i in held], exact
            self._placing_objs[b] = rest + first
            self._placing_first[b] = first
            self._placing_exact[b] = rest
        self.set_state(WorldState())

    # --- state -------------------------------------------------------------------------------

    @property
    def world_names(self) -> tuple[str, ...]:
        """The names of the world geometries (fixture ``body/shape``, support, obstacles)."""
        return tuple(e.name for e in self.entries)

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

    # --- checks ------------------------------------------------------------------------------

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
        fast: _Follow | None = getattr(fn, "_follow", None)
        model, data = self.model, self.data
        moved: list[int] = []  # base pairs switched on while a body moves
        lazy: list = []  # the exact model's objects of a body the shared-FK path moves

        check = self._check
        if fast is None:
            if fn is not None:  # a state function of the caller's: any body may move
                moved = [k for k, e in self._fixed_pairs if e.body is not None]
                self._activate(moved, True)

            def hit(q: np.ndarray) -> bool:
                if fn is not None:
                    self.set_state(fn(q))
                return bool(check(q))

        else:  # one FK a sample, shared by the state and the check; no WorldState objects
            tool = self.robot.tool_frame_id
            placing = self._placing_first.get(fast.body, []) if fast.body else []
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

        def report(row: int, frac: float, q: np.ndarray) -> CollisionHit:
            pairs = tuple(self.contacts(q))
            if not pairs:  # the broad phase and the narrow phase disagree at the margin
                pairs = (("?", "?"),)
            return CollisionHit(row, frac, pairs[0], pairs, np.array(q))

        try:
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
        finally:
            self._activate(moved, False)
            if lazy:  # both models leave with the body where the last sample put it
                place_exact()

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

    # --- the fixture following the hand ------------------------------------------------------

    def approach_state(self, q_grasp: np.ndarray, zone: float | None = None):
        """A state function for the approach into the grasp at ``q_grasp``: the grasped part
        may touch the hand once the tool is within ``zone`` [m] of its grasp position (the
        fingers, or a bare flange, close in on the handle), never before; the fixture at
        rest. Default zone: the larger of 3 cm and half the grasped feature's width (a bare
        flange meets a cup's near side a radius before the tool point reaches its axis; open
        fingers straddle it and touch nothing). It used to add the whole width (9 cm of a
        cup's 10 cm approach), which let a hand turned about its free axis sweep its open
        fingers through the cup unflagged (Panda's take / shake, before the approach ran
        along the settled tool axis: retarget.path.approach.approach_along_tool)."""
        if zone is None:
            width = 0.0 if self.fixture is None else float(self.fixture.grasp.width)
            zone = max(0.03, 0.5 * max(width, 0.0))
        robot = self.robot
        model, data, tool = robot.model, robot.new_data(), robot.tool_frame_id
        pin.forwardKinematics(model, data, q_grasp)
        p_g = np.array(pin.updateFramePlacement(model, data, tool).translation)
        near, far = WorldState(grasping=True), WorldState()
        z2 = float(zone) ** 2

        def approach(q) -> WorldState:
            pin.forwardKinematics(model, data, q)
            d = pin.updateFramePlacement(model, data, tool).translation - p_g
            return near if float(d @ d) <= z2 else far

        def within(M: pin.SE3) -> bool:
            d = M.translation - p_g
            return float(d @ d) <= z2

        approach.bound = self.bound
        approach._follow = _Follow(None, None, within)
        return approach

    def follower(self, q_grasp: np.ndarray) -> Callable[[np.ndarray], WorldState]:
        """A function giving, for a configuration of the interaction, the world state with
        the grasped body moved by the hand, the grasp on.

        An articulated body on the task joint takes the joint value that puts its grasp
        point nearest the tool — the tool's travel along a prismatic axis, its angle about a
        revolute one, the arithmetic of :meth:`Fixture.joint_from_grasp` relative to the
        grasp configuration (a knob grasped on its own axis: the tool's turn about it) —
        clipped to the joint's travel. A free body moves rigidly with the tool. The function
        carries ``bound``, the motion bound with a carried body counted."""
        fx = self.fixture
        grasped = WorldState(grasping=True)

        def still(q):
            return grasped

        still._follow = _Follow(None, None, True)
        if fx is None or fx.grasp.kind == "none":
            return still
        body = next((b for b in fx.bodies if b.name == fx.grasp.body), None)
        T_b = None if body is None else self._body_pose0.get(body.name)
        if body is None or T_b is None or body.name not in self._by_body:
            return still
        robot = self.robot
        model, data, tool = robot.model, robot.new_data(), robot.tool_frame_id

        def tool_pose(q) -> pin.SE3:
            pin.forwardKinematics(model, data, q)
            return pin.updateFramePlacement(model, data, tool)

        M_g = tool_pose(q_grasp).copy()
        p_g = np.array(M_g.translation)
        j = body.joint
        name, bname = j.name, body.name
        if j.kind in ("prismatic", "revolute") and name == fx.task_joint:
            v0 = float(fx.initial_q.get(name, 0.0))
            frame = T_b @ np.linalg.inv(j.motion(v0))  # the child frame at q = 0
            F = pin.SE3(frame)
            axis_local = np.asarray(j.axis, float)
            axis = frame[:3, :3] @ axis_local
            centre = frame[:3, 3]
            a = p_g - centre
            a = a - (a @ axis) * axis
            by_turn = j.kind == "revolute" and float(np.linalg.norm(a)) < 0.01
            R_g = np.array(M_g.rotation)
            R_F, t_F, zero = np.array(F.rotation), np.array(F.translation), np.zeros(3)
            lo, hi = float(j.lower), float(j.upper)
            prismatic = j.kind == "prismatic"
            # Plain floats: a sample of the interaction's check computes this once, and numpy
            # on 3-vectors costs more than the arithmetic (about 3 µs of 6 a call).
            ux, uy, uz = axis.tolist()
            gx, gy, gz = p_g.tolist()
            cx, cy, cz = centre.tolist()
            ax_, ay_, az_ = a.tolist()
            tx, ty, tz = t_F.tolist()

            def body_pose(M: pin.SE3) -> tuple[float, pin.SE3]:
                x, y, z = M.translation.tolist()
                if prismatic:
                    v = v0 + ((x - gx) * ux + (y - gy) * uy + (z - gz) * uz)
                elif by_turn:  # a knob grasped on its axis: the tool's own turn about it
                    v = v0 + float(pin.log3(M.rotation @ R_g.T) @ axis)
                else:  # the angle from a to b (p - centre) about the axis, both projected
                    bx, by, bz = x - cx, y - cy, z - cz
                    d = bx * ux + by * uy + bz * uz
                    bx, by, bz = bx - d * ux, by - d * uy, bz - d * uz
                    sin = (
                        (ay_ * bz - az_ * by) * ux
                        + (az_ * bx - ax_ * bz) * uy
                        + (ax_ * by - ay_ * bx) * uz
                    )
                    v = v0 + math.atan2(sin, ax_ * bx + ay_ * by + az_ * bz)
                v = min(max(v, lo), hi)
                if prismatic:  # F * (I, v a): the child frame slid along the axis
                    return v, pin.SE3(R_F, np.array((tx + v * ux, ty + v * uy, tz + v * uz)))
                return v, F * pin.SE3(pin.exp3(v * axis_local), zero)

            def follow(q) -> WorldState:
                v, M = body_pose(tool_pose(q))
                return WorldState(fixture_q={name: v}, body_poses={bname: M}, grasping=True)

            follow.bound = self.bound
            follow._follow = _Follow(bname, lambda M: body_pose(M)[1], True)
            return follow
        if j.kind == "free":
            rel = M_g.inverse() * pin.SE3(T_b)

            def carry(q) -> WorldState:
                return WorldState(body_poses={bname: tool_pose(q) * rel}, grasping=True)

            # The carried body's shapes as spheres on the tool joint, for the motion bound.
            objs = self.geometry.geometryObjects
            M_j = robot.model.frames[tool].placement  # the tool frame in its joint's frame
            extra = []
            for e in self._by_body[bname]:
                geom = objs[e.geom_id].geometry
                M_shape = M_j * rel * self._local[e.geom_id]  # shape in the joint frame
                extra.append(
                    (self._tool_joint, M_shape.act(np.asarray(geom.aabb_center)), geom.aabb_radius)
                )
            carry.bound = MotionBound(self.model, self._arm_geometry, tuple(extra))
            carry._follow = _Follow(bname, lambda M: M * rel, True)
            return carry
        return still


@dataclass(frozen=True, eq=False)
class _Layout:
    """The static part of a world, the same for every world of one robot, fixture geometry
    and obstacle list: the geometry model at rest (the arm's objects, then the world's) with
    its collision pairs, what each world object is, and the screen's geometry. Read-only: a
    world copies ``geometry`` (and the screen its own), because it moves the fixture's
    objects. ``pairs``: every collision pair as (first, second); ``grasp_pairs`` the indices
    of the hand / grasped-part pairs; ``fixed_pairs`` (index, entry) of the base's pairs;
    ``n_moving`` the pairs before those; ``body_groups`` each fixture body's shapes (its
    grasped part apart) for the screen; ``rest`` / ``local`` / ``placing``: each body's pose
    at rest, each body shape's pose in its body, each body's (geometry id, local pose)."""

    geometry: pin.GeometryModel
    n_arm: int
    arm_names: tuple[str, ...]
    hand: frozenset[int]
    moving_arm: tuple[int, ...]
    fixed_arm: tuple[int, ...]
    entries: tuple[_Entry, ...]
    body_pose0: Mapping[str, np.ndarray]
    pairs: tuple[tuple[int, int], ...]
    grasp_pairs: tuple[int, ...]
    fixed_pairs: tuple[tuple[int, _Entry], ...]
    n_moving: int
    body_groups: tuple[tuple[int, ...], ...]
    screen_model: Any
    by_body: Mapping[str, list[_Entry]]
    rest: Mapping[str, pin.SE3]
    local: Mapping[int, pin.SE3]
    placing: Mapping[str, list[tuple[int, pin.SE3]]]


#: Layouts by (robot model, collision model) and scene key: a plan builds a world, and every
#: plan of the same scene (a study over start postures, a re-plan) the same one.
_LAYOUTS = IdentityCache(8)


def _layout(robot, fixture, obstacles: tuple[Obstacle, ...], support: bool) -> _Layout:
    """This scene's :class:`_Layout`, built once per process (cached by the robot's models'
    identity and a digest of the fixture's shapes, poses and grasp, the obstacles and the
    switches that shape the screen). A scene with a mesh obstacle whose file cannot be read
    is not cached (building it raises the obstacle's error)."""
    key = _scene_key(fixture, obstacles, support)
    if key is None:
        return _build_layout(robot, fixture, obstacles, support)
    arm = robot.collision_model
    # The models' sizes too: a collision model grown or pruned in place is another arm.
    sizes = (robot.model.nq, robot.model.njoints, robot.model.nframes, robot.tool_frame_id)
    sizes += (0, 0) if arm is None else (arm.ngeoms, len(arm.collisionPairs))
    return _LAYOUTS.fetch(
        (robot.model, arm),
        lambda: _build_layout(robot, fixture, obstacles, support),
        (key, sizes),
    )


def _scene_key(fixture, obstacles: tuple[Obstacle, ...], support: bool) -> bytes | None:
    """A digest of everything :func:`_build_layout` reads besides the robot, or None when a
    mesh obstacle's file cannot be read."""
    from retarget.collision import engine as ik_collision

    h = hashlib.blake2b(digest_size=20)
    flags = (support, _ARM_HULLS, ik_collision.TWO_STAGE, ik_collision.GROUP_BY_JOINT)
    flags += (ik_collision.HULL_VERTEX_BUDGET,)
    h.update(repr(flags).encode())
    if fixture is not None:
        grasp = getattr(fixture, "grasp", None)
        h.update(repr((getattr(grasp, "body", None), getattr(grasp, "kind", "none"))).encode())
        h.update(repr(fixture.support.name).encode())
        for body, shape, T in fixture.shapes(None):  # T and the origin give the body's pose
            h.update(repr((body.name, shape.name, shape.kind, shape.size, shape.role)).encode())
            h.update(np.ascontiguousarray(T, float).tobytes())
            h.update(np.ascontiguousarray(shape.origin, float).tobytes())
    for ob in obstacles:
        h.update(repr((ob.name, ob.kind, ob.size, ob.mesh, ob.scale)).encode())
        h.update(np.ascontiguousarray(ob.pose, float).tobytes())
        if ob.kind == "mesh":
            try:
                st = os.stat(ob.mesh)
            except (OSError, TypeError, ValueError):
                return None
            h.update(repr((os.path.abspath(ob.mesh), st.st_mtime_ns, st.st_size)).encode())
    return h.digest()


def _build_layout(robot, fixture, obstacles: tuple[Obstacle, ...], support: bool) -> _Layout:
    import coal

    model = robot.model
    arm = robot.collision_model
    g = arm.copy() if arm is not None else pin.GeometryModel()
    if _ARM_HULLS and arm is not None:
        _use_hulls(arm, g)
    arm_pairs = non_adjacent_pairs(model, arm) if arm is not None else []
    g.removeAllCollisionPairs()
    n_arm = g.ngeoms
    tool_joint = model.frames[robot.tool_frame_id].parentJoint
    objs = g.geometryObjects
    hand = frozenset(i for i in range(n_arm) if objs[i].parentJoint == tool_joint)
    moving_arm = tuple(i for i in range(n_arm) if objs[i].parentJoint != 0)
    fixed_arm = tuple(i for i in range(n_arm) if objs[i].parentJoint == 0)
    entries: list[_Entry] = []

    def add(name: str, geom, pose: np.ndarray, body: str | None, local, graspable=False):
        geom.computeLocalAABB()
        go = pin.GeometryObject(name, 0, 0, pin.SE3(np.asarray(pose, float)), geom)
        gid = g.addGeometryObject(go)
        entries.append(_Entry(name, body, np.asarray(local, float), gid, graspable))

    body_pose0: dict[str, np.ndarray] = {}
    if fixture is not None:
        grasp = getattr(fixture, "grasp", None)
        g_body = getattr(grasp, "body", None)
        g_kind = getattr(grasp, "kind", "none")
        body_pose0 = {k: np.asarray(v, float) for k, v in fixture.body_poses(None).items()}
        inverse = {k: np.linalg.inv(v) for k, v in body_pose0.items()}
        sup_name = fixture.support.name
        for body, shape, T in fixture.shapes(None):
            if body.name == sup_name and not support:
                continue
            name = f"{body.name}/{shape.name}"
            local = inverse[body.name] @ np.asarray(T, float)
            graspable = body.name == g_body and (shape.role == "handle" or g_kind == "body")
            add(name, _shape_geometry(coal, shape), T, body.name, local, graspable)
    for ob in obstacles:
        add(ob.name, ob.geometry(), ob.pose, None, ob.pose)

    pairs: list[tuple[int, int]] = [(cp.first, cp.second) for cp in arm_pairs]
    grasp_pairs: list[int] = []
    for e in entries:
        for i in moving_arm:
            if e.graspable and i in hand:
                grasp_pairs.append(len(pairs))
            pairs.append((i, e.geom_id))
    # The base's geometry against the world: inactive in every per-posture check (it
    # does not move), checked once (fixed_contacts), and while a body moves (follower).
    n_moving = len(pairs)
    fixed_pairs: list[tuple[int, _Entry]] = []
    for e in entries:
        for i in fixed_arm:
            fixed_pairs.append((len(pairs), e))
            pairs.append((i, e.geom_id))
    for a, b in pairs:
        g.addCollisionPair(pin.CollisionPair(a, b))
    groups: dict[tuple[str, bool], list[int]] = {}
    for e in entries:  # a body's shapes move together; the grasped part apart
        if e.body is not None:
            groups.setdefault((e.body, e.graspable), []).append(e.geom_id)
    body_groups = tuple(tuple(v) for v in groups.values())
    screen_model = None
    if pairs and not _ARM_HULLS and screen_pays(arm):
        screen_model = build_screen_model(model, g, arm, range(n_arm), body_groups, pairs)
    by_body: dict[str, list[_Entry]] = {}
    for e in entries:
        if e.body is not None:
            by_body.setdefault(e.body, []).append(e)
    local = {e.geom_id: pin.SE3(e.local) for e in entries if e.body is not None}
    return _Layout(
        geometry=g,
        n_arm=n_arm,
        arm_names=tuple(objs[i].name for i in range(n_arm)),
        hand=hand,
        moving_arm=moving_arm,
        fixed_arm=fixed_arm,
        entries=tuple(entries),
        body_pose0=body_pose0,
        pairs=tuple(pairs),
        grasp_pairs=tuple(grasp_pairs),
        fixed_pairs=tuple(fixed_pairs),
        n_moving=n_moving,
        body_groups=body_groups,
        screen_model=screen_model,
        by_body=by_body,
        rest={b: pin.SE3(T) for b, T in body_pose0.items()},
        local=local,
        placing={b: [(e.geom_id, local[e.geom_id]) for e in es] for b, es in by_body.items()},
    )


#: Measurement switch (benchmarks/collision_grid.py --hulls): the arm's meshes as their convex
#: hulls in the world. Off: a hull covers more than its mesh, so it can change outcomes.
_ARM_HULLS = False


def _use_hulls(arm: pin.GeometryModel, g: pin.GeometryModel) -> None:
    """Replace every BVH mesh of ``g`` (a copy of ``arm``) by its convex hull (the screen's,
    :func:`retarget.collision.engine.convex_hull`, cached with it; a mesh without one stays)."""
    for i, go in enumerate(g.geometryObjects):
        hull = convex_hull(arm, i)
        if hull is not None:
            go.geometry = hull


def _shape_geometry(coal, shape):
    """The coal geometry of a fixture :class:`~retarget.objects.Shape`."""
    size = tuple(float(v) for v in shape.size)
    if shape.kind == "box":
        return coal.Box(*size[:3])
    if shape.kind == "cylinder":
        return coal.Cylinder(size[0], size[1])
    return coal.Sphere(size[0])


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
