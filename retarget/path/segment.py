"""The tool's deviation from straight segments between waypoints: the distance of a tool
position to its segment [m] and the rotation [rad] on the constrained axes from the slerp
between the segment's ends, for a stack of poses at once; and the tool poses of configurations
by forward kinematics.

Frames: positions and rotations in the robot base frame [m]; free axes in the tool frame.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pinocchio as pin

from retarget.identity_cache import IdentityCache
from robots import Robot

__all__ = ["segment_deviation", "tool_poses", "waypoint_arrays"]

#: Slerp parameters tried for the orientation deviation on a turning segment (plus the
#: position's projection).
_SLERP_STEPS = np.linspace(0.0, 1.0, 5)


def _golden(err, u_best, f_best, sel, iterations: int = 14) -> np.ndarray:
    """The minimum of ``err(w, sel)`` (the distance at slerp parameters ``w`` of the entries
    ``sel``) near ``u_best[sel]``: a golden-section search on ``u_best ± 0.25`` (one
    evaluation an iteration; the interval shrinks 0.618× each), never above ``f_best``."""
    u0 = u_best[sel]
    a, b = np.clip(u0 - 0.25, 0, 1), np.clip(u0 + 0.25, 0, 1)
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = err(c, sel), err(d, sel)
    for _ in range(iterations):
        left = fc < fd  # the minimum lies in [a, d]
        a_n, b_n = np.where(left, a, c), np.where(left, d, b)
        c_n = np.where(left, b_n - g * (b_n - a_n), d)
        d_n = np.where(left, c, a_n + g * (b_n - a_n))
        f_new = err(np.where(left, c_n, d_n), sel)
        fc, fd = np.where(left, f_new, fd), np.where(left, fc, f_new)
        a, b, c, d = a_n, b_n, c_n, d_n
    return np.minimum(f_best[sel], np.minimum(fc, fd))


def _log3(M: np.ndarray) -> np.ndarray:
    """log3 of a stack (K, 3, 3) of rotations: (K, 3) rotation vectors (accurate away from
    a half turn, which no deviation measured here comes near)."""
    w = 0.5 * np.stack(
        [M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]], axis=1
    )
    sin = np.linalg.norm(w, axis=1)
    cos = 0.5 * (M[:, 0, 0] + M[:, 1, 1] + M[:, 2, 2] - 1.0)
    theta = np.arctan2(sin, cos)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(sin > 1e-12, theta / sin, 1.0)
    return w * f[:, None]


def _exp3(w: np.ndarray) -> np.ndarray:
    """exp3 of a stack (K, 3) of rotation vectors: (K, 3, 3) (Rodrigues,
    ``cos θ I + sinc θ [w]× + (1 − cos θ)/θ² w wᵀ``)."""
    theta = np.sqrt(np.einsum("ij,ij->i", w, w))
    small = theta < 1e-6
    t = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(t) / t)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(t)) / (t * t))
    c = np.where(small, 1.0 - theta**2 / 2.0, np.cos(t))
    R = b[:, None, None] * (w[:, :, None] * w[:, None, :])
    R[:, 0, 0] += c
    R[:, 1, 1] += c
    R[:, 2, 2] += c
    aw = a[:, None] * w
    R[:, 0, 1] -= aw[:, 2]
    R[:, 1, 0] += aw[:, 2]
    R[:, 0, 2] += aw[:, 1]
    R[:, 2, 0] -= aw[:, 1]
    R[:, 1, 2] -= aw[:, 0]
    R[:, 2, 1] += aw[:, 0]
    return R


def segment_deviation(
    p: np.ndarray,
    R: np.ndarray,
    seg: np.ndarray,
    P: np.ndarray,
    Rw: np.ndarray,
    free_axes: np.ndarray | None,
    refine: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Deviation of tool poses from their segments.

    ``p`` (K, 3) [m] and ``R`` (K, 3, 3): tool positions and rotations (base frame);
    ``seg`` (K,) the segment of each (from waypoint ``seg`` to ``seg + 1``); ``P`` (W, 3)
    and ``Rw`` (W, 3, 3) the waypoints' positions and rotations; ``free_axes`` (3,) bool
    (tool-frame rotation axes left free) or None. Returns (K,) position deviations [m] and
    (K,) angle deviations [rad] on the constrained axes (see the module doc). On a turning
    segment the angle is minimised over the slerp by a golden-section search (to about 1e-4
    of the segment's turn) where it may be the worst; elsewhere, and everywhere without
    ``refine``, it is an upper bound from a few candidate slerp parameters."""
    a, b = P[seg], P[seg + 1]
    ab = b - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(L2 > 1e-18, np.einsum("ij,ij->i", p - a, ab) / L2, 0.0)
    u = np.clip(u, 0.0, 1.0)
    dpos = np.linalg.norm(p - (a + u[:, None] * ab), axis=1)
    keep = np.ones(3, bool) if free_axes is None else ~np.asarray(free_axes, bool)
    Ra = Rw[seg]
    RaT_R = np.transpose(Ra, (0, 2, 1)) @ R
    best = np.linalg.norm(_log3(RaT_R)[:, keep], axis=1)  # u = 0
    rel_w = _log3(np.transpose(Rw[:-1], (0, 2, 1)) @ Rw[1:])  # per segment, (W - 1, 3)
    turning = np.linalg.norm(rel_w, axis=1) > 1e-9
    idx = np.flatnonzero(turning[seg])
    if idx.size:
        rel = rel_w[seg[idx]]
        M = RaT_R[idx]

        def err(w: np.ndarray, sub=slice(None)) -> np.ndarray:
            Eu = _exp3(w[:, None] * rel[sub])  # Ra⁻¹ R_ref(u)
            return np.linalg.norm(_log3(np.transpose(Eu, (0, 2, 1)) @ M[sub])[:, keep], axis=1)

        # Candidates: a grid, the position's projection, the rotation's own projection on the
        # geodesic (exact for a tool on it); each gives an upper bound of the distance.
        Mt = _log3(M)
        u_rot = np.clip(np.einsum("ij,ij->i", Mt, rel) / np.einsum("ij,ij->i", rel, rel), 0, 1)
        cands = [np.full(idx.size, uu) for uu in _SLERP_STEPS] + [u[idx], u_rot]
        vals = np.array([err(c) for c in cands])
        k = np.argmin(vals, axis=0)
        u_best = np.array(cands)[k, np.arange(idx.size)]
        f_best = vals[k, np.arange(idx.size)]
        best[idx] = np.minimum(best[idx], f_best)
        if refine:
            # A golden-section search around the best candidate, where the bound is within a
            # factor 2 of the largest (the others cannot hold the worst deviation), then the
            # rest if the worst fell below their bounds.
            top = np.flatnonzero(f_best >= 0.5 * f_best.max())
            rest = np.flatnonzero(f_best < 0.5 * f_best.max())
            best[idx[top]] = _golden(err, u_best, f_best, top)
            if rest.size and best[idx[top]].max() < f_best[rest].max():
                best[idx[rest]] = _golden(err, u_best, f_best, rest)
    return dpos, best


