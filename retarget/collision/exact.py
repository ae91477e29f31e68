"""The one-stage (mesh) check: coal's naive broad phase over a geometry model's active pairs,
stopping at the first contact."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["broad_phase", "exact_check"]


def broad_phase(manager, geometry: pin.GeometryModel, geometry_data: pin.GeometryData):
    """A function running ``manager``'s collision test at the placements it holds (after its
    ``update``), stopping at the first contact: what ``pinocchio.computeCollisions(manager,
    True)`` does, called as the manager's own ``collide`` with one reused callback. The module
    function resolves its argument among some fifty overloads (one per broad-phase type) on
    every call, about a tenth of a whole check's instructions. The manager's ``collide``
    resets the callback itself (coal calls its ``init``) and returns its verdict: no
    ``init()`` or ``collision`` read from Python, each a conversion of the callback to its
    base class through Boost.Python's type graph (about a thousand instructions)."""
    callback = pin.CollisionCallBackDefault(geometry, geometry_data, True)
    collide = manager.collide

    def run() -> bool:
        return collide(callback)

    return run


def exact_check(model, data, geometry, geometry_data, manager):
    """The one-stage (mesh) check as :class:`HullScreen`'s ``check`` / ``check_placed``."""
    upd = pin.updateGeometryPlacements
    collide = broad_phase(manager, geometry, geometry_data)

    def check(q: np.ndarray) -> bool:
        upd(model, data, geometry, geometry_data, q)
        manager.update(False)
        return collide()

    def check_placed(before_exact=None) -> bool:
        if before_exact is not None:
            before_exact()
        upd(model, data, geometry, geometry_data)
        manager.update(False)
        return collide()

    return check, check_placed
