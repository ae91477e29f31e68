"""The world along a plan: its motions checked for contacts, the approach at rest with the
hand allowed on the grasped part near the grasp, the interaction with the grasped body
following the hand; and a plan's timed trajectory re-checked densely.

Frames: configurations in the robot's joint space; the world's geometry in the robot base
frame [m].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from retarget.path.waypoints import grasp_waypoint
from retarget.world import CollisionWorld, WorldState

__all__ = ["CollisionReport", "check_path_collisions", "resampled_collisions"]


@dataclass(frozen=True)
class CollisionReport:
    """The collision check of a plan's motions against its world.

    ``max_step`` [m]: no arm point moved more than this between checks; ``samples``: the
    configurations checked; ``hit``: None, or where the first contact is (``waypoint`` index,
    ``phase``, ``bodies`` (arm geometry, other body), every pair in contact); ``world``: the
    names of the world's geometries."""

    max_step: float
    samples: int
    hit: dict | None
    world: tuple[str, ...]

    def to_json(self) -> dict:
        return {
            "max_step": self.max_step,
            "samples": self.samples,
            "collision": self.hit,
            "world": list(self.world),
        }


def _waypoint_of_row(waypoint_index: np.ndarray, row: int) -> int:
    """The waypoint whose dense segment (from the previous waypoint) holds ``row``."""
    w = int(np.searchsorted(np.asarray(waypoint_index), row, side="left"))
    return min(w, len(waypoint_index) - 1)


def check_path_collisions(world, joint_path, labels: Sequence[str]) -> CollisionReport:
    """Check the reached part of ``joint_path`` in ``world``: the approach (pregrasp to
    grasp) at rest, the hand allowed on the grasped part in its last 3 cm
    (:meth:`CollisionWorld.approach_state`), then the interaction with the grasped body
    following the hand."""
    Q = joint_path.reached_dense()
    wi = np.asarray(joint_path.waypoint_index)
    names = world.world_names
    if len(Q) == 0:
        return CollisionReport(world.max_step, 0, None, names)
    g = grasp_waypoint(labels)
    g_row = int(wi[g]) if g < len(wi) else 0
    g_row = min(g_row, len(Q) - 1)
    samples = 0
    pieces = [("approach", 0, Q[: g_row + 1], world.approach_state(Q[g_row]))]
    if len(Q) > g_row + 1 or g_row == len(Q) - 1:
        pieces.append(("interaction", g_row, Q[g_row:], world.follower(Q[g_row])))
    for phase, offset, rows, state in pieces:
        if len(rows) == 0:
            continue
        hit = world.first_collision(rows, state)
        samples += world.last_samples
        if hit is not None:
            row = offset + hit.row
            return CollisionReport(
                world.max_step,
                samples,
                {
                    "waypoint": _waypoint_of_row(wi, row + (1 if hit.fraction > 0 else 0)),
                    "phase": phase,
                    "bodies": list(hit.bodies),
                    "pairs": [list(p) for p in hit.pairs],
                },
                names,
            )
    return CollisionReport(world.max_step, samples, None, names)


def resampled_collisions(plan, obstacles: Sequence = (), rate_hz: float = 1000.0):
    """Re-check a plan's timed trajectory, sampled at ``rate_hz`` [Hz], against a world rebuilt
    from its fixture and ``obstacles``, each sample in its phase's state (the approach's last
    3 cm and everything from the grasp on may touch the grasped part; the interaction moves
    the fixture with the hand; release and retreat see the world the interaction left).

    Returns None when no sample collides, else ``(time [s], phase, pairs)`` of the first."""
    traj = plan.trajectory
    if traj is None:
        return None
    world = CollisionWorld(plan.robot, plan.fixture, tuple(obstacles))
    s = traj.sample(rate_hz)
    Q = s.q
    jp = plan.joint_path
    labels = list(plan.path.labels)
    q_dense = np.asarray(jp.q_dense)
    q_grasp = q_dense[int(np.asarray(jp.waypoint_index)[grasp_waypoint(labels)])]
    follow = world.follower(q_grasp)
    approach = world.approach_state(q_grasp)
    if plan.phases:
        names = np.empty(len(s.t), object)
        for p in plan.phases:
            names[(s.t >= p.t_start - 1e-9) & (s.t <= p.t_end + 1e-9)] = p.name
    else:  # approach + interaction in one piece: split at the sample nearest the grasp
        d = np.abs(np.asarray([plan.robot.difference(q_grasp, q) for q in Q])).max(axis=1)
        k = int(np.argmin(d))
        names = np.array(["approach"] * (k + 1) + ["interaction"] * (len(Q) - k - 1), object)
    end_state = follow(q_dense[-1])
    for i, q in enumerate(Q):
        name = names[i]
        if name in ("transit", None):
            state = WorldState()
        elif name == "approach":
            state = approach(q)
        elif name in ("grasp", "interaction"):
            state = follow(q)
        else:  # release, retreat
            state = end_state
        pairs = world.contacts(q, state) if world.in_collision(q, state) else []
        if pairs:
            return float(s.t[i]), str(name), pairs
    return None
