"""Bounds on how far any point of the arm moves for a joint step, to sample motions finely.

Two bounds. :func:`joint_reach_weights` holds everywhere (configuration-free):

For a revolute joint i, a point at distance ρ from the joint's axis moves along an arc of
length ρ |Δθ_i| when only that joint turns; for a prismatic joint, by |Δx_i|. Every point of
the arm's collision geometry downstream of joint i lies within

    r_i = max over geometries g on joints k in the subtree of i of
          (Σ_{joints m on the way from i to k, i excluded} |t_m|) + |c_g| + ρ_g

of joint i's origin, where t_m is joint m's placement in its parent (a rigid offset, whatever
the joint values), c_g the centre of g's bounding sphere in joint k's frame and ρ_g its
radius. So a step Δ moves no geometry point by more than Σ_i w_i |Δ_i| with w_i = r_i
(revolute, continuous) or 1 (prismatic): the triangle inequality along the chain; it is an
upper bound, exact for a single joint turning with a point at its reach.

:class:`MotionBound` is tighter, from forward kinematics at the step's two ends. Joint i
moves a point p of geometry g (its bounding sphere: centre c_g, radius ρ_g) at speed
``|v_i + ω_i × p|`` per unit joint rate, (v_i, ω_i) joint i's column of the world-frame
Jacobian; over the sphere that is at most ``s_ig = |v_i + ω_i × c_g| + |ω_i| ρ_g`` — the
distance of the sphere from joint i's axis, plus its radius, which joints upstream of i do
not change. Along the straight joint-space step s_ig drifts from its end values by no more
than how far c_g moves relative to joint i's frame, ≤ V_i = Σ_{j downstream of i} w_j |Δ_j|
(the first bound), so over the step ``s_ig ≤ max(s_ig(q0), s_ig(q1)) + V_i / 2`` (a function
whose total variation is V cannot exceed the larger end value by more than V / 2). The step
then moves every point of g by at most ``Σ_i (max(s_ig(q0), s_ig(q1)) + V_i / 2) |Δ_i|``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

__all__ = ["MotionBound", "joint_reach_weights", "substeps"]


#: MotionBound's tables per (model, geometry), read-only once built (a world per plan reuses
#: its robot's: about 1 ms of the world's construction).
_BOUND_CACHE: dict[tuple[int, int, int, int], tuple[object, object, dict]] = {}
_BOUND_CACHE_SIZE = 8


def _is_prismatic(joint: pin.JointModel) -> bool:
    s = joint.shortname()
    return s.startswith("JointModelP")


def joint_reach_weights(
    model: pin.Model, geometry: pin.GeometryModel | None, extra: dict[int, float] | None = None
) -> np.ndarray:
    """(nv,) the weights w_i [m/rad, or 1 for prismatic] of the module doc.

    ``extra`` maps a joint index to a further radius [m] of something carried on that joint
    (a grasped object), counted like geometry. Without geometry the joint placements alone
    are used, plus 0.1 m at the last joint."""
    nj = model.njoints
    local = np.zeros(nj)  # farthest geometry point from each joint's origin, in its own frame
    if geometry is not None:
        for go in geometry.geometryObjects:
            g = go.geometry
            try:
                g.computeLocalAABB()
                rho, c = float(g.aabb_radius), np.asarray(g.aabb_center, float)
            except Exception:  # a geometry without a local AABB: its placement only
                rho, c = 0.0, np.zeros(3)
            d = float(np.linalg.norm(go.placement.act(c))) + max(rho, 0.0)
            local[go.parentJoint] = max(local[go.parentJoint], d)
    else:
        local[nj - 1] = 0.1
    for j, r in (extra or {}).items():
        local[j] = max(local[j], float(r))
    offset = np.array([np.linalg.norm(model.jointPlacements[j].translation) for j in range(nj)])
    # reach[i] = max over k in subtree(i) of (path offsets i->k) + local[k], from the leaves up.
    reach = local.copy()
    for k in range(nj - 1, 0, -1):
        p = model.parents[k]
        if p > 0:
            reach[p] = max(reach[p], offset[k] + reach[k])
    w = np.zeros(model.nv)
    for j in range(1, nj):
        jm = model.joints[j]
        for c in range(jm.idx_v, jm.idx_v + jm.nv):
            w[c] = 1.0 if _is_prismatic(jm) else reach[j]
    return w


def substeps(model: pin.Model, weights: np.ndarray, q0, q1, max_step: float) -> int:
    """How many equal steps between ``q0`` and ``q1`` keep every point's motion per step
    within ``max_step`` [m] (at least 1)."""
    dv = pin.difference(model, q0, q1)
    bound = float(np.abs(dv) @ weights)
    return max(1, math.ceil(bound / max_step - 1e-12))


class MotionBound:
    """The FK bound of the module doc for one model and its collision geometry.

    Each geometry of the arm counts as its bounding sphere (joint index, centre in the joint
    frame (3,), radius [m]); ``extra_spheres`` adds more of the same form (a carried object,
    on the tool's joint). Holds its own ``pinocchio.Data``: one bound per thread.
    """

    def __init__(
        self,
        model: pin.Model,
        geometry: pin.GeometryModel | None,
        extra_spheres: tuple[tuple[int, np.ndarray, float], ...] = (),
    ):
        self.model = model
        self.data = model.createData()
        key = (id(model), id(geometry), model.nv, 0 if geometry is None else geometry.ngeoms)
        cached = _BOUND_CACHE.get(key) if not extra_spheres else None
        if cached is not None and cached[0] is model and cached[1] is geometry:
            self.__dict__.update(cached[2])  # the same model and geometry: the same tables
            return
        extra: dict[int, float] = {}
        for k, c, r in extra_spheres:
            extra[int(k)] = max(extra.get(int(k), 0.0), float(np.linalg.norm(c)) + float(r))
        self.weights = joint_reach_weights(model, geometry, extra)
        nv = model.nv
        col_joint = np.zeros(nv, int)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            col_joint[jm.idx_v : jm.idx_v + jm.nv] = j
        # down[i, j]: column j's joint lies strictly below column i's joint in the tree.
        down = np.zeros((nv, nv))
        for i in range(nv):
            for j in range(nv):
                ji, jj = col_joint[i], col_joint[j]
                down[i, j] = float(ji != jj and ji in list(model.supports[int(jj)]))
        self._down = down
        spheres = _arm_spheres(geometry) + [
            (int(k), np.asarray(c, float), float(r)) for k, c, r in extra_spheres
        ]
        self._joints = [s[0] for s in spheres]
        self._centres = [np.asarray(s[1], float) for s in spheres]
        self._radii = np.array([s[2] for s in spheres], float)
        mask = np.zeros((len(spheres), nv), bool)
        for g, k in enumerate(self._joints):
            mask[g] = np.isin(col_joint, list(model.supports[int(k)]))
        self._mask = mask
        self._ujoints = sorted(set(self._joints))
        self._jsel = np.array([self._ujoints.index(k) for k in self._joints], int)
        self._centre_arr = np.array(self._centres, float).reshape(-1, 3)
        if not extra_spheres:  # the models kept alive with the tables: their ids stay theirs
            tables = {k: v for k, v in self.__dict__.items() if k not in ("model", "data")}
            _BOUND_CACHE[key] = (model, geometry, tables)
            while len(_BOUND_CACHE) > _BOUND_CACHE_SIZE:  # the oldest out: bounded memory
                _BOUND_CACHE.pop(next(iter(_BOUND_CACHE)))

    @staticmethod
    def _wnorm(w: np.ndarray) -> np.ndarray:
        return np.sqrt((w * w).sum(axis=1))

    def speeds(self, q: np.ndarray) -> np.ndarray:
        """(G, nv) s_ig at ``q``: how fast each sphere's farthest point moves per unit rate of
        each joint [m/rad or m/m] (0 for the joints that do not carry it)."""
        if not self._joints:
            return np.zeros((0, self.model.nv))
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        J = d.J
        v, w = J[:3].T, J[3:].T  # (nv, 3)
        oMi = d.oMi
        H = np.array([oMi[k].homogeneous for k in self._ujoints])  # one conversion a joint
        R, t = H[:, :3, :3], H[:, :3, 3]
        c = np.einsum("gij,gj->gi", R[self._jsel], self._centre_arr) + t[self._jsel]  # (G, 3)
        # lin = v + w × c for every (sphere, joint) pair, written out (np.cross is slow here)
        cx, cy, cz = c[:, 0:1], c[:, 1:2], c[:, 2:3]
        wx, wy, wz = w[:, 0], w[:, 1], w[:, 2]
        lx = v[:, 0] + wy * cz - wz * cy
        ly = v[:, 1] + wz * cx - wx * cz
        lz = v[:, 2] + wx * cy - wy * cx
        s = np.sqrt(lx * lx + ly * ly + lz * lz) + self._wnorm(w)[None, :] * self._radii[:, None]
        return np.where(self._mask, s, 0.0)

    def displacement(self, q0, q1, s0=None, s1=None) -> float:
        """The bound [m] on any point's motion along the straight step q0 -> q1 (``s0`` /
        ``s1``: :meth:`speeds` at the ends, if already at hand)."""
        dv = np.abs(pin.difference(self.model, q0, q1))
        if not self._joints:
            return float(dv @ self.weights)
        s0 = self.speeds(q0) if s0 is None else s0
        s1 = self.speeds(q1) if s1 is None else s1
        slack = 0.5 * (self._down @ (self.weights * dv))  # V_i / 2, (nv,)
        per = (np.maximum(s0, s1) + np.where(self._mask, slack[None, :], 0.0)) @ dv
        return float(per.max())

    def substeps(self, q0, q1, max_step: float, s0=None, s1=None) -> int:
        """Equal steps from q0 to q1 that keep every point's motion per step ≤ ``max_step``
        (the smaller of the two bounds)."""
        dv = np.abs(pin.difference(self.model, q0, q1))
        bound = min(float(dv @ self.weights), self.displacement(q0, q1, s0, s1))
        return max(1, math.ceil(bound / max_step - 1e-12))

    def fractions(self, q0, q1, max_step: float, s0=None, s1=None, piece: float = 0.25):
        """The interpolation fractions in (0, 1] (ending at 1) at which to check the straight
        step q0 -> q1 so that no point moves more than ``max_step`` [m] between checks.

        A long step is first cut into pieces whose configuration-free bound is about
        ``piece`` [m]; each piece then gets the smaller bound from its own two ends (the FK
        bound's slack grows with the square of the step: short pieces keep it small)."""
        dv = np.abs(pin.difference(self.model, q0, q1))
        total = float(dv @ self.weights)
        m = max(1, math.ceil(total / piece - 1e-12))
        if m == 1:
            n = self.substeps(q0, q1, max_step, s0, s1)
            return np.arange(1, n + 1) / n
        model = self.model
        cuts = np.linspace(0.0, 1.0, m + 1)
        out = []
        qa = q0
        sa = self.speeds(q0) if s0 is None else s0
        for k in range(m):
            f0, f1 = cuts[k], cuts[k + 1]
            qb = q1 if k == m - 1 else pin.interpolate(model, q0, q1, f1)
            sb = (self.speeds(q1) if s1 is None else s1) if k == m - 1 else self.speeds(qb)
            n = self.substeps(qa, qb, max_step, sa, sb)
            out.append(f0 + (f1 - f0) * np.arange(1, n + 1) / n)
            qa, sa = qb, sb
        return np.concatenate(out)


def _arm_spheres(geometry: pin.GeometryModel | None) -> list[tuple[int, np.ndarray, float]]:
    """(joint, centre in the joint frame, radius) of every moving geometry's bounding sphere."""
    out: list[tuple[int, np.ndarray, float]] = []
    if geometry is None:
        return out
    for go in geometry.geometryObjects:
        if go.parentJoint == 0:
            continue
        g = go.geometry
        try:
            g.computeLocalAABB()
            rho, c = float(g.aabb_radius), np.asarray(g.aabb_center, float)
        except Exception:  # no local AABB: a point at its placement
            rho, c = 0.0, np.zeros(3)
        out.append((int(go.parentJoint), np.asarray(go.placement.act(c)), max(rho, 0.0)))
    return out
