"""Execute a plan in MuJoCo: :func:`simulate` runs the phases and measures what happened.

Order of a run: build the model (:mod:`irmt.sim.model`), the phases and the 1 kHz
reference (:mod:`irmt.sim.phases`), put the arm at the trajectory's first posture with the
gripper open and the fixture at its ``initial_q``, then step: every step writes the arm's
set-points and the gripper command (the attachment's weld is switched on at the grasp dwell's
first step, at the relative pose the tool and the handle have then, and off at the release),
and watches the contacts (arm geoms against fixture geoms; the gripper against the grasped
handle or body is the intended one, every other pair is an *unintended contact*, recorded at
every ``CONTACT_EVERY`` steps (2 ms) with its force; the intended ones' forces are read every
``FORCE_EVERY`` steps).
States are
recorded at ``output_rate_hz``. A state that is not finite, a speed above ``max_speed`` or
MuJoCo's bad-acceleration warning ends the run as failed, reason "unstable: ...".

Then the measures: the task (:mod:`irmt.sim.tasks`, from the object's state alone),
tracking (the largest joint error and tool position error against the reference), safety
(unintended contacts, the peak contact force between the arm and the fixture, the grasp's slip:
how far the grasp point moved in the tool frame between the end of the grasp dwell and the end
of the interaction). ``failure_reason``, when the task failed, names the first cause found in
this order: instability, an unintended contact, binding (the object resisted the path: tool
error or slip above 2 cm while held), a lost grasp, else the task rule's shortfall.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from irmt.sim.errors import SimInputError
from irmt.sim.model import (
    GEOM_ARM,
    GEOM_FIXTURE,
    GEOM_GRIPPER,
    GEOM_HANDLE,
    GEOM_OBSTACLE,
    OBSTACLE_PREFIX,
    SimModel,
    SimOptions,
    build_model,
    import_mujoco,
)
from irmt.sim.phases import PHASES, plan_phases, reference
from irmt.sim.result import SimResult
from irmt.sim.tasks import RULES, measure_task, task_rule_for
from retarget.objects import Fixture, FixtureError, build_fixture
from retarget.planfile.reader import PlanFile, PlanFileError

__all__ = ["BINDING_ERROR", "load_fixture", "retreat_path", "simulate"]

log = logging.getLogger(__name__)

BINDING_ERROR = 0.02  # [m] tool error or slip that, while held, means the object resisted
FORCE_EVERY = 10  # steps between force readings of the intended (grasp) contacts
CONTACT_EVERY = 2  # steps between contact checks (500 Hz; the controller runs every step)


def load_fixture(plan: Mapping[str, Any]) -> Any:
    """The plan's fixture: its ``fixture`` entry, else one built from its command and start."""
    _check_fields(plan)
    try:
        if plan.get("fixture"):
            return Fixture.from_json(plan["fixture"])
        cmd = plan.get("command") or {}
        obj, motion = cmd.get("object"), cmd.get("motion")
        if not obj or not motion:
            raise SimInputError("the plan names no object to act on (command.object); re-plan")
        traj = (plan.get("prediction") or {}).get("trajectory")
        if traj is None:
            raise SimInputError("the plan carries no prediction trajectory; re-plan")
        return build_fixture(
            obj,
            motion,
            np.asarray(plan["start_point"], float),
            float(plan["bearing"]),
            np.asarray(traj),
        )
    except FixtureError as exc:
        raise SimInputError(f"the plan's object: {exc}") from None


def _check_fields(plan: Mapping[str, Any]) -> None:
    """The fields the simulator reads, by path, before any model is built: the plan file's
    checks (schema, types, finite numbers, times that do not decrease, q rows as wide as the
    joint names), then the command, the waypoints and the phases."""
    if not isinstance(plan, Mapping) or "joint_names" not in plan:
        raise SimInputError("not a plan.json (no joint_names); give the file `irmt plan` wrote")
    try:
        PlanFile.from_json(plan, origin="plan")
    except PlanFileError as exc:
        raise SimInputError(str(exc).removeprefix("plan: ")) from None
    if not isinstance(plan.get("success"), bool):
        raise SimInputError(
            f"success: expected true or false, got {plan.get('success')!r}; write the plan with"
            " `irmt plan`"
        )
    cmd = plan.get("command")
    if cmd is not None and (
        not isinstance(cmd, Mapping)
        or not all(
            isinstance(cmd.get(k), (str, type(None))) for k in ("action", "object", "motion")
        )
    ):
        raise SimInputError(
            f"command: expected an object with text action, object and motion, got {cmd!r}"
        )
    if not plan["waypoints"]:
        raise SimInputError("waypoints: the plan has none; write the plan with `irmt plan`")
    phases = plan.get("phases")
    if phases is not None and not isinstance(phases, list):
        raise SimInputError(
            f"phases: expected a list of phase objects, got {type(phases).__name__}"
        )
    for i, ph in enumerate(phases or ()):
        if not isinstance(ph, Mapping):
            raise SimInputError(f"phases[{i}]: expected an object, got {type(ph).__name__}")
        for key in ("t0", "t1", "t_start", "t_end", "start", "end"):
            v = ph.get(key)
            if v is not None and (
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            ):
                raise SimInputError(f"phases[{i}].{key}: expected a finite time [s], got {v!r}")


