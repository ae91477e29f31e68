"""IK along 32 waypoints and TOPP-RA timing: irmt beside pink, Drake and a plain DLS loop.

For Panda and UR5 × "pull open drawer", "revolute open cupboard", "mix bowl" at 0.6 and 0.8 m
(32 points, built by ``retarget.path.waypoints.build_waypoints`` from the motion templates and grasp
presets, without the pre-grasp pose), every solver gets the same waypoints and starts from the
robot's home posture:

- ``irmt 1 start``: ``solve_path`` with one start (home) and one attempt at the first pose, no
  backward starts and no self-collision check — the same work as the peers (one local solve
  along the path);
- ``irmt default``: ``solve_path`` with the default options, what ``plan_interaction`` runs:
  starts tried in turn until one's whole path succeeds (home first), backward starts if none
  does, the self-collision check of the kept path;
- ``irmt least of 3``: the least joint travel among the first 3 starts whose paths succeed;
- ``pink+daqp``: pink's ``solve_ik`` with a ``FrameTask`` and a ``PostureTask``, configuration
  and velocity limits, iterated per waypoint as its users write it;
- ``drake``: ``DoDifferentialInverseKinematics`` (pose overload) on a ``MultibodyPlant`` of the
  same URDF, iterated per waypoint, ``q += v dt`` (the full pose: its end-effector velocity
  flags diverge on a free axis, see ``run_drake``);
- ``pin DLS``: damped least squares on the same Pinocchio model, clamped to the limits.

Each iterates a waypoint until the position error ≤ 1e-6 m and the orientation error (constrained
axes) ≤ 1e-5 rad, or gives up after 50 iterations (300 for the first pose); a waypoint counts as
reached at ≤ 0.01 mm and ≤ 0.01°. Errors are measured afterwards by forward kinematics, the same
way for all. Times are medians over ``--repeat`` rounds in this process, the solvers taking
turns within each round so that all see the same machine load. TOPP-RA is timed on the
``irmt default`` joint path.

Run: ``python benchmarks/plan_speed.py [--repeat 7] [--height 0.5] [--no-peers]``.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time
import warnings
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pinocchio as pin

import robots
from predictor.templates import motion_template
from retarget.ik import IkOptions, solve_path
from retarget.ik.problem import IkProblem
from retarget.ik.solver import DifferentialIk
from retarget.path.grasp import grasp_presets
from retarget.path.waypoints import build_waypoints
from retarget.timing.limits import check_limits
from retarget.timing.toppra import time_parameterize

MOTIONS = {
    "pull open drawer": "pull open",
    "revolute open cupboard": "revolute open",
    "mix bowl": "mix",
}
ROBOTS = ("panda", "ur5")
DISTANCES = (0.6, 0.8)
TOL_P, TOL_R = 1e-6, 1e-5  # iteration tolerances [m], [rad]
REACHED_P, REACHED_R = 1e-5, np.radians(0.01)  # acceptance: 0.01 mm, 0.01°
MAX_IT, MAX_IT_FIRST = 50, 300
DT = 0.3  # [s] step time of the peers' velocity limits (irmt's default IkOptions.dt)


# --- common measures --------------------------------------------------------------------------


def errors(target: pin.SE3, tool: pin.SE3, free: np.ndarray) -> tuple[float, float]:
    """Position error [m] and orientation error [rad] on the constrained axes."""
    pe = float(np.linalg.norm(tool.translation - target.translation))
    w = pin.log3(target.rotation.T @ tool.rotation)
    return pe, float(np.linalg.norm(w[~free]))


@dataclass
class Outcome:
    """One solver on one path: the time [s] of each repeat and what the last run reached."""

    times: list
    q: np.ndarray  # (W, nq), NaN where the solver gave no configuration
    steps: int = 0  # QP / solver steps of the last run

    def measure(self, robot, poses, free):
        data = robot.new_data()
        pe, re, ok, viol = [], [], [], 0.0
        lo, hi = robot.angle_limits()
        for q, T in zip(self.q, poses, strict=True):
            if not np.all(np.isfinite(q)):
                ok.append(False)
                continue
            p, r = errors(T, robot.tool_pose(q, data), free)
            pe.append(p)
            re.append(r)
            ok.append(p <= REACHED_P and r <= REACHED_R)
            a = robot.angles(q)
            viol = max(viol, float(np.max(np.maximum(lo - a, a - hi))))
        prefix = next((i for i, v in enumerate(ok) if not v), len(ok))
        good = [i for i in range(prefix)]
        wp = max((pe[i] for i in good), default=float("nan"))
        wr = max((re[i] for i in good), default=float("nan"))
        return prefix, wp, wr, max(viol, 0.0)


# --- irmt -------------------------------------------------------------------------------------


def run_irmt(robot, path, options: IkOptions, repeat: int) -> tuple[Outcome, object]:
    times, jp = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        jp = solve_path(robot, path, options)
        times.append(time.perf_counter() - t0)
    q = np.where(np.isfinite(jp.q), jp.q, np.nan)
    return Outcome(times, q, jp.iterations), jp


# --- pink ----------------------------------------------------------------------------------------


def run_pink(robot, poses, free, repeat: int) -> Outcome:
    import pink
    from pink import solve_ik
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    model = robot.model
    cost_r = np.where(free, 0.0, 1.0)
    times, Q, steps = [], None, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        configuration = pink.Configuration(model, model.createData(), robot.q_home.copy())
        ee = FrameTask(robot.tool_frame, position_cost=1.0, orientation_cost=cost_r)
        posture = PostureTask(cost=1e-6)
        posture.set_target(robot.q_home)
        tasks = [ee, posture]
        limits = [ConfigurationLimit(model), VelocityLimit(model, robot.v_max)]
        Q = np.full((len(poses), model.nq), np.nan)
        steps = 0
        for k, T in enumerate(poses):
            ee.set_target(T)
            ok = False
            for _it in range(MAX_IT_FIRST if k == 0 else MAX_IT):
                pe, re = errors(
                    T, configuration.get_transform_frame_to_world(robot.tool_frame), free
                )
                if pe <= TOL_P and re <= TOL_R:
                    ok = True
                    break
                v = solve_ik(configuration, tasks, DT, solver="daqp", limits=limits)
                configuration.integrate_inplace(v, DT)
                steps += 1
            else:
                pe, re = errors(
                    T, configuration.get_transform_frame_to_world(robot.tool_frame), free
                )
                ok = pe <= REACHED_P and re <= REACHED_R
            Q[k] = configuration.q
            if not ok:
                break
        times.append(time.perf_counter() - t0)
    return Outcome(times, Q, steps)


# --- Drake ---------------------------------------------------------------------------------------


class DrakeArm:
    """The robot's URDF in a Drake MultibodyPlant, its extra joints (fingers) held still."""

    def __init__(self, robot):
        from pydrake.math import RigidTransform
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import MultibodyPlant

        logging.getLogger("drake").setLevel(logging.ERROR)  # URDF tags Drake ignores
        self.RigidTransform = RigidTransform
        plant = MultibodyPlant(0.0)
        parser = Parser(plant)
        erd = robots.erd_share()
        parser.package_map().Add("example-robot-data", str(Path(erd).parent))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            (instance,) = parser.AddModels(robot.urdf_path)
        root = plant.GetBodyByName(robot.root_link, instance)
        if root.index() != plant.world_body().index() and not plant.HasJointNamed(
            "world_joint", instance
        ):
            plant.WeldFrames(plant.world_frame(), root.body_frame())
        plant.Finalize()
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.frame = plant.GetFrameByName(robot.tool_frame, instance)
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        # Map our arm joints into Drake's positions; lock the others at the robot's values.
        self.arm_q = np.array(
            [plant.GetJointByName(n, instance).position_start() for n in robot.joint_names]
        )
        self.arm_v = np.array(
            [plant.GetJointByName(n, instance).velocity_start() for n in robot.joint_names]
        )
        self.q_fixed = np.zeros(self.nq)
        for name, value in getattr(robot, "locked", {}).items():
            if plant.HasJointNamed(name, instance):
                self.q_fixed[plant.GetJointByName(name, instance).position_start()] = value
        lo, hi = robot.angle_limits()
        self.q_lo, self.q_hi = self.q_fixed.copy(), self.q_fixed.copy()
        self.q_lo[self.arm_q], self.q_hi[self.arm_q] = lo, hi
        self.v_lim = np.zeros(self.nv)
        self.v_lim[self.arm_v] = robot.v_max

    def full(self, q_arm):
        q = self.q_fixed.copy()
        q[self.arm_q] = q_arm
        return q


