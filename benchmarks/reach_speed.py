"""Runs per second of a reachability study: one process, the local pool, Ray local.

The study: seven Table VII motions × distances 0.3–1.0 m by 0.05 ×
32 / 16 / 8 / 4 points × Panda and UR5 = 840 runs, objects placed as `irmt plan --distance` places them. Each backend
runs the whole study from cold (its workers load the robots and render the scenes they need);
Ray's start-up (``ray.init``) is timed apart, and Ray runs the study twice: with cold workers
(they import the planner, ~1.5 s each) and again with warm ones. The rows of every backend are
compared, sorted, with the serial ones (they must be identical). Then a serial pass over a
sample of runs says where the time of one run goes (start point, IK, TOPP-RA, the row: FK +
fidelity), and what a worker pays once (a robot, a scene).

The machine is shared: the backends are measured ``--repeat`` times, interleaved, and the best
wall time of each is printed with the load average before it, next to a contention-free
estimate from CPU time (``CPU-bound runs/s``).

    python benchmarks/reach_speed.py                    # all three backends, ~2 min
    python benchmarks/reach_speed.py --backends pool    # one of them
    python benchmarks/reach_speed.py --summary out/     # also write results.csv, summary.md, maps
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _grid(distances: str):
    from irmt.reach import TABLE_VII_COMMANDS, StudyGrid, parse_range

    return StudyGrid.build(["panda", "ur5"], TABLE_VII_COMMANDS, parse_range(distances))


def _key(rows):
    out = []
    for r in sorted(rows, key=lambda r: r["id"]):
        out.append(
            tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in r.values())
        )
    return out


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


def _cpu() -> tuple[float, float]:
    """(this process, its reaped children) CPU seconds, user + system."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, ch.ru_utime + ch.ru_stime


def _run(name: str, grid, workers: int, ray_warm: bool = False):
    """(result, ray.init seconds, load average, CPU seconds per worker or None)."""
    from irmt.reach import study

    load = _load()
    if name == "ray":
        import ray

        t0 = time.perf_counter()
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        init = time.perf_counter() - t0
        try:
            res = study(grid, None, backend="ray", workers=workers, maps=False)
            warm = (
                study(grid, None, backend="ray", workers=workers, maps=False) if ray_warm else None
            )
        finally:
            ray.shutdown()
        return res, init, load, None, warm
    c0 = _cpu()
    res = study(grid, None, backend=name, workers=1 if name == "serial" else workers, maps=False)
    c1 = _cpu()
    me, children = c1[0] - c0[0], c1[1] - c0[1]
    per_worker = me if name == "serial" else me + children / workers
    return res, 0.0, load, per_worker, None


