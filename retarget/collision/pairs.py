"""The arm's self-collision pairs: those whose bodies hang on joints neither the same nor
parent and child.

The robot's collision pairs are used as loaded (``robots`` already drops the pairs on the same
or adjacent joints and those touching at home, an SRDF's "adjacent" and "default"); pairs on the
same or adjacent joints are dropped again here, for models built elsewhere.
"""

from __future__ import annotations

import pinocchio as pin

from retarget.identity_cache import IdentityCache

__all__ = ["non_adjacent_pairs"]


def non_adjacent_pairs(model: pin.Model, geometry: pin.GeometryModel) -> list:
    """The collision pairs of ``geometry`` whose bodies hang on joints that are neither the
    same nor parent and child (cached per model and geometry: a world is built per plan)."""
    pairs = _PAIRS.fetch(
        (model, geometry),
        lambda: tuple(_non_adjacent_pairs(model, geometry)),
        (len(geometry.collisionPairs),),
    )
    return list(pairs)


_PAIRS = IdentityCache(16)


def _non_adjacent_pairs(model: pin.Model, geometry: pin.GeometryModel) -> list:
    keep = []
    for cp in geometry.collisionPairs:
        ja = geometry.geometryObjects[cp.first].parentJoint
        jb = geometry.geometryObjects[cp.second].parentJoint
        if ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
            continue
        keep.append(cp)
    return keep