def run_drake(robot, poses, free, arm: DrakeArm, repeat: int) -> Outcome:
    from pydrake.multibody.inverse_kinematics import (
        DifferentialInverseKinematicsParameters,
        DoDifferentialInverseKinematics,
    )

    plant, ctx, frame = arm.plant, arm.context, arm.frame
    params = DifferentialInverseKinematicsParameters(arm.nq, arm.nv)
    params.set_time_step(DT)
    params.set_joint_position_limits((arm.q_lo, arm.q_hi))
    params.set_joint_velocity_limits((-arm.v_lim, arm.v_lim))
    params.set_nominal_joint_position(arm.full(robot.angles(robot.q_home)))
    # Drake's end-effector velocity flags drop rows of V_WE expressed in E, but its pose
    # difference is taken in the world frame: with the tool's z row dropped, the tilt error grows
    # at every step (measured on "mix bowl"). Drake users track the full pose instead, which the
    # waypoint gives (a free axis only allows more), so that is what runs here.
    times, Q, steps = [], None, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        q = arm.full(robot.angles(robot.q_home))
        plant.SetPositions(ctx, q)
        Q = np.full((len(poses), robot.nq), np.nan)
        steps = 0
        for k, T in enumerate(poses):
            X = arm.RigidTransform(T.homogeneous)
            ok = False
            for _it in range(MAX_IT_FIRST if k == 0 else MAX_IT):
                Xc = plant.CalcRelativeTransform(ctx, plant.world_frame(), frame)
                pe, re = errors(T, pin.SE3(Xc.GetAsMatrix4()), free)
                if pe <= TOL_P and re <= TOL_R:
                    ok = True
                    break
                res = DoDifferentialInverseKinematics(plant, ctx, X, frame, params)
                steps += 1
                if res.joint_velocities is None:
                    break
                q = q + res.joint_velocities * DT
                plant.SetPositions(ctx, q)
            else:
                Xc = plant.CalcRelativeTransform(ctx, plant.world_frame(), frame)
                pe, re = errors(T, pin.SE3(Xc.GetAsMatrix4()), free)
                ok = pe <= REACHED_P and re <= REACHED_R
            Q[k] = robot.configuration(q[arm.arm_q])
            if not ok:
                break
        times.append(time.perf_counter() - t0)
    return Outcome(times, Q, steps)