def _check_limits(plan: Mapping[str, Any], sm: SimModel) -> None:
    """Every trajectory sample within the joint limits MuJoCo compiled from the URDF (a plan
    beyond them was executed clipped and judged as if it had been followed)."""
    m = sm.model
    q = np.asarray(plan["trajectory"]["q"], float)
    for k, name in enumerate(sm.joint_names):
        j = m.joint(name).id
        if not m.jnt_limited[j] or k >= q.shape[1]:
            continue
        lo, hi = m.jnt_range[j]
        bad = np.flatnonzero((q[:, k] < lo - 1e-6) | (q[:, k] > hi + 1e-6))
        if bad.size:
            i = int(bad[0])
            raise SimInputError(
                f"trajectory.q[{i}][{k}] = {q[i, k]:.6g}: joint {name!r} beyond its limits"
                f" [{lo:.4g}, {hi:.4g}] in the URDF; write the plan with `irmt plan`"
            )


def _check_plan(plan: Mapping[str, Any]) -> None:
    _check_fields(plan)
    if not plan.get("success"):
        f = plan.get("failure") or {}
        raise SimInputError(
            f"the plan failed (success false: waypoint {f.get('waypoint')}, {f.get('reason')}); "
            "the simulator executes successful plans only: re-plan (another distance or point"
            " count)"
        )
    if not (plan.get("trajectory") or {}).get("t"):
        raise SimInputError("the plan has no trajectory; re-plan until it succeeds")


def _rotation_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    mujoco = import_mujoco()
    q_t, q_c, q_e = np.zeros(4), np.zeros(4), np.zeros(4)
    mujoco.mju_mat2Quat(q_t, r_target.ravel())
    mujoco.mju_mat2Quat(q_c, r.ravel())
    mujoco.mju_negQuat(q_c, q_c)
    mujoco.mju_mulQuat(q_e, q_t, q_c)
    v = np.zeros(3)
    mujoco.mju_quat2Vel(v, q_e, 1.0)
    return v


def retreat_path(
    sm: SimModel,
    q_end: np.ndarray,
    direction_local: np.ndarray | None,
    distance: float,
    samples: int = 12,
) -> np.ndarray:
    """(samples, nq): joint postures backing the tool ``distance`` [m] out along the approach
    (``direction_local``, tool frame; None: the tool's z axis) from ``q_end``, orientation kept
    (damped least squares on the MuJoCo model, clipped to the joint limits)."""
    mujoco = import_mujoco()
    m = sm.model
    d = mujoco.MjData(m)
    d.qpos[sm.arm_qpos] = q_end
    mujoco.mj_kinematics(m, d)
    p0 = d.xpos[sm.tool_body].copy()
    r0 = d.xmat[sm.tool_body].reshape(3, 3).copy()
    local = np.array([0.0, 0.0, 1.0]) if direction_local is None else np.asarray(direction_local)
    back = -(r0 @ local)
    lo = m.jnt_range[[m.joint(n).id for n in sm.joint_names]]
    limited = m.jnt_limited[[m.joint(n).id for n in sm.joint_names]].astype(bool)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    q = np.asarray(q_end, float).copy()
    out = [q.copy()]
    for s in np.linspace(0.0, 1.0, samples)[1:]:
        target = p0 + s * distance * back
        for _ in range(15):
            d.qpos[sm.arm_qpos] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            err = np.concatenate(
                [
                    target - d.xpos[sm.tool_body],
                    _rotation_error(r0, d.xmat[sm.tool_body].reshape(3, 3)),
                ]
            )
            if np.linalg.norm(err) < 1e-5:
                break
            mujoco.mj_jacBody(m, d, jp, jr, sm.tool_body)
            jac = np.vstack([jp, jr])[:, sm.arm_dof]
            dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
            q = q + dq
            q[limited] = np.clip(q[limited], lo[limited, 0], lo[limited, 1])
        out.append(q.copy())
    return np.asarray(out)


