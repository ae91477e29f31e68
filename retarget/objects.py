"""A simple solid standing for the object of a command, for viewers and plots."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ObjectSolid", "object_solid"]

# Objects a hand reaches from the front (their interaction point lies on a front face).
_BOXES = {
    "drawer": (0.40, 0.45, 0.20),
    "cupboard": (0.40, 0.50, 0.70),
    "fridge": (0.60, 0.60, 0.80),
    "microwave": (0.40, 0.50, 0.30),
    "box": (0.25, 0.30, 0.20),
    "hob": (0.50, 0.60, 0.05),
}
# (radius, height) [m]; the interaction point lies on the side, at mid height.
_CYLINDERS = {
    "bottle": (0.035, 0.25),
    "cup": (0.04, 0.10),
    "jar": (0.05, 0.15),
    "container": (0.07, 0.12),
    "kettle": (0.08, 0.20),
    "bowl": (0.09, 0.07),
    "pan": (0.13, 0.05),
    "plate": (0.12, 0.02),
    "tap": (0.015, 0.20),
    "lid": (0.08, 0.02),
}


@dataclass(frozen=True)
class ObjectSolid:
    """A box or an upright cylinder in the robot base frame.

    ``position`` [m] is the solid's centre; ``size`` is (depth along the bearing, width, height)
    [m] for a box, (radius, height) [m] for a cylinder; ``yaw`` [rad] turns the box about z so
    its depth runs along the object's bearing from the robot.
    """

    kind: str
    position: np.ndarray
    size: tuple[float, ...]
    yaw: float
    name: str

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "name": self.name,
            "position": [float(v) for v in self.position],
            "size": [float(v) for v in self.size],
            "yaw": float(self.yaw),
        }


def object_solid(name: str, start: np.ndarray, bearing: float) -> ObjectSolid:
    """The solid for object ``name`` whose interaction point is ``start`` (base frame [m]).

    A box stands with its front face through the start point, facing the robot; a cylinder
    stands with its side at the start point, its axis vertical, centred at the start's height
    for tall objects and resting below it for flat ones.
    """
    start = np.asarray(start, float)
    forward = np.array([math.cos(bearing), math.sin(bearing), 0.0])
    if name in _CYLINDERS:
        r, h = _CYLINDERS[name]
        centre = start + r * forward
        if h < 0.12:  # flat: the hand works at its rim or above it
            centre = centre - np.array([0.0, 0.0, h / 2])
        return ObjectSolid("cylinder", centre, (r, h), bearing, name)
    d, w, h = _BOXES.get(name, (0.2, 0.2, 0.2))
    centre = start + (d / 2 + 0.02) * forward  # a handle stands 2 cm proud of the face
    return ObjectSolid("box", centre, (d, w, h), bearing, name)