# --- plain Pinocchio DLS -------------------------------------------------------------------------


def run_dls(robot, poses, free, repeat: int, damping: float = 1e-4) -> Outcome:
    model = robot.model
    data = model.createData()
    fid = robot.tool_frame_id
    rows = np.concatenate([[0, 1, 2], 3 + np.flatnonzero(~free)])
    lo, hi = robot.angle_limits()
    lim = np.isfinite(lo)
    times, Q, steps = [], None, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        q = robot.q_home.copy()
        Q = np.full((len(poses), model.nq), np.nan)
        steps = 0
        for k, T in enumerate(poses):
            Tinv = T.inverse()
            ok = False
            for _it in range(MAX_IT_FIRST if k == 0 else MAX_IT):
                pin.computeJointJacobians(model, data, q)
                M = Tinv * pin.updateFramePlacement(model, data, fid)
                e = pin.log6(M).vector
                pe, re = errors(T, T * M, free)
                if pe <= TOL_P and re <= TOL_R:
                    ok = True
                    break
                J = (pin.Jlog6(M) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL))[rows]
                dq = -J.T @ np.linalg.solve(J @ J.T + damping * np.eye(len(rows)), e[rows])
                q = pin.integrate(model, q, dq)
                a = robot.angles(q)
                if lim.any() and (np.any(a < lo) or np.any(a > hi)):
                    q = robot.configuration(np.where(lim, np.clip(a, lo, hi), a))
                steps += 1
            else:
                pin.framesForwardKinematics(model, data, q)
                pe, re = errors(T, data.oMf[fid], free)
                ok = pe <= REACHED_P and re <= REACHED_R
            Q[k] = q
            if not ok:
                break
        times.append(time.perf_counter() - t0)
    return Outcome(times, Q, steps)


# --- QP back ends on one step ----------------------------------------------------------------------


