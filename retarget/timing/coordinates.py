"""One coordinate per velocity coordinate: a model's joint layout and the map between its
configurations (nq; a continuous joint as cos, sin) and those coordinates (nv; a continuous
joint as its angle [rad], unwrapped)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from retarget.errors import InvalidTimingOptionError
from retarget.identity_cache import IdentityCache

__all__ = ["CoordinateMap", "coordinate_map", "joint_layout"]


def joint_layout(model: pin.Model) -> tuple[int, ...]:
    """Per velocity coordinate, how many configuration coordinates hold it: 1 (revolute,
    prismatic) or 2 (continuous: cos, sin). Read from the model once (each read of
    ``model.nqs`` crosses the binding; a plan asks dozens of times)."""
    return _LAYOUTS.fetch((model,), lambda: _read_layout(model))


_LAYOUTS = IdentityCache(16)


def _read_layout(model: pin.Model) -> tuple[int, ...]:
    out: list[int] = []
    for j in range(1, model.njoints):
        nqj, nvj = model.nqs[j], model.nvs[j]
        if nqj == nvj:
            out.extend([1] * nvj)
        elif nqj == 2 and nvj == 1:
            out.append(2)
        else:
            raise InvalidTimingOptionError(
                f"joint {model.names[j]!r} has {nqj} position and {nvj} velocity coordinates:"
                " only revolute, prismatic and continuous joints can be timed"
            )
    return tuple(out)


def coordinate_map(layout: tuple[int, ...]) -> CoordinateMap:
    """The :class:`CoordinateMap` of ``layout``, made once per layout (it holds read-only
    index arrays and no state)."""
    key = tuple(layout)
    hit = _COORDINATE_MAPS.get(key)
    if hit is None:
        hit = CoordinateMap(key)
        if len(_COORDINATE_MAPS) >= 64:
            _COORDINATE_MAPS.clear()
        _COORDINATE_MAPS[key] = hit
    return hit


class CoordinateMap:
    """Conversion between configurations (nq) and one coordinate per velocity (nv)."""

    def __init__(self, layout: tuple[int, ...]):
        self.layout = tuple(int(n) for n in layout)
        if any(n not in (1, 2) for n in self.layout):
            raise InvalidTimingOptionError(f"q_layout entries must be 1 or 2, got {layout}")
        iq = np.concatenate([[0], np.cumsum(self.layout)[:-1]]).astype(int)
        lay = np.array(self.layout)
        self.nv, self.nq = len(self.layout), int(lay.sum())
        self.lin_v = np.flatnonzero(lay == 1)
        self.lin_q = iq[self.lin_v]
        self.cont_v = np.flatnonzero(lay == 2)
        self.cont_q = iq[self.cont_v]
        self.vector_space = self.cont_v.size == 0
        for a in (self.lin_v, self.lin_q, self.cont_v, self.cont_q):
            a.setflags(write=False)  # shared by every user of this layout

    def angles(self, Q: np.ndarray) -> np.ndarray:
        """(N, nq) -> (N, nv), continuous angles unwrapped along the rows."""
        if self.vector_space:
            return np.array(Q, float)
        X = np.empty((Q.shape[0], self.nv))
        X[:, self.lin_v] = Q[:, self.lin_q]
        a = np.arctan2(Q[:, self.cont_q + 1], Q[:, self.cont_q])
        X[:, self.cont_v] = np.unwrap(a, axis=0)
        return X

    def configurations(self, X: np.ndarray) -> np.ndarray:
        """(N, nv) -> (N, nq)."""
        if self.vector_space:
            return np.array(X, float)
        Q = np.empty((X.shape[0], self.nq))
        Q[:, self.lin_q] = X[:, self.lin_v]
        a = X[:, self.cont_v]
        Q[:, self.cont_q] = np.cos(a)
        Q[:, self.cont_q + 1] = np.sin(a)
        return Q


#: layout -> its :class:`CoordinateMap`.
_COORDINATE_MAPS: dict[tuple[int, ...], CoordinateMap] = {}