def _finite(a: Any) -> Any:
    """A JSON-ready list of ``a`` rounded to 1e-7, non-finite values as None (null)."""
    return _clean(np.asarray(a, float).round(7).tolist())


def _clean(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, list):
        return [_clean(v) for v in x]
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    return x


def simulate(
    plan: Mapping[str, Any],
    options: SimOptions | None = None,
    *,
    fixture: Any = None,
    model: SimModel | None = None,
) -> SimResult:
    """Execute ``plan`` (a plan.json dict) in MuJoCo and measure it; see the module docstring.

    ``fixture``: the object (default: the plan's, see :func:`load_fixture`); ``model``: a model
    already built for this plan and fixture (its perturbation included). Raises
    :class:`SimInputError` for a failed plan or one without an object; an unstable run is a
    failed result, not an exception."""
    mujoco = import_mujoco()
    opts = options or SimOptions()
    _check_plan(plan)
    fx = fixture if fixture is not None else load_fixture(plan)
    sm = model if model is not None else build_model(plan, fx, opts)
    _check_limits(plan, sm)
    m = sm.model
    d = mujoco.MjData(m)
    phases = plan_phases(plan)
    grasping = fx.grasp.kind != "none"
    q_end = np.asarray(plan["trajectory"]["q"][-1], float)
    retreat = None
    if grasping and not phases.complete:
        retreat = retreat_path(sm, q_end, phases.approach_dir, opts.retreat_distance)
    ref = reference(
        plan,
        phases,
        float(m.opt.timestep),
        grasp_dwell=opts.grasp_dwell if grasping else 0.0,
        release_dwell=opts.release_dwell if grasping else 0.0,
        ease=opts.ease,
        settle=opts.settle,
        retreat=retreat,
        retreat_time=opts.retreat_time,
    )
    close = ref.close & grasping
    # initial state
    d.qpos[sm.arm_qpos] = ref.q[0]
    if len(sm.finger_qpos):
        d.qpos[sm.finger_qpos] = sm.finger_open
    for name, value in fx.initial_q.items():
        if name in sm.fixture_qpos and sm.fixture_joint_kind[name] != "free":
            d.qpos[sm.fixture_qpos[name]] = value
    mujoco.mj_forward(m, d)
    # bookkeeping
    gb = sm.fixture_bodies[fx.grasp.body]
    g_local = np.asarray(fx.grasp.position, float)
    gc = sm.geom_class
    every = max(1, round(1.0 / (opts.output_rate_hz * m.opt.timestep)))
    ratio = sm.kv / sm.kp
    unintended: dict[tuple[str, str], dict] = {}
    peak_force = 0.0
    force6 = np.zeros(6)
    rec: dict[str, list] = {
        k: []
        for k in ("t", "phase", "q", "q_ref", "tool", "grip", "slip", "held", "fq", "energy", "i")
    }
    fq_names = list(sm.fixture_qpos)
    offset0 = None
    unstable = None
    welded = False
    n = ref.n
    wall0, cpu0 = time.perf_counter(), time.process_time()
    # set-points of every step, precomputed: arm q_ref + (kv/kp) q̇_ref, fingers open / closed
    ctrl_all = np.zeros((n, m.nu))
    ctrl_all[:, sm.arm_act] = ref.q + ratio * ref.qd
    if len(sm.finger_act):
        # the fingers' set-point moves at grip_speed [m/s] (a real hand's), never in one step
        travel = float(np.max(np.abs(sm.finger_open - sm.finger_closed))) or 1.0
        step = opts.grip_speed * float(m.opt.timestep) / travel
        s, shut = 0.0, np.empty(n)
        for i in range(n):
            s = min(1.0, s + step) if close[i] else max(0.0, s - step)
            shut[i] = s
        ctrl_all[:, sm.finger_act] = sm.finger_open + shut[:, None] * (
            sm.finger_closed - sm.finger_open
        )
    # contact pair classes: 1 intended (gripper - grasped handle/body), 2 unintended (arm - fixture)
    armlike = np.isin(gc, (GEOM_ARM, GEOM_GRIPPER))
    fixlike = np.isin(gc, (GEOM_HANDLE, GEOM_FIXTURE, GEOM_OBSTACLE))
    pairs = np.zeros((m.ngeom, m.ngeom), np.int8)
    pairs[np.ix_(armlike, fixlike)] = 2
    pairs[np.ix_(gc == GEOM_GRIPPER, gc == GEOM_HANDLE)] = 1
    pairs = np.maximum(pairs, pairs.T)
    ctrl = d.ctrl
    for i in range(n):
        ctrl[:] = ctrl_all[i]
        if sm.weld >= 0 and close[i] != welded:
            if close[i]:
                # weld at the current relative pose: body2 (grasped) in body1 (tool) frame
                p1, r1 = d.xpos[sm.tool_body], d.xmat[sm.tool_body].reshape(3, 3)
                p2, r2 = d.xpos[gb], d.xmat[gb].reshape(3, 3)
                rel_p = r1.T @ (p2 - p1)
                rel_q = np.zeros(4)
                mujoco.mju_mat2Quat(rel_q, (r1.T @ r2).ravel())
                m.eq_data[sm.weld, :3] = 0.0
                m.eq_data[sm.weld, 3:6] = rel_p
                m.eq_data[sm.weld, 6:10] = rel_q
                m.eq_data[sm.weld, 10] = 1.0
            d.eq_active[sm.weld] = int(close[i])
            welded = bool(close[i])
        mujoco.mj_step(m, d)
        nc = d.ncon if (i % CONTACT_EVERY == 0 or i % every == 0) else 0
        held_now = False
        if nc:
            geoms = d.contact.geom[:nc]
            kind = pairs[geoms[:, 0], geoms[:, 1]]
            if kind.any():
                held_now = bool((kind == 1).any())
                hit = kind == 2
                if hit.any() or i % FORCE_EVERY == 0:
                    for k in np.flatnonzero(kind):
                        mujoco.mj_contactForce(m, d, int(k), force6)
                        f = abs(float(force6[0]))
                        peak_force = max(peak_force, f)
                        if not hit[k]:
                            continue
                        g0, g1 = int(geoms[k, 0]), int(geoms[k, 1])
                        ga, gf = (g0, g1) if armlike[g0] else (g1, g0)
                        link = m.body(int(m.geom_bodyid[ga])).name
                        obstacle = gc[gf] == GEOM_OBSTACLE
                        prefix = OBSTACLE_PREFIX if obstacle else "fx_"
                        body = m.body(int(m.geom_bodyid[gf])).name.removeprefix(prefix)
                        e = unintended.get((link, body))
                        if e is None:
                            unintended[(link, body)] = {
                                "link": link,
                                "body": body,
                                "kind": "obstacle" if obstacle else "fixture",
                                "shape": m.geom(gf).name.removeprefix(prefix),
                                "phase": PHASES[int(ref.phase[i])],
                                "t_first": round(float(d.time), 4),
                                "count": 1,
                                "peak_force": round(f, 3),
                            }
                        else:
                            e["count"] += 1
                            e["peak_force"] = round(max(e["peak_force"], f), 3)
        if i % every == 0 or i == n - 1:
            if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
                unstable = f"state not finite at t={d.time:.3f} s"
            elif np.abs(d.qvel).max() > opts.max_speed:
                j = int(np.abs(d.qvel).argmax())
                body = m.body(int(m.dof_bodyid[j])).name.removeprefix("fx_")
                unstable = (
                    f"speed {abs(d.qvel[j]):.1f} > {opts.max_speed} of body {body} (dof {j}) at "
                    f"t={d.time:.3f} s during {PHASES[int(ref.phase[i])]}"
                )
            elif d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
                unstable = f"MuJoCo bad acceleration at t={d.time:.3f} s"
            pt = d.xpos[sm.tool_body].copy()
            rt = d.xmat[sm.tool_body].reshape(3, 3)
            gp = d.xpos[gb] + d.xmat[gb].reshape(3, 3) @ g_local
            off = rt.T @ (gp - pt)
            ph = PHASES[int(ref.phase[i])]
            if ph == "interaction" and offset0 is None:
                offset0 = off
            rec["slip"].append(float(np.linalg.norm(off - offset0)) if offset0 is not None else 0.0)
            rec["t"].append(float(d.time))
            rec["phase"].append(ph)
            rec["i"].append(i)
            rec["q"].append(d.qpos[sm.arm_qpos].copy())
            rec["q_ref"].append(ref.q[i].copy())
            rec["tool"].append(pt)
            rec["grip"].append(
                float(d.qpos[sm.finger_qpos].sum()) if len(sm.finger_qpos) else float(welded)
            )
            rec["held"].append(held_now or welded)
            rec["fq"].append(d.qpos.copy())
            if opts.energy:
                rec["energy"].append(float(d.energy[0] + d.energy[1]))
            if unstable:
                break
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    sim_time = float(d.time)
    return _finish(
        plan,
        fx,
        sm,
        opts,
        ref,
        rec,
        fq_names,
        unintended,
        peak_force,
        unstable,
        (wall, cpu),
        sim_time,
        mujoco,
    )