def qp_backends(robot, repeat: int = 2000) -> list[tuple[str, float]]:
    """Median time [µs] of one IK step's QP through each back end, on a step whose bounds bind
    (so the direct path cannot skip the solver), and of the unconstrained fast path."""
    import qpsolvers

    o = IkOptions(dt=0.05)  # short steps: the velocity bounds bind on this step
    P = IkProblem(robot, o)
    q = robot.q_home.copy()
    T = robot.tool_pose(q)
    T = pin.SE3(T.rotation, T.translation + np.array([0.3, 0.2, -0.2]))
    P.set_target(T)
    P.evaluate(q)
    P.assemble(q)
    problem = P.to_qpsolvers()
    free_step = -np.linalg.solve(P.H, P.g)
    assert np.any(free_step < P.lb) or np.any(free_step > P.ub)  # the bounds do bind
    out = []

    def clock(name, fn, n=repeat):
        fn()
        ts = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            ts.append((time.perf_counter() - t0) / n * 1e6)
        out.append((name, min(ts)))

    ik = DifferentialIk(robot, o)
    clock("irmt direct (solve1, then daqp.solve)", lambda: ik.backend(P))
    clock(
        "daqp.solve alone",
        lambda: ik.backend._solve(P.H, P.g, ik.backend._A, P.ub, P.lb, ik.backend._sense),
    )
    near = IkProblem(robot, o)  # a tracking step: the bounds do not bind, one solve1 solves it
    near.set_target(pin.SE3(T.rotation, robot.tool_pose(q).translation + 0.005))
    near.evaluate(q)
    near.assemble(q)
    clock("irmt direct, bounds not binding (solve1 only)", lambda: ik.backend(near))
    ikp = DifferentialIk(robot, IkOptions(dt=0.05, solver="proxqp"))
    clock("irmt direct proxqp (dense, updated)", lambda: ikp.backend(P))
    for name in ("daqp", "proxqp", "osqp"):
        if name in qpsolvers.available_solvers:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                n = repeat if name != "osqp" else repeat // 10
                clock(
                    f"qpsolvers.solve_problem(solver={name!r})",
                    lambda name=name: qpsolvers.solve_problem(problem, solver=name),
                    n,
                )
    clock("build the QP (FK, Jacobian, log6, H, g, bounds)", lambda: (P.evaluate(q), P.assemble(q)))
    return out


# --- one case ------------------------------------------------------------------------------------


def _irmt_once(robot, path, options: IkOptions, box: dict | None = None) -> Outcome:
    out, jp = run_irmt(robot, path, options, 1)
    if box is not None:
        box["jp"] = jp
    return out


def bench_case(robot, arm, path, repeat: int, peers: bool):
    """Every solver on one path, ``repeat`` rounds in turn; TOPP-RA on irmt's default path.
    Returns (outcomes by solver, the last trajectory or None, TOPP-RA times [s])."""
    poses, free = list(path.poses), np.asarray(path.free_axes, bool)
    one = IkOptions(
        max_starts=1, first_pose_attempts=1, backward_starts=0, check_self_collision=False
    )
    box: dict = {}
    solvers = {
        "irmt 1 start": partial(_irmt_once, robot, path, one),
        "irmt default": partial(_irmt_once, robot, path, IkOptions(), box),
        "irmt least of 3": partial(_irmt_once, robot, path, IkOptions(least_travel_of=3)),
    }
    if peers:
        solvers["pink+daqp"] = partial(run_pink, robot, poses, free, 1)
        if arm is not None:
            solvers["drake"] = partial(run_drake, robot, poses, free, arm, 1)
        solvers["pin DLS"] = partial(run_dls, robot, poses, free, 1)
    for fn in solvers.values():  # warm-up (imports, first calls), not timed
        fn()
    if box["jp"].reached_count >= 2:
        time_parameterize(robot, box["jp"])
    # Round robin: every solver sees the same machine load over the repeats.
    rows: dict[str, Outcome] = {}
    topp_times: list[float] = []
    tr = None
    for _ in range(repeat):
        for name, fn in solvers.items():
            out = fn()
            if name in rows:
                rows[name].times += out.times
            else:
                rows[name] = out
        jp = box["jp"]
        if jp.reached_count >= 2:
            t0 = time.perf_counter()
            tr = time_parameterize(robot, jp)
            topp_times.append(time.perf_counter() - t0)
    return rows, tr, topp_times


