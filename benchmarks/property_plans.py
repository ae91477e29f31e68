"""The property test of ``tests/retarget/plan/test_random_plans.py`` at scale: N random
cases (default 10,000; Table I command × distance 0.2–1.2 m × height −0.2–0.6 m × bearing
−90–90° × point count × built-in arm × geometry none/collision), uniform from a seeded
generator, each successful plan checked independently (``tests/plan_check.py`` + limits at
1 kHz).

Prints one row per arm: cases, successes, not reached, refused with an irmt error, successes
failing the check, exceptions outside the irmt error tree, and the mean time per case.
Exits 1 when any success fails the check or any foreign exception is raised.

    python benchmarks/property_plans.py [N] [--seed S]
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
# The repository before tests/, which holds folders named like the packages (tests/retarget).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.retarget.plan.test_random_plans import ARMS, COMMANDS, plan_case


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", type=int, nargs="?", default=10_000)
    ap.add_argument("--seed", type=int, default=12)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    stats: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    bad: list[str] = []
    t_all = time.perf_counter()
    for i in range(args.n):
        case = {
            "arm": ARMS[i % len(ARMS)],
            "geometry": "collision" if rng.random() < 1 / 3 else "none",
            "command": COMMANDS[int(rng.integers(len(COMMANDS)))],
            "distance": float(rng.uniform(0.2, 1.2)),
            "height": float(rng.uniform(-0.2, 0.6)),
            "bearing_deg": float(rng.uniform(-90.0, 90.0)),
            "points": int(rng.choice([32, 16, 8, 4])),
        }
        s = stats[case["arm"]]
        t0 = time.perf_counter()
        try:
            outcome, problems = plan_case(case)
        except Exception as exc:  # outside the irmt error tree: a finding
            s["foreign"] += 1
            bad.append(f"{case}: {type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}")
            outcome, problems = "foreign", []
        s["seconds"] += time.perf_counter() - t0
        s["cases"] += 1
        key = "refused" if outcome.startswith("refused") else outcome
        s[key] += 1
        if problems:
            s["check failed"] += 1
            bad.append(f"{case}: {problems}")
        if (i + 1) % 1000 == 0:
            print(f"... {i + 1} cases, {time.perf_counter() - t_all:.0f} s", file=sys.stderr)
    cols = ["cases", "success", "not reached", "refused", "check failed", "foreign"]
    print(f"| arm | {' | '.join(cols)} | ms/case |")
    print("|---|" + "---:|" * (len(cols) + 1))
    total: dict[str, float] = defaultdict(float)
    for arm in ARMS:
        s = stats[arm]
        for c in [*cols, "seconds"]:
            total[c] += s[c]
        ms = 1e3 * s["seconds"] / max(s["cases"], 1)
        print(f"| {arm} | " + " | ".join(f"{int(s[c])}" for c in cols) + f" | {ms:.1f} |")
    ms = 1e3 * total["seconds"] / max(total["cases"], 1)
    print("| all | " + " | ".join(f"{int(total[c])}" for c in cols) + f" | {ms:.1f} |")
    print(f"wall time {time.perf_counter() - t_all:.0f} s, seed {args.seed}")
    for line in bad[:20]:
        print("FINDING", line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
