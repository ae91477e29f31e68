"""IK success rate on the TRAC-IK protocol, for the first (grasp) pose of a path.

For each arm: ``--n`` (10,000) configurations drawn uniformly within the joint limits
(``numpy.random.default_rng(--seed)``), their tool poses as targets, each solved from the
middle of the limits with ``DifferentialIk.solve`` (the QP step of ``retarget.ik``, random
restarts within the limits when stuck) to a position error ≤ 1e-5 m and an orientation error
≤ 1e-5 rad, with a 5 ms budget of this thread's CPU time (``time.thread_time``: on a shared
machine wall-clock time also counts the waits for a core). A target counts as solved only if it
converged within the budget (an attempt that ends past 5 ms is a failure). TRAC-IK publishes 99.70 % for
the Panda on this protocol.

Run: ``python benchmarks/ik_success.py [--n 10000] [--robots panda ur5 xarm7]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import robots
from retarget.ik import DifferentialIk, IkOptions

BUDGET = 5e-3  # [s]
#: This thread's CPU time: the budget is compute, not the waits of a shared machine.
CLOCK = time.thread_time
TOL = 1e-5  # [m] and [rad]


def run(name: str, n: int, seed: int, attempt_iterations: int) -> dict:
    robot = robots.load_robot(name, geometry="none")
    rng = np.random.default_rng(seed)
    targets = [robot.tool_pose(robot.random_configuration(rng)) for _ in range(n)]
    ik = DifferentialIk(robot, IkOptions(tol_position=TOL, tol_orientation=TOL))
    mid = robot.mid_configuration()
    restart_rng = np.random.default_rng(seed + 1)
    data = robot.new_data()
    times, ok, restarts, worst = [], 0, [], 0.0
    for target in targets:
        t0 = CLOCK()
        sol = ik.solve(
            target,
            mid,
            max_iterations=attempt_iterations,
            rng=restart_rng,
            restarts=10**9,
            time_budget=BUDGET,
            clock=CLOCK,
        )
        dt = CLOCK() - t0
        times.append(dt)
        if sol.converged and dt <= BUDGET:
            ok += 1
            restarts.append(sol.restarts)
            T = robot.tool_pose(sol.q, data)
            worst = max(worst, float(np.linalg.norm(T.translation - target.translation)))
    return {
        "robot": name,
        "success": ok / n,
        "median_ms": statistics.median(times) * 1e3,
        "mean_ms": statistics.fmean(times) * 1e3,
        "p99_ms": float(np.percentile(times, 99)) * 1e3,
        "first_try": float(np.mean(np.array(restarts) == 0)) if restarts else 0.0,
        "worst_m": worst,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=10_000, help="targets per arm")
    ap.add_argument("--robots", nargs="*", default=["panda", "ur5", "xarm7"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--attempt-iterations",
        type=int,
        default=IkOptions().first_max_iterations,
        help="QP steps of one attempt before a random restart",
    )
    args = ap.parse_args()
    print(
        f"TRAC-IK protocol: {args.n} random targets per arm, from mid-limits, to {TOL:g} m /"
        f" {TOL:g} rad, {BUDGET * 1e3:g} ms budget, {args.attempt_iterations} steps per attempt\n"
    )
    print(
        f"{'robot':8s} {'success':>9s} {'median ms':>10s} {'mean ms':>8s} {'p99 ms':>7s}"
        f" {'1st try':>8s} {'worst m':>9s}"
    )
    for name in args.robots:
        r = run(name, args.n, args.seed, args.attempt_iterations)
        print(
            f"{r['robot']:8s} {100 * r['success']:8.2f}% {r['median_ms']:10.3f}"
            f" {r['mean_ms']:8.3f} {r['p99_ms']:7.2f} {100 * r['first_try']:7.1f}%"
            f" {r['worst_m']:9.1e}"
        )


if __name__ == "__main__":
    main()
