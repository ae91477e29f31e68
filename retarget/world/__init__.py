"""The world around the arm: user obstacles, the collision world, checks along motions."""

from __future__ import annotations

from retarget.world.checks import CollisionHit
from retarget.world.motion import MotionBound, joint_reach_weights, substeps
from retarget.world.obstacles import (
    OBSTACLE_KINDS,
    Obstacle,
    ObstacleError,
    load_obstacles,
    obstacles_from_json,
)
from retarget.world.state import WorldState
from retarget.world.world import MAX_STEP, CollisionWorld

__all__ = [
    "MAX_STEP",
    "OBSTACLE_KINDS",
    "CollisionHit",
    "CollisionWorld",
    "MotionBound",
    "Obstacle",
    "ObstacleError",
    "WorldState",
    "joint_reach_weights",
    "load_obstacles",
    "obstacles_from_json",
    "substeps",
]