PUSH_DISTANCE = 0.01  # [m] the object moved this much before the grasp closed: it was pushed
PUSH_ANGLE = 0.05  # [rad]


def _pushed_before_grasp(fx: Any, phase: np.ndarray, joints: dict, bodies: dict) -> str | None:
    """Why the object moved before the gripper closed on it (None when it did not)."""
    first = np.flatnonzero(np.isin(phase, ["grasp", "interaction"]))
    if not first.size:
        return None
    k = int(first[0])
    if fx.grasp.body in bodies:
        p = np.asarray(bodies[fx.grasp.body])
        moved = float(np.linalg.norm(p[k] - p[0]))
        if moved > PUSH_DISTANCE:
            return (
                f"pushed before the grasp: {fx.grasp.body} moved {100 * moved:.1f} cm during the"
                " approach (the open hand swept into it)"
            )
    if fx.task_joint in joints:
        v = np.asarray(joints[fx.task_joint])
        moved = float(abs(v[k] - v[0]))
        kind = fx.joints[fx.task_joint].kind
        if moved > (PUSH_DISTANCE if kind == "prismatic" else PUSH_ANGLE):
            unit = "m" if kind == "prismatic" else "rad"
            return (
                f"pushed before the grasp: {fx.task_joint} moved {moved:.3f} {unit} during the"
                " approach"
            )
    return None


