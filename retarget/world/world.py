"""The collision world: the arm's own geometry beside the fixture, its support and obstacles.

One ``pinocchio.GeometryModel`` holds the arm's collision geometry and the world's (the scene's
:class:`~retarget.world.layout.Layout`, built once per scene and shared); each world copies the
geometry models it moves and holds its own data and state, so worlds never see each other's
fixture placements or grasp pairs. Checks go through coal's naive broad phase (faster than an
AABB tree at this size), which honours ``GeometryData.activeCollisionPairs``.

:class:`CollisionWorld` is made of its parts: :mod:`~retarget.world.state` (what the world looks
like at a moment, a :class:`~retarget.world.state.WorldState`), :mod:`~retarget.world.checks`
(postures and motions), :mod:`~retarget.world.grasp` (the fixture following the hand).

Every check of one posture (:meth:`~CollisionWorld.in_collision`, the checks along motions,
the transit's OMPL validity checks) is two-stage (:class:`retarget.collision.HullScreen`):
first the arm's objects as one convex hull a joint and each fixture body's shapes (its grasped
part apart) as one hull, the meshes only at a posture where those touch, with exactly the mesh
check's answer (a hull contains what it screens).
:meth:`~CollisionWorld.contacts` names the mesh pairs in contact: the broad phase's overlapping
pairs, each tested on its own.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import pinocchio as pin

from retarget.collision import HullScreen, exact_check, make_screen
from retarget.world.checks import ChecksMixin
from retarget.world.clearance import ClearanceWalk
from retarget.world.grasp import GraspMixin
from retarget.world.layout import Layout, layout
from retarget.world.motion import MotionBound
from retarget.world.obstacles import Obstacle
from retarget.world.state import StateMixin, WorldState
from robots import Robot

__all__ = ["MAX_STEP", "CollisionWorld"]

log = logging.getLogger(__name__)

#: Largest motion [m] of any arm point between two collision checks along a motion.
MAX_STEP = 0.005


class CollisionWorld(StateMixin, ChecksMixin, GraspMixin):
    """The arm and everything around it, as one Pinocchio geometry model.

    ``robot``: a :class:`robots.Robot` (its ``collision_model`` may be None: then there is
    no arm geometry to check and every check answers False). ``fixture``: a
    :class:`retarget.objects.Fixture` or None. ``obstacles``: user obstacles.
    ``support``: include the fixture's support slab. ``max_step`` [m]: the largest motion of
    any arm point between two checks along a motion.
    Holds its own Pinocchio data: one world per thread.
    """

    def __init__(
        self,
        robot: Robot,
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
        lay = layout(robot, fixture, self.obstacles, support)
        self._layout = lay
        g = lay.geometry.copy()  # this world's: it moves the fixture's objects
        tool_joint = self.model.frames[robot.tool_frame_id].parentJoint
        self.arm_names = lay.arm_names
        self._hand = lay.hand
        self._moving_arm = lay.moving_arm
        self._fixed_arm = lay.fixed_arm
        self.entries = list(lay.entries)
        self._body_pose0 = lay.body_pose0
        self._grasp_pairs = list(lay.grasp_pairs)
        self._fixed_pairs = list(lay.fixed_pairs)
        self.geometry = g
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(g)
        for k, _ in self._fixed_pairs:
            self.geometry_data.activeCollisionPairs[k] = False
        self.available = lay.n_moving > 0 or bool(self._fixed_pairs)
        self._fixed_contacts: tuple[tuple[str, str], ...] | None = None
        self._build_checks(lay, arm)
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
        self._hold_placing()
        self.set_state(WorldState())

    def _build_checks(self, lay: Layout, arm: pin.GeometryModel | None) -> None:
        """The exact check's broad phase (``_manager``), the two-stage :attr:`screen` where it
        pays, and the check of one posture they make (``_check``, ``_check_placed``)."""
        g = self.geometry
        # The naive broad phase (every active pair's AABBs compared): for a world of a few
        # dozen geometries it beats the dynamic AABB tree, whose rebuild per posture costs
        # more than it saves (Panda + drawer + 2 boxes: 15 vs 25 µs a check).
        self._manager = (
            pin.BroadPhaseManager_NaiveCollisionManager(self.model, g, self.geometry_data)
            if self.available
            else None
        )
        # The two-stage check (retarget.collision.HullScreen): the arm's meshes as convex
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
                range(lay.n_arm),
                lay.body_groups,
                lay.pairs,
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

    def _hold_placing(self) -> None:
        """The objects that move with each fixture body, held once (the models are not resized
        again): a moved world object is moved in the exact model and in the screen's
        (``_placing_objs``); first_collision's shared-FK path moves it in the model checked
        first (the screen's, when there is one) at every sample, in the exact one only when
        the exact stage runs (``_placing_first``, ``_placing_exact``)."""
        self._placing_objs, self._placing_first, self._placing_exact = {}, {}, {}
        exact_objs = self.geometry.geometryObjects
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

    @property
    def world_names(self) -> tuple[str, ...]:
        """The names of the world geometries (fixture ``body/shape``, support, obstacles)."""
        return tuple(e.name for e in self.entries)
