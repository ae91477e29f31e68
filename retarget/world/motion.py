"""Bounds on how far any point of the arm moves for a joint step, to sample motions finely.

Two bounds. :func:`joint_reach_weights` holds everywhere (configuration-free):

For a revolute joint i, a point at distance ρ from the joint's axis moves along an arc of
length ρ |Δθ_i| when only that joint turns; for a prismatic joint, by |Δx_i|. Every point of
the arm's collision geometry downstream of joint i lies within

    r_i = max over geometries g on joints k in the subtree of i of
          (Σ_{joints m on the way from i to k, i excluded} |t_m|) + |c_g| + ρ_g

of joint i's origin, where t_m is joint m's placement in its parent (a rigid offset, whatever
the joint values; a prismatic joint m adds its largest |travel|), c_g the centre of g's
bounding sphere in joint k's frame and ρ_g its radius. So a step Δ moves no geometry point
by more than Σ_i w_i |Δ_i| with w_i = r_i (revolute, continuous) or 1 (prismatic): the
triangle inequality along the chain; it is an upper bound, exact for a single joint turning
with a point at its reach.

:class:`MotionBound` is tighter: first-order terms from forward kinematics with velocity at
a few points of the step, plus a certified second-order slack. Along the straight step
q(t) = q0 ⊕ tΔ, t in [0, 1], sphere g (centre c(t), radius ρ) has velocity ċ = J_c Δ and
its link angular velocity ω = J_ω Δ; a point p of the sphere moves at
|ṗ| = |ċ + ω × (p − c)| ≤ f(t) = |ċ| + ρ|ω|, so between checks at t_a < t_b no point moves
more than ∫ f over [t_a, t_b] (path length, hence also distance).

The slack. With a_i joint i's unit axis, d_i = c − o_i (o_i its origin, on the axis,
|d_i| ≤ r_gi: the offsets from joint i to the sphere's joint plus |c_g|), Ω_i = Σ over
revolute joints j upstream of i of |Δ_j| (a bound on the angular speed of the frame that
carries a_i), and u_i = d/dt d_i − Ω_{<i} × d_i the motion of c seen from that frame
(|u_i| ≤ B_i = Σ_{j at or below i} W_gj |Δ_j|, W_gj = r_gj revolute, 1 prismatic):

    revolute i:  d/dt (a_i × d_i) = Ω_{<i} × (a_i × d_i) + a_i × u_i   (Jacobi identity)
    prismatic i: d/dt a_i = Ω_{<i} × a_i

so |c̈| ≤ K_c = Σ_i |Δ_i| (W_gi Ω_i + [i revolute] B_i), and ω̇ = Σ_j (Ω_{<j} × a_j) Δ_j
gives |ω̇| ≤ K_ω = Σ_{j revolute} |Δ_j| Ω_j. (On an all-revolute chain W_gj ≥ W_gi for j
upstream of i, so W_gi Ω_i ≤ Σ_{j<i} W_gj |Δ_j| and K_c ≤ (Σ_j W_gj |Δ_j|)(Σ_i |Δ_i|).)
Since |d/dt |x|| ≤ |ẋ|, f is Lipschitz in t with K = K_c + ρ K_ω, and on [0, 1] with end
values f_a, f_b: f(t) ≤ min(f_a + K t, f_b + K (1 − t)) ≤ M = min((f_a + f_b + K) / 2,
f_a + K, f_b + K). A step is cut into m equal pieces (a piece's tangent is Δ / m, so its K
is K / m²; each cut costs one more FK); a piece with bound M gets n = ⌈M / max_step⌉ equal
checks, and each interval between checks has ∫ f ≤ M / n ≤ max_step. M is also capped by
the piece's configuration-free bound. Joints other than 1-dof revolute / prismatic (a
spherical or free joint): the configuration-free bound alone.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from retarget.lie import difference, row_differences

__all__ = [
    "MotionBound",
    "bounding_sphere",
    "chain_reach",
    "joint_offsets",
    "joint_reach_weights",
    "substeps",
]


#: MotionBound's tables per (model, geometry), read-only once built (a world per plan reuses
#: its robot's: about 1 ms of the world's construction).
_BOUND_CACHE: dict[tuple[int, int, int, int], tuple[object, object, dict]] = {}
_BOUND_CACHE_SIZE = 8

#: Cost of one FK-with-velocity evaluation (:meth:`MotionBound.speeds`) in collision checks:
#: sets how finely a long step is cut into pieces (one more FK a piece, slack ~ 1/m²).
_FK_COST = 1.2

_REVOLUTE = {"RX", "RY", "RZ", "RevoluteUnaligned", "RUBX", "RUBY", "RUBZ"}
_REVOLUTE |= {"RevoluteUnboundedUnaligned"}
_PRISMATIC = {"PX", "PY", "PZ", "PrismaticUnaligned"}


def _is_prismatic(joint: pin.JointModel) -> bool:
    return joint.shortname().removeprefix("JointModel") in _PRISMATIC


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
            c, rho = bounding_sphere(go)
            d = float(np.linalg.norm(c)) + rho
            local[go.parentJoint] = max(local[go.parentJoint], d)
    else:
        local[nj - 1] = 0.1
    for j, r in (extra or {}).items():
        local[j] = max(local[j], float(r))
    offset = joint_offsets(model)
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
    dv = difference(model, q0, q1)
    bound = float(np.abs(dv) @ weights)
    return max(1, math.ceil(bound / max_step - 1e-12))


class MotionBound:
    """The bound of the module doc for one model and its collision geometry.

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
        kinds = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            col_joint[jm.idx_v : jm.idx_v + jm.nv] = j
            kinds.append(jm.shortname().removeprefix("JointModel") if jm.nv == 1 else "")
        # The second-order slack holds for 1-dof revolute and prismatic joints only.
        self.exact = all(k in _REVOLUTE or k in _PRISMATIC for k in kinds)
        rev = np.zeros(nv)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            rev[jm.idx_v : jm.idx_v + jm.nv] = float(not _is_prismatic(jm))
        self._rev = rev
        # down[i, j]: column j's joint lies strictly below column i's joint in the tree.
        down = np.zeros((nv, nv))
        for i in range(nv):
            for j in range(nv):
                ji, jj = col_joint[i], col_joint[j]
                down[i, j] = float(ji != jj and ji in list(model.supports[int(jj)]))
        self._down = down
        self._downeq_t = np.ascontiguousarray((down + np.eye(nv)).T)
        spheres = _arm_spheres(geometry) + [
            (int(k), np.asarray(c, float), float(r)) for k, c, r in extra_spheres
        ]
        self._joints = [s[0] for s in spheres]
        self._radii = np.array([s[2] for s in spheres], float)
        G = len(spheres)
        mask = np.zeros((G, nv), bool)
        for g, k in enumerate(self._joints):
            mask[g] = np.isin(col_joint, list(model.supports[int(k)]))
        self._mask = mask
        self._maskf = mask.astype(float)
        self._ujoints = sorted(set(self._joints))
        self._jsel = np.array([self._ujoints.index(k) for k in self._joints], int)
        self._centre_arr = np.array([s[1] for s in spheres], float).reshape(-1, 3)
        # W[g, col]: |velocity of sphere g's centre| per unit rate of the column's joint, a
        # configuration-free bound (r_gi of the module doc; 1 for a prismatic joint).
        offset = joint_offsets(model)
        W = np.zeros((G, nv))
        for g, (k, c, _) in enumerate(spheres):
            W[g] = chain_reach(model, offset, int(k), float(np.linalg.norm(c)))[col_joint]
        self._W = W
        if not extra_spheres:  # the models kept alive with the tables: their ids stay theirs
            tables = {k: v for k, v in self.__dict__.items() if k not in ("model", "data")}
            _BOUND_CACHE[key] = (model, geometry, tables)
            while len(_BOUND_CACHE) > _BOUND_CACHE_SIZE:  # the oldest out: bounded memory
                _BOUND_CACHE.pop(next(iter(_BOUND_CACHE)))

    def speeds(self, points, dv: np.ndarray) -> np.ndarray:
        """(P, G) f = |ċ| + ρ|ω| [m per unit step parameter] of every sphere at each
        configuration of ``points`` (P, nq), moving with tangent ``dv`` ((nv,), or (P, nv):
        one a point): the fastest any point of the sphere moves (its centre's speed plus its
        radius times its link's angular speed; both frame-invariant, read in each joint's
        own frame)."""
        m, d, uj = self.model, self.data, self._ujoints
        dvs = np.broadcast_to(np.asarray(dv, float), (len(points), m.nv))
        V = np.empty((len(points), len(uj), 6))
        for p, q in enumerate(points):
            pin.forwardKinematics(m, d, q, dvs[p])
            v = d.v.tolist()  # one conversion: indexing d.v copies a Motion per access
            V[p] = [v[k].np for k in uj]
        V = V[:, self._jsel]  # (P, G, 6): local linear, angular
        c = self._centre_arr
        wx, wy, wz = V[..., 3], V[..., 4], V[..., 5]
        lx = V[..., 0] + wy * c[:, 2] - wz * c[:, 1]  # v + ω × c, written out
        ly = V[..., 1] + wz * c[:, 0] - wx * c[:, 2]
        lz = V[..., 2] + wx * c[:, 1] - wy * c[:, 0]
        lin = np.sqrt(lx * lx + ly * ly + lz * lz)
        return lin + self._radii * np.sqrt(wx * wx + wy * wy + wz * wz)

    def lipschitz(self, dv: np.ndarray) -> np.ndarray:
        """(..., G) K of the module doc [m]: how fast each sphere's speed bound f can change
        along the straight step with tangent ``dv`` ((..., nv): one or several steps), per
        unit of the step parameter."""
        a = np.abs(np.asarray(dv, float))
        om = (self._rev * a) @ self._down  # Ω_i: revolute rates strictly upstream of i
        a_g = a[..., None, :]
        X = self._W * a_g  # (..., G, nv)
        B = X @ self._downeq_t  # B[.., g, i]: Σ over joints at or below i
        ma = self._maskf * a_g
        kc = (ma * (self._W * om[..., None, :] + self._rev * B)).sum(axis=-1)
        kw = (ma * (self._rev * om)[..., None, :]).sum(axis=-1)
        return kc + self._radii * kw

    def free_steps(self, Q: np.ndarray, max_step: float):
        """Per step of the path through the rows of ``Q`` (N, nq): (its tangents (N - 1, nv),
        its configuration-free bound Σ w_i |Δ_i| [m] (N - 1,), and how many equal checks keep
        every point's motion between checks within ``max_step`` [m] by that bound (N - 1,), at
        least 1): :func:`substeps` for every step at once."""
        DV = row_differences(self.model, Q)
        free = np.abs(DV) @ self.weights
        return DV, free, np.maximum(1, np.ceil(free / max_step - 1e-12)).astype(int)

    def path_fractions(self, Q: np.ndarray, max_step: float) -> list[np.ndarray]:
        """:meth:`fractions` of every step of the path through the rows of ``Q`` (N, nq), in
        one pass: the short steps' end speeds and slacks computed together (a dense path's
        rows cost two FK evaluations each, no Python loop over numpy calls)."""
        N = len(Q)
        if N < 2:
            return []
        DV, free, n_free = self.free_steps(Q, max_step)
        out: list[np.ndarray | None] = [None] * (N - 1)
        if not self._joints or not self.exact:
            return [np.arange(1, n + 1) / n for n in n_free]
        fk = np.flatnonzero(n_free > 1 + 2 * _FK_COST)
        for i in np.flatnonzero(n_free <= 1 + 2 * _FK_COST):
            out[i] = np.arange(1, n_free[i] + 1) / n_free[i]
        if len(fk):
            K = self.lipschitz(DV[fk])  # (R, G)
            m = np.ceil(np.sqrt(K.max(axis=1) / (2 * _FK_COST * max_step)))
            one = fk[m <= 1]
            for i in fk[m > 1]:  # long steps: cut into pieces
                out[i] = self.fractions(Q[i], Q[i + 1], max_step)
            if len(one):
                pts = [Q[i] for i in one] + [Q[i + 1] for i in one]
                f = self.speeds(pts, np.concatenate([DV[one], DV[one]]))
                fa, fb = f[: len(one)], f[len(one) :]
                Ko = K[m <= 1]
                peak = np.minimum(np.minimum(0.5 * (fa + fb + Ko), fa + Ko), fb + Ko).max(axis=1)
                peak = np.minimum(peak, free[one])
                n = np.maximum(1, np.ceil(peak / max_step - 1e-12)).astype(int)
                for i, k in zip(one, n, strict=True):
                    out[i] = np.arange(1, k + 1) / k
        return out  # type: ignore[return-value]

    def _plan(self, q0, q1, max_step: float):
        """(cuts (m + 1,), checks per piece (m,), peak speed bound per piece (m,) [m]) of
        the step; cuts None (and the configuration-free count and bound) when FK would cost
        more than it can save, or the joints are not all 1-dof."""
        dv = difference(self.model, q0, q1)
        free = float(np.abs(dv) @ self.weights)
        n_free = max(1, math.ceil(free / max_step - 1e-12))
        if not self._joints or not self.exact or n_free <= 1 + 2 * _FK_COST:
            return None, n_free, free
        K = self.lipschitz(dv)
        # m pieces: m + 1 FK evaluations against a second-order slack K / (2 m²) a piece.
        m = max(1, math.ceil(math.sqrt(float(K.max()) / (2 * _FK_COST * max_step))))
        model = self.model
        cuts = np.linspace(0.0, 1.0, m + 1)
        pts = [q0] + [pin.interpolate(model, q0, q1, f) for f in cuts[1:-1]] + [q1]
        f = self.speeds(pts, dv / m)  # (m + 1, G), per unit of each piece's parameter
        Kp = K / (m * m)
        fa, fb = f[:-1], f[1:]
        peak = np.minimum(np.minimum(0.5 * (fa + fb + Kp), fa + Kp), fb + Kp).max(axis=1)
        peak = np.minimum(peak, free / m)  # the configuration-free bound of a piece
        n = np.maximum(1, np.ceil(peak / max_step - 1e-12)).astype(int)
        return cuts, n, peak

    def displacement(self, q0, q1, max_step: float = 0.005) -> float:
        """A bound [m] on the path length of any arm point along the straight step q0 -> q1
        (``max_step`` [m] sets how finely the step is cut, as in :meth:`fractions`)."""
        cuts, _, peak = self._plan(q0, q1, max_step)
        return float(peak) if cuts is None else float(peak.sum())

    def substeps(self, q0, q1, max_step: float) -> int:
        """How many checks :meth:`fractions` places along the step q0 -> q1 (at least 1)."""
        return len(self.fractions(q0, q1, max_step))

    def fractions(self, q0, q1, max_step: float) -> np.ndarray:
        """The interpolation fractions in (0, 1] (ending at 1) at which to check the straight
        step q0 -> q1 so that no point of the arm's geometry moves more than ``max_step``
        [m] between checks.

        The step is cut into pieces, each checked at equal spacing from its own peak speed
        bound (module doc)."""
        cuts, n, _ = self._plan(q0, q1, max_step)
        if cuts is None:
            return np.arange(1, n + 1) / n
        fr = np.concatenate(
            [
                cuts[k] + (cuts[k + 1] - cuts[k]) * np.arange(1, n[k] + 1) / n[k]
                for k in range(len(n))
            ]
        )
        fr[-1] = 1.0
        return fr