def _finish(
    plan,
    fx,
    sm,
    opts,
    ref,
    rec,
    fq_names,
    unintended,
    peak_force,
    unstable,
    times,
    sim_time,
    mujoco,
) -> SimResult:
    wall, cpu = times
    m = sm.model
    q = np.asarray(rec["q"])
    q_ref = np.asarray(rec["q_ref"])
    tool = np.asarray(rec["tool"])
    # the reference tool path (kinematics of q_ref)
    d2 = mujoco.MjData(m)
    tool_ref = np.zeros_like(tool)
    for k, qr in enumerate(q_ref):
        d2.qpos[sm.arm_qpos] = qr
        mujoco.mj_kinematics(m, d2)
        tool_ref[k] = d2.xpos[sm.tool_body]
    phase = np.asarray(rec["phase"])
    fq = np.asarray(rec["fq"])
    joints, bodies, fixture_q = {}, {}, {}
    for name in fq_names:
        a = sm.fixture_qpos[name]
        if sm.fixture_joint_kind[name] == "free":
            body = next(b.name for b in fx.bodies if b.joint.name == name)
            pos = fq[:, a : a + 3]
            quat = fq[:, a + 3 : a + 7][:, [1, 2, 3, 0]]  # MuJoCo (w, x, y, z) -> (x, y, z, w)
            bodies[body] = pos
            fixture_q[name] = _finite(np.hstack([pos, quat]))
        else:
            joints[name] = fq[:, a]
            fixture_q[name] = _finite(fq[:, a])
    states_for_task = {
        "phase": phase,
        "joints": joints,
        "bodies": bodies,
        "tool": tool,
        "held": np.asarray(rec["held"], bool),
        "slip": np.asarray(rec["slip"]),
        "mount": sm.mount,
    }
    moving = np.isin(phase, ["approach", "grasp", "interaction"])
    jerr = np.abs(q - q_ref).max(axis=1) if len(q) else np.zeros(0)
    terr = np.linalg.norm(tool - tool_ref, axis=1) if len(q) else np.zeros(0)
    inter = phase == "interaction"
    slip = float(np.max(np.asarray(rec["slip"])[inter])) if inter.any() else 0.0
    if unstable:
        outcome = None
        completed = False
    else:
        outcome = measure_task(plan, fx, states_for_task)
        completed = outcome.completed
    pushed = _pushed_before_grasp(fx, phase, joints, bodies)
    reason = None
    if unstable:
        reason = f"unstable: {unstable}"
    elif not completed:
        hits = [
            c
            for c in unintended.values()
            if c["phase"] in ("settle", "transit", "approach", "grasp", "interaction")
        ]
        held_inter = np.asarray(rec["held"], bool)[inter]
        t_err_inter = float(terr[inter].max()) if inter.any() else 0.0
        if hits:
            c = hits[0]
            what = (
                f"obstacle {c['body']}"
                if c.get("kind") == "obstacle"
                else f"fixture body {c['body']} ({c['shape']})"
            )
            reason = (
                f"unintended contact: arm link {c['link']} hit {what} at t={c['t_first']} s"
                f" during {c['phase']}, peak {c['peak_force']:.0f} N"
            )
        elif pushed is not None:
            reason = pushed
        elif (
            fx.grasp.kind != "none"
            and inter.any()
            and held_inter[: max(1, len(held_inter) // 2)].all()
            and (t_err_inter > BINDING_ERROR or slip > BINDING_ERROR)
        ):
            reason = (
                "binding: the object resisted the planned path "
                f"(tool error {100 * t_err_inter:.1f} cm,"
                f" grasp slip {100 * slip:.1f} cm, peak contact force {peak_force:.0f} N)"
            )
        elif fx.grasp.kind != "none" and inter.any() and not held_inter.all():
            k = int(np.flatnonzero(~held_inter)[0])
            reason = (
                f"grasp lost at t={np.asarray(rec['t'])[inter][k]:.3f} s (slip {100 * slip:.1f} cm)"
            )
        else:
            reason = f"task: {outcome.detail}"
    summary: dict[str, Any] = {}
    if outcome is not None:
        summary.update(outcome.to_json())
    else:
        rule = task_rule_for(fx, str((plan.get("command") or {}).get("motion", "")))
        summary.update(
            {
                "task_completed": False,
                "task_rule": RULES[rule],
                "task_rule_id": rule,
                "task_measure": 0.0,
                "task_required": 0.0,
                "task_commanded": 0.0,
                "task_unit": "-",
                "task_detail": "the simulation went unstable",
            }
        )
    summary.update(
        {
            "failure_reason": reason,
            "grasp": sm.grasp,
            "grasp_used": fx.grasp.kind != "none",
            "unintended_contacts": list(unintended.values()),
            "peak_contact_force": float(peak_force),
            "grasp_slip": slip,
            "max_joint_error": float(jerr[moving].max()) if moving.any() else 0.0,
            "max_tool_error": float(terr[moving].max()) if moving.any() else 0.0,
            "real_time_factor": float(sim_time / wall) if wall > 0 else None,
            "real_time_factor_cpu": float(sim_time / cpu) if cpu > 0 else None,
            "sim_time": sim_time,
            "wall_time": float(wall),
            "timestep": float(m.opt.timestep),
            "mujoco_version": mujoco.__version__,
            "model": {
                "robot": plan.get("robot"),
                "urdf": sm.urdf,
                "tool_frame": plan.get("tool_frame"),
                "fixture": fx.kind,
                "object": fx.object_name,
                "fallback_note": fx.fallback_note,
                "nbody": int(m.nbody),
                "ngeom": int(m.ngeom),
                "nv": int(m.nv),
                "controller": "position actuators (kp, kv) + gravity compensation, 1 kHz",
                "kp": [float(v) for v in sm.kp],
                "kv": [float(v) for v in sm.kv],
                "mount": sm.mount.tolist(),
            },
            "command": plan.get("command"),
            "points": plan.get("points"),
            "phase_source": plan_phases(plan).source,
            "options": opts.to_json(),
            "notes": list(sm.notes) + ([fx.fallback_note] if fx.fallback_note else []),
        }
    )
    states = {
        "rate_hz": opts.output_rate_hz,
        "joint_names": list(sm.joint_names),
        "t": _finite(rec["t"]),
        "phase": list(rec["phase"]),
        "q": _finite(q),
        "q_ref": _finite(q_ref),
        "tool": _finite(tool),
        "tool_ref": _finite(tool_ref),
        "fixture_q": fixture_q,
        "gripper": _finite(rec["grip"]),
        "slip": _finite(rec["slip"]),
    }
    if opts.energy:
        states["energy"] = _finite(rec["energy"])
    return SimResult(summary=_clean(summary), states=states, plan=dict(plan))
