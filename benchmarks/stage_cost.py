"""Cost of the timing and path-measure stages of one plan (target: the whole plan <= 30 ms).

Case: Panda, "pull open drawer" at 0.6 m, phased from home, the shelf + box scene of
``benchmarks/transit_speed.py``. The plan is made once (after two warm-up plans) and the
inputs of its stages recorded; each stage is then run ``N`` times on those inputs:

- ``keep_on_path``: the phased call (split at the grasp, not measured): the curve check of
  the approach and the interaction, their TOPP-RA timing, the join of the two;
- ``curve_ratio``: its check of the two curves (``_curve_ratio``: geometric paths, 7 FK an
  interval, margin dips);
- ``time_pieces``: its TOPP-RA timing of the two pieces (``time_pieces`` with the checked
  curves), limits re-checked at 1 kHz;
- ``assemble_phases``: ``build_phases``' join of every phase (transit segments timed in closed
  form, the retreat by TOPP-RA or in closed form);
- ``path_quality``: FK at 1 kHz on the final phased trajectory, deviation and margins (the
  trajectory's 1 kHz sample cache cleared before each run).

    python benchmarks/stage_cost.py [N]            # wall-clock medians [us], load printed
    python benchmarks/stage_cost.py --callgrind N STAGE  # STAGE run N times, for callgrind

    PYTHONHASHSEED=0 valgrind --tool=callgrind --callgrind-out-file=/dev/null \\
        python benchmarks/stage_cost.py --callgrind N STAGE

  A stage's instructions are (the run with N - the run with N = 0) / N; the set-up (imports,
  three plans) is the same in both. Numbers: :data:`INSTRUCTIONS`.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

STAGES = ("keep_on_path", "curve_ratio", "time_pieces", "assemble_phases", "path_quality")

#: Instructions per run (callgrind, 10 runs less a run with none, PYTHONHASHSEED=0; about
#: +-1M of set-up noise), the committed tree (4e811f8 / 4fc848f: the stages do not call the
#: collision code that changed between them) / with the timing-stage work: FK a row as one
#: pinocchio Data reused and the pose read as one 4x4 array; the joined trajectory evaluated
#: by slices; the spline's three orders from one piece lookup; toppra's constraint pair, the
#: joint layout and the coordinate maps built once; integer clips without np.clip's checks;
#: keep_on_path's approach + interaction join left to first use (a phased plan never reads
#: it). The whole plan (shelf + box, from home; 5 plans after 2, less none): 239.3M / 223.5M.
INSTRUCTIONS = (
    ("keep_on_path", "42.9M", "38.4M"),
    ("curve_ratio", "13.3M", "11.0M"),
    ("time_pieces", "30.1M", "26.8M"),
    ("assemble_phases", "6.3M", "3.6M"),
    ("path_quality", "32.9M", "25.2M"),
)


def _record():
    """Plan the case and return {stage: zero-argument callable}."""
    from transit_speed import SHELF_AND_BOX

    import retarget.plan.on_path as pt
    import retarget.plan.phases as ph
    import retarget.plan.pipeline as plan_mod
    from predictor.templates import template_prediction
    from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
    from retarget.world import obstacles_from_json
    from robots import load_robot

    robot = load_robot("panda")
    pred = template_prediction("pull open drawer")
    obs = obstacles_from_json(SHELF_AND_BOX)

    def plan():
        return plan_interaction(
            robot, pred, Placement(0.6), PlanOptions(), start_q="home", obstacles=obs
        )

    plan()
    plan()
    seen: dict = {}
    originals = (plan_mod.keep_on_path, plan_mod.path_quality, ph.assemble_phases)

    def rec(name, fn):
        def wrapper(*args, **kwargs):
            seen.setdefault(name, []).append((args, kwargs))
            return fn(*args, **kwargs)

        return wrapper

    plan_mod.keep_on_path = rec("keep_on_path", originals[0])
    plan_mod.path_quality = rec("path_quality", originals[1])
    ph.assemble_phases = rec("assemble_phases", originals[2])
    try:
        p = plan()
    finally:
        plan_mod.keep_on_path, plan_mod.path_quality, ph.assemble_phases = originals
    if not p.success:
        raise SystemExit(f"the benchmark plan failed: {p.failure}")
    (k_args, k_kw) = seen["keep_on_path"][0]
    (q_args, q_kw) = seen["path_quality"][0]
    (a_args, a_kw) = seen["assemble_phases"][-1]  # build_phases' (the last)
    robot_, path, _jp, to, tol, io = k_args
    split = k_kw["split_at"]
    on = originals[0](*k_args, **k_kw)
    ratio_args = (robot_, path, on.joint_path, to, tol, io, split)
    _, _, curves = pt._curve_ratio(*ratio_args)

    def timer(Q, name="whole"):
        from retarget.timing.toppra import time_parameterize

        return time_parameterize(robot_, Q, to, geometric=curves.get(name))

    traj = q_args[2]

    def quality():
        traj.__dict__.pop("_sampled", None)
        return originals[1](*q_args, **q_kw)

    return {
        "keep_on_path": lambda: originals[0](*k_args, **k_kw),
        "curve_ratio": lambda: pt._curve_ratio(*ratio_args),
        "time_pieces": lambda: ph.time_pieces(robot_, on.joint_path, split, timer),
        "assemble_phases": lambda: originals[2](*a_args, **a_kw),
        "path_quality": quality,
    }


def main(argv: list[str]) -> int:
    callgrind = "--callgrind" in argv
    rest = [a for a in argv if a != "--callgrind"]
    n = int(rest[0]) if rest else 50
    only = [a for a in rest[1:] if a in STAGES]
    stages = _record()
    for fn in stages.values():  # warm
        fn()
    if callgrind:  # only the named stage(s), n times: instructions = (run - run with n=0) / n
        for name in only or STAGES:
            for _ in range(n):
                stages[name]()
        return 0
    med = {}
    times: dict[str, list[float]] = {k: [] for k in STAGES}
    for _ in range(n):  # interleaved: drift hits every stage alike
        for name in STAGES:
            t0 = time.perf_counter()
            stages[name]()
            times[name].append(1e6 * (time.perf_counter() - t0))
    for name in STAGES:
        med[name] = float(np.median(times[name]))
    load = os.getloadavg()[0]
    print(
        f"Panda, pull open drawer, 0.6 m, phased from home, shelf + box; {n} runs, load {load:.2f}"
    )
    print(f"{'stage':18s} {'median us':>10s} {'p90 us':>10s}")
    for name in STAGES:
        print(f"{name:18s} {med[name]:10.0f} {np.percentile(times[name], 90):10.0f}")
    print()
    print("instructions per run (callgrind), before / after the timing-stage work:")
    for name, before, after in INSTRUCTIONS:
        print(f"{name:18s} {before:>8s} {after:>8s}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
