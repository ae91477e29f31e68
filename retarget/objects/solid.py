"""A simple solid standing for the object of a command, for viewers and plots."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ObjectSolid", "object_solid", "solid_from_fixture"]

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


#: Fixture kinds drawn as an upright cylinder (the others as a box).
_ROUND_KINDS = ("cup", "bottle", "bowl")


def solid_from_fixture(fixture, bearing: float) -> ObjectSolid:
    """The solid that bounds ``fixture`` (a :class:`retarget.objects.Fixture`, its bodies at
    their initial joint values, its support left out), so that a plan's ``object`` and its
    ``fixture`` describe one object: a box turned by ``bearing`` [rad] about z, its depth along
    the bearing, or for a cup, a bottle or a bowl an upright cylinder about the same centre.
    Each shape counts by the corners of its own bounding box (a cylinder's: radius, radius,
    half length), so the solid never cuts the fixture."""
    c, s = math.cos(bearing), math.sin(bearing)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # bearing frame in the base
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    pts = []
    support = fixture.support.name
    for body, shape, T in fixture.shapes(None):
        if body.name == support:
            continue
        size = shape.size
        half = {
            "box": np.asarray(size, float) / 2,
            "cylinder": np.array([size[0], size[0], size[1] / 2]),
        }.get(shape.kind, np.full(3, size[0]))
        T = np.asarray(T, float)
        pts.append((signs * half) @ T[:3, :3].T + T[:3, 3])
    P = np.concatenate(pts) @ R  # in the bearing frame
    lo, hi = P.min(axis=0), P.max(axis=0)
    centre = R @ ((lo + hi) / 2)
    depth, width, height = (float(v) for v in hi - lo)
    if fixture.kind in _ROUND_KINDS:
        return ObjectSolid(
            "cylinder", centre, (max(depth, width) / 2, height), bearing, fixture.object_name
        )
    return ObjectSolid("box", centre, (depth, width, height), bearing, fixture.object_name)
