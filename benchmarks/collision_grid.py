"""Collision-free plans over the Table VII grid, re-checked at 1 kHz.

For every built-in arm (or those named), every Table VII command, distances 0.6 and 0.8 m and
32/16/8/4 points: plan (collision checks on, no arm point moving more than 5 mm between
checks), then re-sample each successful plan's trajectory at 1 kHz and check every sample
against the same world (fixture following the hand, support slab). Prints one row per arm:
plans, successes, failures by reason, successful plans with a contact at 1 kHz (must be 0),
and the samples checked per plan.

    python benchmarks/collision_grid.py [ARM ...] [--phased] [--hulls] [--mesh-only]
        [--outcomes FILE]

``--hulls``: the arm's meshes as their coal convex hulls (faster checks, more conservative);
``--mesh-only``: the one-stage mesh check (the two-stage hull screen off: the same answers,
so the same outcomes, only slower);
``--outcomes FILE``: write every plan's outcome (success or failure reason) as JSON lines, to
compare two runs.
"""

from __future__ import annotations

import sys
import time
from collections import Counter

import numpy as np


def main(argv: list[str]) -> int:
    from irmt.reach import TABLE_VII_COMMANDS
    from predictor.templates import template_prediction
    from retarget.plan.phases import resampled_collisions
    from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
    from robots import builtin_arms, load_robot

    phased = "--phased" in argv
    if "--hulls" in argv:  # the arm's meshes as convex hulls in the world (measurement only)
        import retarget.world.layout as world_module

        world_module.ARM_HULLS = True
    if "--mesh-only" in argv:  # the two-stage check off (measurement and comparison)
        import retarget.collision.screen as ik_collision

        ik_collision.TWO_STAGE = False
    skip = {argv[argv.index("--outcomes") + 1]} if "--outcomes" in argv else set()
    arms = [a for a in argv if not a.startswith("--") and a not in skip] or sorted(builtin_arms())
    print(f"{'arm':8s} {'plans':>5s} {'ok':>4s} {'1kHz hits':>9s} {'samples/plan':>12s}"
          f" {'ms/plan':>8s}  failures")  # fmt: skip
    total_hits = 0
    outcomes: list[dict] = []
    for name in arms:
        robot = load_robot(name)
        reasons: Counter[str] = Counter()
        ok = hits = 0
        samples = []
        t0 = time.perf_counter()
        n = 0
        for text in TABLE_VII_COMMANDS:
            pred = template_prediction(text)
            for d in (0.6, 0.8):
                for pts in (32, 16, 8, 4):
                    n += 1
                    plan = plan_interaction(
                        robot,
                        pred,
                        Placement(d),
                        PlanOptions(points=pts),
                        start_q="home" if phased else None,
                    )
                    if plan.collision is not None:
                        samples.append(plan.collision.samples)
                    outcome = "ok" if plan.success else plan.failure["reason"]
                    outcomes.append({"arm": name, "command": text, "distance": d,
                                     "points": pts, "outcome": outcome})  # fmt: skip
                    if not plan.success:
                        reasons[plan.failure["reason"]] += 1
                        continue
                    ok += 1
                    if resampled_collisions(plan) is not None:
                        hits += 1
        ms = 1e3 * (time.perf_counter() - t0) / n
        total_hits += hits
        fails = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
        print(f"{name:8s} {n:5d} {ok:4d} {hits:9d} {np.median(samples):12.0f} {ms:8.0f}  {fails}")
    if "--outcomes" in argv:
        import json

        out = argv[argv.index("--outcomes") + 1]
        with open(out, "w") as fh:
            fh.writelines(json.dumps(o) + "\n" for o in outcomes)
    return 1 if total_hits else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