def joint_offsets(model: pin.Model) -> np.ndarray:
    """(njoints,) [m] the largest distance of each joint's origin from its parent's: its
    placement's translation, plus a prismatic joint's largest |travel|."""
    off = np.array(
        [np.linalg.norm(model.jointPlacements[j].translation) for j in range(model.njoints)]
    )
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if _is_prismatic(jm):
            lo = model.lowerPositionLimit[jm.idx_q : jm.idx_q + jm.nq]
            hi = model.upperPositionLimit[jm.idx_q : jm.idx_q + jm.nq]
            travel = np.abs(np.concatenate([lo, hi]))
            travel = travel[np.isfinite(travel)]
            off[j] += float(travel.max()) if travel.size else 0.0
    return off


def _arm_spheres(geometry: pin.GeometryModel | None) -> list[tuple[int, np.ndarray, float]]:
    """(joint, centre in the joint frame, radius) of every moving geometry's bounding sphere."""
    if geometry is None:
        return []
    return [
        (int(go.parentJoint), *bounding_sphere(go))
        for go in geometry.geometryObjects
        if go.parentJoint
    ]


def bounding_sphere(go: pin.GeometryObject) -> tuple[np.ndarray, float]:
    """(centre (3,) in its joint's frame, radius [m]) of ``go``'s bounding sphere: its local
    AABB's, or a point at its placement when the geometry has none."""
    g = go.geometry
    try:
        g.computeLocalAABB()
        rho, c = float(g.aabb_radius), np.asarray(g.aabb_center, float)
    except Exception:  # no local AABB: a point at its placement
        rho, c = 0.0, np.zeros(3)
    return np.asarray(go.placement.act(c)), max(rho, 0.0)


def chain_reach(model: pin.Model, offset: np.ndarray, joint: int, reach: float) -> np.ndarray:
    """(njoints,) for ``joint`` and every joint above it, how fast a point at distance ``reach``
    [m] from ``joint``'s origin moves per unit rate of that joint: 1 (prismatic), else its
    distance from the joint's origin, ``reach`` plus the ``offset`` (:func:`joint_offsets`) of
    each joint on the way up (the triangle inequality); 0 for every other joint."""
    W = np.zeros(model.njoints)
    j = joint
    while j > 0:
        W[j] = 1.0 if _is_prismatic(model.joints[j]) else reach
        reach += offset[j]
        j = int(model.parents[j])
    return W
