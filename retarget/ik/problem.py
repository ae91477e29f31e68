"""The differential-IK step as a quadratic program, built apart from its solution.

At a configuration ``q`` and a target tool pose ``T*`` (both in the robot base frame) let
``M = T*⁻¹ T(q)`` be the tool pose seen from the target, and the task error

    e(q) = S log6(M)                                  (tool frame; [m] then [rad])

where ``S`` keeps the three translation rows and the rotation rows of the constrained axes
(the free axes of the task are dropped). Moving by ``dq`` (a tangent displacement, ``q ⊕ dq``)
changes it by ``Je dq`` with

    Je = S Jlog6(M) J_tool(q)                         (J_tool: the frame Jacobian, LOCAL)

since ``T(q ⊕ dq) ≈ T(q) exp(J_tool dq)`` and ``log6(M exp(δ)) ≈ log6(M) + Jlog6(M) δ``.
At convergence ``M`` is the identity, the target frame is the tool frame, and the rotation
part of ``log6(M)`` is the axis-angle of the tool's rotation from the target (the same vector
in either frame): zero on the constrained axes exactly when the tool is aligned up to a
rotation about the free axis (exact for one free axis).

One step solves the strictly convex QP

    min_dq  ½ ‖W½ (Je dq + e)‖² + ½ μ ‖dq‖² + ½ w_p ‖dq − (q_home ⊖ q)‖²
    s.t.    max(−v_max dt, q_min + m − q) ≤ dq ≤ min(v_max dt, q_max − m − q)  (limited joints)

(``m`` per joint: the larger of ``limit_margin`` and ``limit_margin_fraction`` × its range).
After the QP, a limit-avoidance step in the task's null space pushes joints that come within
``limit_avoidance_zone`` × their range of those bounds back out (:meth:`IkProblem.avoidance_step`;
a redundant arm uses its spare freedom to stay off its limits, the task is unchanged to first
order).

with ``W = diag(position_weight, …, orientation_weight, …)``, the Levenberg–Marquardt damping
``μ = damping + lm_damping ‖W½ e‖²`` and the posture weight
``w_p = posture_weight · min(1, ‖W½ e‖² / posture_fade²)``, which fades out as the task error
vanishes (quadratically, so Gauss–Newton's quadratic convergence is kept) and never biases a
converged pose; that is
``min ½ dqᵀ H dq + gᵀ dq`` with ``H = Jeᵀ W Je + (μ + w_p) I`` and
``g = Jeᵀ W e − w_p (q_home ⊖ q)``. Bounds for continuous joints are the velocity bound only.

:class:`IkProblem` holds the preallocated buffers the solver fills at each iteration;
:func:`build_ik_problem` returns the same QP as a :class:`qpsolvers.Problem` for tests and
readers (pink's ``build_ik`` shape).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from retarget import lie as _lie
from retarget.errors import IkInputError
from retarget.ik.options import IkOptions
from robots import Robot

__all__ = ["IkProblem", "build_ik_problem", "constrained_rows", "task_error"]

if TYPE_CHECKING:  # qpsolvers (and every back end it imports) loads only when asked for
    import qpsolvers

_LOCAL = pin.ReferenceFrame.LOCAL

#: Extra limit margin [fraction of the range] the IK keeps beyond ``limit_margin_fraction``.
SPLINE_SLACK = 1e-4


def constrained_rows(free_axes: np.ndarray | None) -> np.ndarray:
    """Rows of ``log6`` the task keeps: 0, 1, 2 (translation) and 3 + i for every rotation
    axis i of the tool frame that is not free. ``free_axes`` is (3,) bool or None (none)."""
    if free_axes is None:
        return np.arange(6)
    free = np.asarray(free_axes)
    if free.shape != (3,) or free.dtype != bool:
        raise IkInputError(
            f"free_axes must be a (3,) bool array (tool-frame rotation axes left free),"
            f" got shape {free.shape} dtype {free.dtype}"
        )
    return np.concatenate([np.arange(3), 3 + np.flatnonzero(~free)])


def task_error(target: pin.SE3, tool: pin.SE3, free_axes: np.ndarray | None = None) -> np.ndarray:
    """``S log6(target⁻¹ · tool)``: the constrained task error [m, rad] (see module doc)."""
    return pin.log6(target.actInv(tool)).vector[constrained_rows(free_axes)]


class IkProblem:
    """The differential-IK QP of one robot, refilled in place at every iteration.

    ``robot`` needs ``model``, ``tool_frame_id``, ``q_min``, ``q_max`` ((nq,)),
    ``has_position_limit``, ``v_max`` ((nv,)) and ``q_home`` ((nq,)) — a
    :class:`robots.Robot`. ``data`` is this problem's own ``pinocchio.Data`` (one per solver:
    not thread-safe to share). After :meth:`evaluate` (kinematics and error at ``q``) and
    :meth:`assemble` (the QP), ``H``, ``g``, ``lb``, ``ub`` hold the problem and ``Jw`` the
    weighted task Jacobian ``W½ Je``; read them, do not keep references across iterations.
    """

    def __init__(self, robot: Robot, options: IkOptions | None = None, free_axes=None):
        self.options = options if options is not None else IkOptions()
        self.model: pin.Model = robot.model
        self.data: pin.Data = robot.model.createData()
        self.frame_id = int(robot.tool_frame_id)
        m = self.model
        nv = m.nv
        self.nq, self.nv = m.nq, nv
        q_min = np.asarray(robot.q_min, float)
        q_max = np.asarray(robot.q_max, float)
        has_limit = np.asarray(robot.has_position_limit, bool)
        lim_v, lim_q = [], []
        for j in range(1, m.njoints):
            iq, iv, nqj, nvj = m.idx_qs[j], m.idx_vs[j], m.nqs[j], m.nvs[j]
            if nqj == 1 and nvj == 1 and has_limit[iv]:
                lim_v.append(iv)
                lim_q.append(iq)
        self.lim_v = np.asarray(lim_v, int)
        self.lim_q = np.asarray(lim_q, int)
        span = q_max[self.lim_q] - q_min[self.lim_q]
        frac = self.options.limit_margin_fraction
        # A little more than the stated fraction (SPLINE_SLACK of the range), so that the
        # timed spline between the IK's points, which may bulge by that much before
        # retarget.path.tolerance densifies it, still keeps the stated margin.
        frac = frac + SPLINE_SLACK if frac > 0 else 0.0
        margin = np.maximum(self.options.limit_margin, frac * span)
        self.margin = margin
        self.lo = q_min[self.lim_q] + margin
        self.hi = q_max[self.lim_q] - margin
        zone = self.options.limit_avoidance_zone
        self.avoid_zone = (
            zone * span if zone > 0 and self.options.limit_avoidance_gain > 0 else None
        )
        self.avoid_gain = float(self.options.limit_avoidance_gain)
        if np.any(self.lo > self.hi):
            raise IkInputError(
                f"limit_margin={self.options.limit_margin} / limit_margin_fraction="
                f"{self.options.limit_margin_fraction} leave no room between the position limits of"
                f" {robot.name if hasattr(robot, 'name') else 'the robot'}: lower it"
            )
        self.step_max = np.asarray(robot.v_max, float) * self.options.dt
        self._neg_step = -self.step_max
        self._all_limited = bool(
            m.nq == nv
            and np.array_equal(self.lim_v, np.arange(nv))
            and np.array_equal(self.lim_q, np.arange(nv))
        )
        self.q_posture = np.array(robot.q_home, float)
        self._difference = _lie.bound_ops(m)[0]
        o = self.options
        self._w_p = float(o.posture_weight)
        self._fade2 = 1.0 / float(o.posture_fade) ** 2
        self._mu0 = float(o.damping)
        self._lm = float(o.lm_damping)
        self.set_free_axes(free_axes)
        self.target = pin.SE3.Identity()
        self.target_inv = pin.SE3.Identity()
        # Filled by evaluate / assemble.
        self.J = np.zeros((6, nv))
        self.M = pin.SE3.Identity()
        self.e6 = np.zeros(6)
        self.position_error = np.inf
        self.orientation_error = np.inf
        self.H = np.zeros((nv, nv))
        self.g = np.zeros(nv)
        self.lb = -self.step_max.copy()
        self.ub = self.step_max.copy()
        self.Jw = np.zeros((len(self.rows), nv))

    # -- configuration of the task -------------------------------------------------------------

    def set_free_axes(self, free_axes) -> None:
        """Set which tool-frame rotation axes the task leaves free ((3,) bool or None)."""
        self.rows = constrained_rows(free_axes)
        o = self.options
        w = np.full(len(self.rows), np.sqrt(o.orientation_weight))
        w[:3] = np.sqrt(o.position_weight)
        self.sqrt_w = w
        self._weighted = bool(np.any(w != 1.0))
        self._all_rows = len(self.rows) == 6
        self._rot_rows = self.rows[3:]

    def set_target(self, target: pin.SE3) -> None:
        """Set the target tool pose T* (base frame)."""
        self.target = target
        self.target_inv = target.inverse()

    def set_posture(self, q_posture: np.ndarray) -> None:
        """Set the posture the posture term pulls towards ((nq,), default ``q_home``)."""
        self.q_posture = np.array(q_posture, float)

    # -- the two stages of an iteration --------------------------------------------------------

    def evaluate(self, q: np.ndarray) -> None:
        """Tool pose, frame Jacobian (LOCAL) and task error at ``q`` (one kinematics pass)."""
        model, data, fid = self.model, self.data, self.frame_id
        pin.computeJointJacobians(model, data, q)
        self.tool = pin.updateFramePlacement(model, data, fid)
        # (6, nv) even for a 1-DOF arm, whose Jacobian Pinocchio returns as a (6,) vector
        self.J = pin.getFrameJacobian(model, data, fid, _LOCAL).reshape(6, -1)
        self.update_error()

    def update_error(self) -> None:
        """Recompute the error of the last evaluated pose against the current target."""
        M = self.target_inv * self.tool
        self.M = M
        e6 = pin.log6(M).vector
        self.e6 = e6
        t = M.translation
        self.position_error = math.sqrt(t.dot(t))
        r = e6[3:] if self._all_rows else e6[self._rot_rows]
        self.orientation_error = math.sqrt(r.dot(r))

    def assemble(self, q: np.ndarray) -> None:
        """Fill ``H``, ``g``, ``lb``, ``ub`` at ``q`` (after :meth:`evaluate` at ``q``)."""
        jl = pin.Jlog6(self.M)
        if self._all_rows:
            e = self.e6
        else:
            jl = jl[self.rows]
            e = self.e6[self.rows]
        if self._weighted:
            jl = jl * self.sqrt_w[:, None]
            e = e * self.sqrt_w
        jw = jl.dot(self.J)
        self.Jw = jw
        jwt = jw.T
        H = jwt.dot(jw)
        ee = e.dot(e)
        g = jwt.dot(e)
        if self._w_p > 0.0:
            w_p = self._w_p * min(1.0, ee * self._fade2)
            g -= w_p * self._difference(q, self.q_posture)
        else:
            w_p = 0.0
        H.ravel()[:: self.nv + 1] += self._mu0 + self._lm * ee + w_p
        self.H = H
        self.g = g
        if self._all_limited:
            self.lb = np.maximum(self._neg_step, self.lo - q)
            self.ub = np.minimum(self.step_max, self.hi - q)
        else:
            lb = self._neg_step.copy()
            ub = self.step_max.copy()
            if self.lim_v.size:
                qa = q[self.lim_q]
                lv = self.lim_v
                lb[lv] = np.maximum(lb[lv], self.lo - qa)
                ub[lv] = np.minimum(ub[lv], self.hi - qa)
            self.lb, self.ub = lb, ub

    def avoidance_step(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``dq`` plus a limit-avoidance step in the null space of the task (after
        :meth:`assemble` at ``q``): each limited joint closer than ``limit_avoidance_zone`` ×
        its range to a (margin-tightened) bound is pushed away by ``limit_avoidance_gain`` ×
        its depth in that zone, projected on the null space of the weighted task Jacobian so
        the task is unchanged to first order, then clipped into the step bounds. ``dq``
        itself when no joint is in the zone or the task leaves no null space."""
        zone = self.avoid_zone
        if zone is None or not self.lim_v.size:
            return dq
        qa = q[self.lim_q]
        near_lo = zone - (qa - self.lo)
        near_hi = zone - (self.hi - qa)
        if near_lo.max() <= 0.0 and near_hi.max() <= 0.0:
            return dq
        push = np.zeros(self.nv)
        push[self.lim_v] = np.maximum(near_lo, 0.0) - np.maximum(near_hi, 0.0)
        Jw = self.Jw
        if Jw.shape[0] >= self.nv:
            return dq
        # Null-space projection of the push: push − Jw⁺ (Jw push).
        corr = np.linalg.lstsq(Jw, Jw @ push, rcond=None)[0]
        step = dq + self.avoid_gain * (push - corr)
        return np.minimum(np.maximum(step, self.lb), self.ub)

    def to_qpsolvers(self) -> qpsolvers.Problem:
        """A copy of the current QP as ``qpsolvers.Problem(P=H, q=g, lb=lb, ub=ub)``."""
        import qpsolvers  # deferred: 0.3 s of start-up, and only for cross-checks

        return qpsolvers.Problem(
            P=self.H.copy(), q=self.g.copy(), lb=self.lb.copy(), ub=self.ub.copy()
        )


def build_ik_problem(
    robot: Robot,
    q: np.ndarray,
    target: pin.SE3,
    options: IkOptions | None = None,
    free_axes=None,
) -> qpsolvers.Problem:
    """The QP of one differential-IK step at ``q`` towards ``target`` (base frame).

    Returns a :class:`qpsolvers.Problem` (``P``, ``q``, ``lb``, ``ub``) whose solution is the
    tangent step ``dq`` [rad or m] to apply as ``pinocchio.integrate(model, q, dq)``.
    """
    q = np.asarray(q, float)
    if q.shape != (robot.model.nq,) or not np.all(np.isfinite(q)):
        raise IkInputError(f"q must be a finite ({robot.model.nq},) array, got shape {q.shape}")
    if not isinstance(target, pin.SE3):
        raise IkInputError(f"target must be a pinocchio.SE3, got {type(target).__name__}")
    problem = IkProblem(robot, options, free_axes)
    problem.set_target(target)
    problem.evaluate(q)
    problem.assemble(q)
    return problem.to_qpsolvers()