def _profile(grid, sample: int) -> list[tuple[str, float]]:
    """Mean ms per run of each part, over every ``len/sample``-th run, in this process."""
    from irmt.reach import Runner
    from irmt.reach.backends import set_blas_threads
    from irmt.reach.run import plan_row

    set_blas_threads(1)  # as every backend runs
    runner = Runner()
    specs = grid.specs()[:: max(1, len(grid) // sample)]
    for s in specs:  # warm the caches: robots, scenes, predictions (one-time costs)
        runner.robot(s.robot)
        runner.place(s)
        runner.prediction(s)
    parts: dict[str, list[float]] = {k: [] for k in ("start", "ik", "toppra", "row", "other")}
    for s in specs:
        t0 = time.perf_counter()
        plan = runner.plan(s)
        t1 = time.perf_counter()
        plan_row(plan, data=runner._data[s.robot])
        t2 = time.perf_counter()
        tm = plan.timing_ms
        parts["start"].append(tm.get("waypoints", 0.0))
        parts["ik"].append(tm.get("ik", 0.0))
        parts["toppra"].append(tm.get("toppra", 0.0))
        parts["row"].append(1e3 * (t2 - t1))
        parts["other"].append(1e3 * (t1 - t0) - tm.get("total", 0.0))
    out = [(k, statistics.fmean(v)) for k, v in parts.items()]

    # one-time costs per worker
    from retarget.place.scene import Scene
    from robots import load_robot

    Scene.standard(0.5, 0.3, 0.0)  # the first call pays one-time set-up
    t0 = time.perf_counter()
    load_robot("panda", geometry="collision")
    t1 = time.perf_counter()
    for k in range(5):
        Scene.standard(0.61 + 0.01 * k, 0.3, 0.0)
    t2 = time.perf_counter()
    out += [("(once) load robot", 1e3 * (t1 - t0)), ("(once) render a scene", 2e2 * (t2 - t1))]
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--backends", default="serial,pool,ray", help="comma-separated")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    p.add_argument("--repeat", type=int, default=2, help="interleaved repeats (best kept)")
    p.add_argument("--sample", type=int, default=120, help="runs profiled serially")
    p.add_argument("--distances", default="0.3:1.0:0.05", help="a smaller grid for a look")
    p.add_argument("--summary", type=Path, default=None, help="write the study's outputs here")
    args = p.parse_args(argv)

    grid = _grid(args.distances)
    # Import the planner once here: module imports are a process's start-up, not a run's cost
    # (the pool's forked workers inherit them; Ray's workers pay them, see "cold" below).
    from irmt.reach import Runner

    Runner().prepare()
    print(
        f"study: {len(grid)} runs (2 robots × 7 motions × {len(grid.distances)} distances × 4 point "
        "counts), "
        f"{os.cpu_count()} cores"
    )
    # Interleaved repeats; the best wall time of each backend is reported (others' jobs on a
    # shared machine only ever slow a measurement down), with the load average before it.
    names = args.backends.split(",")
    best: dict[str, tuple] = {}
    for _ in range(args.repeat):
        for name in names:
            got = _run(name, grid, args.workers, ray_warm=True)
            if name not in best or got[0].elapsed < best[name][0].elapsed:
                best[name] = got
            if name == "ray" and (
                "ray warm" not in best or got[4].elapsed < best["ray warm"][4].elapsed
            ):
                best["ray warm"] = got
    results = {name: best[name][0] for name in names}
    print(f"\nbest of {args.repeat} interleaved repeats:")
    print(
        f"{'backend':26} {'workers':>7} {'wall [s]':>9} {'runs/s':>8} "
        f"{'× 1 proc':>9} {'load avg':>9} {'CPU-bound runs/s':>17}"
    )
    base = results.get("serial")
    label = {"serial": "1 process", "pool": "local pool", "ray": "Ray local (cold workers)"}
    for name in names:
        res, init, load, cpu, _ = best[name]
        rows = [(label[name], res, cpu, load)]
        if name == "ray":
            _, _, w_load, _, warm = best["ray warm"]
            rows.append(("Ray local (warm workers)", warm, None, w_load))
        w = 1 if name == "serial" else args.workers
        for text, r, c, ld in rows:
            ratio = r.runs_per_second / base.runs_per_second if base and name != "serial" else 1.0
            ideal = f"{len(grid) / c:>17.1f}" if c else f"{'—':>17}"
            print(
                f"{text:26} {w:>7} {r.elapsed:>9.2f} {r.runs_per_second:>8.1f} {ratio:>9.2f} "
                f"{ld:>9} {ideal}"
            )
        if init:
            print(f"{'  + ray.init':26} {'':>7} {init:>9.2f}")
    print(
        "CPU-bound runs/s: runs / CPU seconds of the busiest process (the pool: the parent plus"
        " an equal share of the workers' CPU): the rate with the cores free of other work."
    )
    names = list(results)
    for other in names[1:]:
        same = _key(results[names[0]].rows) == _key(results[other].rows)
        print(f"rows of {other} == rows of {names[0]}: {same}")

    print(f"\nwhere one run's time goes (serial, {args.sample} runs sampled, caches warm):")
    prof = _profile(grid, args.sample)
    per_run = sum(v for k, v in prof if not k.startswith("("))
    for k, v in prof:
        share = "" if k.startswith("(") else f"{100 * v / per_run:5.1f} %"
        print(f"  {k:24} {v:8.2f} ms {share}")
    print(f"  {'total per run':24} {per_run:8.2f} ms  -> {1e3 / per_run:.0f} runs/s per core")

    rows = results[names[0]].rows
    task = sum(r["task_success"] for r in rows)
    print(f"\n{task} / {len(rows)} runs task-successful, {sum(r['success'] for r in rows)} planned")
    if args.summary is not None:
        from irmt.reach import study

        res = study(grid, args.summary, backend="pool", workers=args.workers)
        print(f"outputs in {args.summary} ({len(res.maps)} maps)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
