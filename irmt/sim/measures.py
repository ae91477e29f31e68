"""The measures of a run: what the recorded states say happened (see :mod:`irmt.sim.execute`).

The task (:mod:`irmt.sim.tasks`, from the object's state alone), tracking (the largest joint
error [rad or m] and tool position error [m] against the reference), safety (unintended
contacts, the peak contact force [N] between the arm and the fixture, the grasp's slip [m]: how
far the grasp point moved in the tool frame between the end of the grasp dwell and the end of
the interaction), and ``failure_reason``, when the task failed, the first cause found in this
order: instability, an unintended contact, a push before the grasp, binding (the object
resisted the path: tool error or slip above :data:`BINDING_ERROR` while held), a lost grasp,
else the task rule's shortfall.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from irmt.sim.model import SimModel, SimOptions
from irmt.sim.phases import plan_phases
from irmt.sim.result import SimResult
from irmt.sim.tasks import RULES, measure_task, task_rule_for

__all__ = ["BINDING_ERROR", "PUSH_ANGLE", "PUSH_DISTANCE", "measure_run"]

BINDING_ERROR = 0.02  # [m] tool error or slip that, while held, means the object resisted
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


def measure_run(
    plan: Mapping[str, Any],
    fx: Any,
    sm: SimModel,
    opts: SimOptions,
    rec: dict[str, list],
    contacts: tuple[dict[tuple[str, str], dict], float],
    unstable: str | None,
    clocks: tuple[float, float, float],
    mujoco: Any,
) -> SimResult:
    """The :class:`SimResult` of a run from its recorded states ``rec``: the summary (task,
    tracking, safety, the failure's reason, the model) and the states. ``contacts``: (the
    unintended contacts by (arm link, fixture body), the peak contact force [N]);
    ``unstable``: why the run went unstable, or None; ``clocks``: (wall [s], CPU [s],
    simulated [s]) time of the stepping."""
    unintended, peak_force = contacts
    wall, cpu, sim_time = clocks
    fq_names = list(sm.fixture_qpos)
    m = sm.model
    q = np.asarray(rec["q"])
    q_ref = np.asarray(rec["q_ref"])
    tool = np.asarray(rec["tool"])
    tool_ref = _reference_tool(mujoco, sm, q_ref, tool)
    phase = np.asarray(rec["phase"])
    joints, bodies, fixture_q = _fixture_states(sm, fx, np.asarray(rec["fq"]), fq_names)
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
        measured = (inter, terr, slip, peak_force)
        reason = _failure_reason(fx, rec, unintended, pushed, measured, outcome)
    summary = _task_summary(plan, fx, outcome)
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
            "model": _model_summary(plan, fx, sm),
            "command": plan.get("command"),
            "points": plan.get("points"),
            "phase_source": plan_phases(plan).source,
            "options": opts.to_json(),
            "notes": list(sm.notes) + ([fx.fallback_note] if fx.fallback_note else []),
        }
    )
    states = _states(opts, sm, rec, (q, q_ref, tool, tool_ref), fixture_q)
    return SimResult(summary=_clean(summary), states=states, plan=dict(plan))


def _states(
    opts: SimOptions,
    sm: SimModel,
    rec: dict[str, list],
    arrays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    fixture_q: dict[str, Any],
) -> dict[str, Any]:
    """sim.json's ``states``, JSON-ready: times [s], phases, joints (``arrays``: q, q_ref
    [rad or m], tool, tool_ref [m]), the fixture's, the gripper's, the slip [m], the energy
    [J] when recorded."""
    q, q_ref, tool, tool_ref = arrays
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
    return states


def _reference_tool(mujoco: Any, sm: SimModel, q_ref: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """(K, 3) [m] the tool position of every recorded reference posture (kinematics)."""
    m = sm.model
    d2 = mujoco.MjData(m)
    tool_ref = np.zeros_like(tool)
    for k, qr in enumerate(q_ref):
        d2.qpos[sm.arm_qpos] = qr
        mujoco.mj_kinematics(m, d2)
        tool_ref[k] = d2.xpos[sm.tool_body]
    return tool_ref


def _fixture_states(
    sm: SimModel, fx: Any, fq: np.ndarray, fq_names: list[str]
) -> tuple[dict, dict, dict]:
    """(joint values per recorded state by joint, free bodies' positions [m] by body, the
    JSON-ready ``fixture_q``: a joint's values, a free body's position and quaternion x, y, z,
    w) from the recorded ``qpos`` rows ``fq``."""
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
    return joints, bodies, fixture_q


def _failure_reason(
    fx: Any,
    rec: dict[str, list],
    unintended: dict[tuple[str, str], dict],
    pushed: str | None,
    measured: tuple[np.ndarray, np.ndarray, float, float],
    outcome: Any,
) -> str:
    """Why a stable run failed its task, the first cause found: an unintended contact, a push
    before the grasp, binding, a lost grasp, else the task rule's shortfall. ``measured``:
    (interaction states mask, tool errors [m], grasp slip [m], peak contact force [N])."""
    inter, terr, slip, peak_force = measured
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
        return (
            f"unintended contact: arm link {c['link']} hit {what} at t={c['t_first']} s"
            f" during {c['phase']}, peak {c['peak_force']:.0f} N"
        )
    if pushed is not None:
        return pushed
    if (
        fx.grasp.kind != "none"
        and inter.any()
        and held_inter[: max(1, len(held_inter) // 2)].all()
        and (t_err_inter > BINDING_ERROR or slip > BINDING_ERROR)
    ):
        return (
            "binding: the object resisted the planned path "
            f"(tool error {100 * t_err_inter:.1f} cm,"
            f" grasp slip {100 * slip:.1f} cm, peak contact force {peak_force:.0f} N)"
        )
    if fx.grasp.kind != "none" and inter.any() and not held_inter.all():
        k = int(np.flatnonzero(~held_inter)[0])
        return f"grasp lost at t={np.asarray(rec['t'])[inter][k]:.3f} s (slip {100 * slip:.1f} cm)"
    return f"task: {outcome.detail}"


def _task_summary(plan: Mapping[str, Any], fx: Any, outcome: Any) -> dict[str, Any]:
    """The task fields of the summary: the outcome's, or those of an unstable run (the rule
    the plan's motion would have been judged by, nothing measured)."""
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
    return summary


def _model_summary(plan: Mapping[str, Any], fx: Any, sm: SimModel) -> dict[str, Any]:
    """The summary's ``model``: what was simulated (robot, fixture, sizes, controller gains,
    the perturbation mount)."""
    m = sm.model
    return {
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
    }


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
