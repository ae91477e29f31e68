"""Configuration arithmetic without a binding call where the arm allows it.

On an arm of revolute and prismatic joints only (every joint with as many position as
velocity coordinates: no continuous, spherical or free joint), Pinocchio's configuration
space is a vector space: ``pinocchio.difference(model, q0, q1)`` is ``q1 - q0``,
``pinocchio.integrate(model, q, v)`` is ``q + v`` and ``pinocchio.interpolate(model, q0, q1,
u)`` is ``q0 + u (q1 - q0)``, bit for bit (the same floating-point operations). A call into
the bindings costs 4-6 thousand instructions; the numpy expression a fraction of that, and
the hot loops (IK iterations, collision sampling) make thousands of them a plan. Other arms
go through Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from retarget.identity_cache import IdentityCache

__all__ = [
    "bound_ops",
    "difference",
    "integrate",
    "interpolate",
    "is_vector_space",
    "rotation_about",
    "row_differences",
]

_KNOWN = IdentityCache(32)


def is_vector_space(model: pin.Model) -> bool:
    """True when every joint of ``model`` has as many position as velocity coordinates
    (cached per model)."""
    return _KNOWN.fetch((model,), lambda: _vector_space(model))


def _vector_space(model: pin.Model) -> bool:
    return model.nq == model.nv and all(jm.nq == jm.nv for jm in model.joints[1:])


def difference(model: pin.Model, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """``pinocchio.difference(model, q0, q1)``: the (nv,) velocity from q0 to q1 in unit time."""
    if is_vector_space(model):
        return _vector_difference(q0, q1)
    return pin.difference(model, q0, q1)


def integrate(model: pin.Model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``pinocchio.integrate(model, q, v)``: q moved by the (nv,) velocity v in unit time."""
    if is_vector_space(model):
        return _vector_integrate(q, v)
    return pin.integrate(model, q, v)


def bound_ops(model: pin.Model):
    """(difference(q0, q1), integrate(q, v)) for ``model``, decided once: the hot loops (an IK
    step, a tracked path) call them hundreds of times a plan, and asking the cache each time
    costs more than the arithmetic. The same results as :func:`difference` and
    :func:`integrate`."""
    if is_vector_space(model):
        return _vector_difference, _vector_integrate
    return (lambda q0, q1: pin.difference(model, q0, q1)), (lambda q, v: pin.integrate(model, q, v))


def _vector_difference(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    return np.asarray(q1, float) - np.asarray(q0, float)


def _vector_integrate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.asarray(q, float) + np.asarray(v, float)


def row_differences(model: pin.Model, Q: np.ndarray) -> np.ndarray:
    """(N - 1, nv) ``difference`` between consecutive rows of ``Q`` (N, nq)."""
    Q = np.asarray(Q, float)
    if is_vector_space(model):
        return np.diff(Q, axis=0)
    return np.array([pin.difference(model, Q[i], Q[i + 1]) for i in range(len(Q) - 1)]).reshape(
        -1, model.nv
    )


def interpolate(model: pin.Model, q0: np.ndarray, q1: np.ndarray, fractions) -> np.ndarray:
    """(len(fractions), nq) ``pinocchio.interpolate(model, q0, q1, f)`` for each of
    ``fractions``, all at once on a vector-space model."""
    f = np.asarray(fractions, float)
    if is_vector_space(model):
        return q0 + f[:, None] * (q1 - q0)
    return np.array([pin.interpolate(model, q0, q1, float(x)) for x in f]).reshape(len(f), model.nq)


def rotation_about(axis, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` [rad] about the unit ``axis`` (right-hand rule)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.asarray(pin.AngleAxis(float(angle), a).matrix())
