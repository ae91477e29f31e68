"""The tool on its path and the joint margins over the Table VII grid, before and after.

For every built-in arm (or ``--robots``) × the 7 Table VII commands × 0.6 / 0.8 m × 32 / 16 /
8 / 4 points (``Placement(distance)``, default height), two planners:

- ``round 1``: no limit margin in the IK (``limit_margin_fraction=0``), no densification
  (``path_tolerance=None``): the joint path as the IK leaves it, timed by TOPP-RA;
- ``now``: the defaults (3 % margin, 2 mm / 2° tolerance kept by densification).

Both without the collision world unless ``--collisions`` (the arm alone, as in round 1).

Each successful plan's tool deviation from the straight segments between its waypoints is
measured by FK on the trajectory sampled at 1 kHz (``retarget.path.tolerance``), and its
smallest joint margin (fraction of the joint's range) at the same samples. Prints, per arm and
planner: successes, the deviation distribution (median / 90 % / max [mm], max [deg]), plans
over 2 mm and over 5 mm, the smallest margin, the median plan time and the sub-waypoints
added. With ``--jerk`` it also plans Panda with ``jerk_limit=True`` and prints the worst
position / velocity / acceleration / jerk use at 1 kHz.

``--phased`` adds a third planner, ``phased``: the defaults with the collision world, from
the arm's home posture (``start_q="home"``: transit, approach, grasp, interaction, release,
retreat), measured on the whole phased trajectory.

``--drawer`` times only the demo plan (Panda, "pull open drawer", 0.6 m) for each planner.

Run: ``python benchmarks/path_tolerance.py [--robots panda,ur5] [--jerk] [--drawer]``.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time
from dataclasses import replace

import numpy as np

import robots
from irmt.reach import TABLE_VII_COMMANDS
from predictor.templates import template_prediction
from retarget.ik import IkOptions
from retarget.path.tolerance import joint_margins, path_deviation
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction

ARMS = ("panda", "ur3", "ur5", "ur10", "kinova", "xarm7", "z1", "so101")
POINTS = (32, 16, 8, 4)
DISTANCES = (0.6, 0.8)


def planners(collisions: bool) -> dict[str, PlanOptions]:
    return {
        "round 1": PlanOptions(
            ik=IkOptions(limit_margin_fraction=0.0), path_tolerance=None, collisions=collisions
        ),
        "now": PlanOptions(collisions=collisions),
    }


def run_arm(name: str, collisions: bool = False, phased: bool = False) -> dict[str, dict]:
    robot = robots.load_robot(name)
    out: dict[str, dict] = {}
    configs = planners(collisions)
    if phased:
        configs["phased"] = PlanOptions()
    for label, base in configs.items():
        start_q = "home" if label == "phased" else None
        dev_mm, dev_deg, margins, times, added, n_fail_tol = [], [], [], [], [], 0
        n = 0
        for cmd in TABLE_VII_COMMANDS:
            pred = template_prediction(cmd)
            for d in DISTANCES:
                for pts in POINTS:
                    opts = replace(base, points=pts)
                    t0 = time.perf_counter()
                    plan = plan_interaction(robot, pred, Placement(d), opts, start_q=start_q)
                    times.append(1e3 * (time.perf_counter() - t0))
                    n += 1
                    f = plan.failure
                    if f is not None and f["reason"] == "path_tolerance":
                        n_fail_tol += 1
                    if not plan.success:
                        continue
                    dev = path_deviation(robot, plan.path, plan.trajectory)
                    dev_mm.append(1e3 * dev.position)
                    dev_deg.append(np.degrees(dev.angle))
                    _, frac, _ = joint_margins(robot, plan.trajectory.sample(1000.0))
                    margins.append(frac)
                    if plan.quality is not None:
                        added.append(plan.quality.rows_added)
        out[label] = {
            "runs": n,
            "ok": len(dev_mm),
            "dev_mm": np.array(dev_mm),
            "dev_deg": np.array(dev_deg),
            "margin": np.array(margins),
            "ms": statistics.median(times),
            "added": np.array(added),
            "tol_fail": n_fail_tol,
        }
    return out


def jerk_check() -> None:
    from retarget.timing.limits import check_limits

    robot = robots.load_robot("panda")
    j = robot.jerk_limits()
    print("\n--jerk-limit on Panda (1 kHz; ratios to the limits, 1 = on the limit)")
    print(
        f"{'command':24s} {'pts':>3s} {'dist':>4s} {'pos excess':>10s} {'vel':>6s} {'acc':>6s}"
        f" {'jerk':>6s} {'T [s]':>6s} {'T0 [s]':>6s} {'dev mm':>6s} {'ms':>6s}"
    )
    for cmd in TABLE_VII_COMMANDS:
        pred = template_prediction(cmd)
        for d in DISTANCES:
            for pts in (32, 4):
                o = PlanOptions(points=pts, collisions=False)
                base = plan_interaction(robot, pred, Placement(d), o)
                t0 = time.perf_counter()
                plan = plan_interaction(robot, pred, Placement(d), replace(o, jerk_limit=True))
                ms = 1e3 * (time.perf_counter() - t0)
                if not plan.success:
                    print(f"{cmd:24s} {pts:3d} {d:4.1f} failed: {plan.failure}")
                    continue
                tr = plan.trajectory
                rep = check_limits(robot, tr, rate_hz=1000.0)
                s = tr.sample(1000.0)
                jerk = np.abs(np.diff(s.qdd, axis=0) / np.diff(s.t)[:, None]) / j
                print(
                    f"{cmd:24s} {pts:3d} {d:4.1f} {rep.position:10.2e} {rep.velocity:6.3f}"
                    f" {rep.acceleration:6.3f} {jerk.max():6.3f} {tr.duration:6.3f}"
                    f" {base.trajectory.duration:6.3f}"
                    f" {1e3 * plan.quality.deviation.position:6.3f} {ms:6.1f}"
                )


def drawer_speed(repeat: int = 15) -> None:
    """The demo's plan (Panda, "pull open drawer", 0.6 m, 32 points) timed for each planner,
    with and without the collision world, taking turns within each round."""
    robot = robots.load_robot("panda")
    pred = template_prediction("pull open drawer")
    configs = {
        f"{label}{' + world' if coll else ''}": opts
        for coll in (False, True)
        for label, opts in planners(coll).items()
    }
    times: dict[str, list[float]] = {k: [] for k in configs}
    stages: dict[str, dict] = {}
    for _ in range(repeat):
        for k, o in configs.items():
            t0 = time.perf_counter()
            plan = plan_interaction(robot, pred, Placement(0.6), o)
            times[k].append(1e3 * (time.perf_counter() - t0))
            stages[k] = plan.timing_ms
    print(f"\nPanda 'pull open drawer' 0.6 m, 32 points: median of {repeat} [ms]")
    for k, ts in times.items():
        st = stages[k]
        print(
            f"  {k:18s} {statistics.median(ts):7.2f}   (ik {st['ik']:.1f}, timing and path"
            f" {st['toppra']:.1f}, collision {st.get('collision', 0.0):.1f})"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", default=",".join(ARMS))
    ap.add_argument("--jerk", action="store_true")
    ap.add_argument("--drawer", action="store_true", help="only the demo plan's speed")
    ap.add_argument("--phased", action="store_true", help="also plan from home, phased")
    ap.add_argument(
        "--collisions",
        action="store_true",
        help="also check against the fixture's collision world (off: the"
        " arm alone, as in round 1, so that the figures isolate path tolerance and margins)",
    )
    args = ap.parse_args()
    logging.basicConfig(level=logging.ERROR)
    if args.drawer:
        drawer_speed()
        return
    print(
        f"{'arm':7s} {'planner':8s} {'ok':>6s} {'med mm':>7s} {'p90 mm':>7s} {'max mm':>7s}"
        f" {'max deg':>7s} {'>2mm':>5s} {'>5mm':>5s} {'min margin':>10s} {'med ms':>7s}"
        f" {'added':>9s} {'tol fail':>8s}"
    )
    for name in args.robots.split(","):
        res = run_arm(name, args.collisions, args.phased)
        for label, r in res.items():
            d = r["dev_mm"]
            if d.size:
                stats = (
                    f"{np.median(d):7.3f} {np.percentile(d, 90):7.3f} {d.max():7.3f}"
                    f" {r['dev_deg'].max():7.3f} {int((d > 2).sum()):5d} {int((d > 5).sum()):5d}"
                    f" {100 * r['margin'].min():9.2f}%"
                )
            else:
                stats = " " * 60
            add = r["added"]
            add_s = f"{add.mean():4.1f}/{add.max():3d}" if add.size else "        -"
            print(
                f"{name:7s} {label:8s} {r['ok']:3d}/{r['runs']:2d} {stats} {r['ms']:7.1f}"
                f" {add_s:>9s} {r['tol_fail']:8d}"
            )
    if args.jerk:
        jerk_check()


if __name__ == "__main__":
    main()
