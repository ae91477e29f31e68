"""Fingerprints of the planner's and the physics' behaviour, to prove a refactoring changed none.

For every built-in arm × the 7 Table VII commands × 0.6 / 0.8 m × 32 / 16 / 8 / 4 points, the
plan (``Placement(distance)``, default options) unphased and phased (``start_q="home"``) is
serialised as plan.json and hashed (SHA-256 of the canonical JSON, wall-clock fields removed).
With ``--physics`` every Panda and UR5 cell that plans is also simulated three times with the
physics table's seeded perturbations, and each trial's summary hashed the same way.

    python benchmarks/behaviour_hashes.py --out before.json [--physics] [--workers 2]
    python benchmarks/behaviour_hashes.py --compare before.json after.json

Only the public API is used (``retarget``, ``robots``, ``predictor``), so the same script runs
on trees laid out differently.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
import zlib
from multiprocessing import get_context

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ARMS = ("panda", "ur3", "ur5", "ur10", "kinova", "xarm7", "z1", "so101")
COMMANDS = (
    "pull open drawer",
    "revolute open cupboard",
    "push close drawer",
    "revolute close cupboard",
    "take cup",
    "mix bowl",
    "shake bottle",
)
DISTANCES = (0.6, 0.8)
POINTS = (32, 16, 8, 4)
PHYSICS_ARMS = ("panda", "ur5")
# Fields that measure the machine, not the behaviour.
WALL_CLOCK = {"timing_ms", "real_time_factor", "real_time_factor_cpu", "wall_time", "cpu_time"}
_ROBOTS: dict = {}


def _strip(obj):
    if isinstance(obj, dict):
        return {
            k: _strip(v) for k, v in obj.items() if k not in WALL_CLOCK and not k.endswith("_ms")
        }
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def digest(obj) -> str:
    text = json.dumps(_strip(obj), sort_keys=True, allow_nan=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _run_trials():
    try:
        from irmt.sim.trials import run_trials
    except ImportError:
        from retarget.sim.trials import run_trials
    return run_trials


def cell(job: tuple[str, float, str, int, bool]) -> dict[str, str]:
    import logging

    logging.disable(logging.WARNING)
    from predictor import template_prediction
    from retarget import Placement, PlanOptions, plan_interaction
    from robots import load_robot

    arm, dist, command, points, physics = job
    if arm not in _ROBOTS:
        _ROBOTS[arm] = load_robot(arm)
    robot = _ROBOTS[arm]
    key = f"{arm}/{dist}/{command}/{points}"
    pred = template_prediction(command)
    out: dict[str, str] = {}
    plan = plan_interaction(robot, pred, Placement(distance=dist), PlanOptions(points=points))
    pj = plan.to_json()
    out[f"plan/{key}"] = digest(pj)
    phased = plan_interaction(
        robot, pred, Placement(distance=dist), PlanOptions(points=points), start_q="home"
    )
    out[f"phased/{key}"] = digest(phased.to_json())
    if physics and arm in PHYSICS_ARMS:
        collisions = arm not in ("ur5", "ur3", "ur10")
        sim_plan = plan
        if not collisions:
            sim_plan = plan_interaction(
                robot,
                pred,
                Placement(distance=dist),
                PlanOptions(points=points, collisions=False),
            )
        if sim_plan.success:
            seed = zlib.crc32(key.encode())
            for k, r in enumerate(_run_trials()(sim_plan.to_json(), trials=3, seed=seed)):
                out[f"sim/{key}/{k}"] = digest(r)
    return out


def arm_cells(jobs: list[tuple[str, float, str, int, bool]]) -> dict[str, str]:
    """One arm's cells in a fixed order, in a fresh process: OMPL seeds its generator once per
    process, so the transit searches are repeatable only in a repeatable sequence."""
    out: dict[str, str] = {}
    for job in jobs:
        out.update(cell(job))
    return out


def compare(a_path: str, b_path: str) -> int:
    a = json.load(open(a_path))
    b = json.load(open(b_path))
    keys = sorted(set(a) | set(b))
    differ = [k for k in keys if a.get(k) != b.get(k)]
    print(f"{len(keys)} fingerprints; {len(keys) - len(differ)} identical; {len(differ)} differ")
    for k in differ[:50]:
        print(f"  {k}: {a.get(k, '-')[:12]} -> {b.get(k, '-')[:12]}", flush=True)
    return 1 if differ else 0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out")
    ap.add_argument("--physics", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--robots", default=",".join(ARMS))
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    args = ap.parse_args()
    if args.compare:
        sys.exit(compare(*args.compare))
    arms = args.robots.split(",")
    jobs = [
        [(r, d, c, p, args.physics) for d in DISTANCES for c in COMMANDS for p in POINTS]
        for r in arms
    ]
    t0 = time.perf_counter()
    result: dict[str, str] = {}
    with get_context("spawn").Pool(args.workers, maxtasksperchild=1) as pool:
        for i, part in enumerate(pool.imap_unordered(arm_cells, jobs), 1):
            result.update(part)
            print(f"{i}/{len(jobs)} arms, {time.perf_counter() - t0:.0f} s", flush=True)
    result = dict(sorted(result.items()))
    text = json.dumps(result, indent=1) + "\n"
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    print(f"{len(result)} fingerprints in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