def tool_poses(robot: Robot, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool positions (K, 3) and rotations (K, 3, 3) at configurations Q (K, nq)."""
    model, fid = robot.model, robot.tool_frame_id
    data = _fk_data(model)
    fk, update = pin.forwardKinematics, pin.updateFramePlacement
    Q = np.asarray(Q, float)
    if not len(Q):
        return np.empty((0, 3)), np.empty((0, 3, 3))
    # A row equal to the one before (a dwell: the arm still while the gripper acts) repeats
    # its pose: forward kinematics once per distinct run.
    new = np.ones(len(Q), bool)
    new[1:] = np.any(Q[1:] != Q[:-1], axis=1)
    distinct = Q[new] if not new.all() else Q
    # One pinocchio call for FK and one for the tool frame a row, the pose read back as one
    # 4x4 array (``homogeneous``: the same doubles as ``translation`` and ``rotation``); the
    # rows' Python-side cost is most of this function's.
    out = []
    keep = out.append
    for q in distinct:
        fk(model, data, q)
        keep(update(model, data, fid).homogeneous)
    H = np.array(out)
    if len(distinct) < len(Q):
        H = H[np.cumsum(new) - 1]
    return np.ascontiguousarray(H[:, :3, 3]), np.ascontiguousarray(H[:, :3, :3])


def _fk_data(model) -> pin.Data:
    """This thread's pinocchio Data for ``model``, made once (``tool_poses`` overwrites every
    quantity it reads, the joint placements and the tool frame's, on each row)."""
    cache = getattr(_FK_DATA, "cache", None)
    if cache is None:
        cache = _FK_DATA.cache = IdentityCache(8)  # a handful of robots at a time
    return cache.fetch((model,), model.createData)


#: Per thread, an IdentityCache of each model's Data.
_FK_DATA = threading.local()


def waypoint_arrays(path, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The first ``n`` waypoints of ``path``: positions (n, 3) [m], rotations (n, 3, 3) (base
    frame) and its free tool axes (3,) bool, None when it leaves none."""
    H = np.array([T.homogeneous for T in path.poses[:n]])
    free = getattr(path, "free_axes", None)
    free = None if free is None or not np.any(free) else np.asarray(free, bool)
    return H[:, :3, 3], H[:, :3, :3], free