# --- the table -----------------------------------------------------------------------------------


def fmt_row(cols, widths):
    return "  ".join(
        str(c).rjust(w) if i else str(c).ljust(w)
        for i, (c, w) in enumerate(zip(cols, widths, strict=True))
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="runs per solver and case (median)")
    ap.add_argument("--height", type=float, default=0.5, help="start point height [m]")
    ap.add_argument("--no-peers", action="store_true", help="irmt only")
    ap.add_argument("--robots", nargs="*", default=list(ROBOTS))
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger("drake").setLevel(logging.ERROR)
    presets = grasp_presets()

    widths = (24, 17, 10, 8, 10, 10, 8, 7)
    header = (
        "case",
        "solver",
        "median ms",
        "reached",
        "worst mm",
        "worst deg",
        "viol rad",
        "steps",
    )
    print(
        f"IK along 32 waypoints (start {args.height} m high, from home), median of"
        f" {args.repeat}; reached = waypoints within 0.01 mm / 0.01° in order\n"
    )
    print(fmt_row(header, widths))
    print("-" * (sum(widths) + 2 * len(widths)))
    summary = []
    for rname in args.robots:
        robot = robots.load_robot(rname)
        arm = None
        if not args.no_peers:
            try:
                arm = DrakeArm(robot)
            except Exception as exc:  # a benchmark reports, it does not stop
                print(f"# Drake could not load {rname}: {exc}")
        for label, motion in MOTIONS.items():
            for d in DISTANCES:
                path = build_waypoints(
                    np.array([d, 0.0, args.height]),
                    motion_template(motion),
                    presets[motion],
                    robot.approach_axis,
                    robot.closing_axis,
                    points=32,
                    approach=False,
                )
                poses, free = list(path.poses), np.asarray(path.free_axes, bool)
                case = f"{rname} {label.split()[0]} {label.split()[-1]} {d}"
                rows, tr, topp_times = bench_case(robot, arm, path, args.repeat, not args.no_peers)
                med = {}
                for name, out in rows.items():
                    prefix, wp, wr, viol = out.measure(robot, poses, free)
                    med[name] = statistics.median(out.times) * 1e3
                    print(
                        fmt_row(
                            (
                                case,
                                name,
                                f"{med[name]:.3f}",
                                f"{prefix}/32",
                                f"{wp * 1e3:.2e}",
                                f"{np.degrees(wr):.2e}",
                                f"{viol:.1e}",
                                out.steps,
                            ),
                            widths,
                        )
                    )
                    case = ""
                topp_ms, dur, rep = float("nan"), float("nan"), None
                if tr is not None:
                    topp_ms, dur = statistics.median(topp_times) * 1e3, tr.duration
                    rep = check_limits(robot, tr)
                extra = (
                    f"TOPP-RA {topp_ms:.2f} ms, duration {dur:.2f} s, stretch {tr.stretch:.3f},"
                    f" at 1 kHz: v {rep.velocity:.4f}, a {rep.acceleration:.4f} of the limits"
                    if rep is not None
                    else "TOPP-RA: fewer than 2 waypoints reached"
                )
                print(fmt_row(("", "timing", extra, "", "", "", "", ""), widths))
                summary.append((rname, label, d, med, topp_ms))
    if not args.no_peers:
        print("\nspeed-up of irmt (1 start / default) over each peer, per case:")
        for rname, label, d, med, topp in summary:
            parts = []
            for peer in ("pink+daqp", "drake", "pin DLS"):
                if peer in med:
                    parts.append(
                        f"{peer} {med[peer] / med['irmt 1 start']:.1f}× / {med[peer] / med['irmt default']:.1f}×"
                    )
            plan = med["irmt default"] + (topp if np.isfinite(topp) else 0.0)
            print(
                f"  {rname:6s} {label:24s} {d}: "
                + ", ".join(parts)
                + f"; plan (IK + TOPP-RA) {plan:.2f} ms"
            )
    print("\nQP back ends on one Panda IK step whose bounds bind (µs, best of 5):")
    for name, us in qp_backends(robots.load_robot("panda")):
        print(f"  {name:52s} {us:8.2f}")


if __name__ == "__main__":
    main()
