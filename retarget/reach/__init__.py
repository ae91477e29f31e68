"""Reachability studies: where can each arm execute each interaction?

:func:`study` crosses robots × commands × distances × heights × bearings × point counts
(:class:`StudyGrid`), plans every combination (:class:`Runner`, on a :mod:`backend
<retarget.reach.backends>` — a local process pool by default, Ray, or serial), appends one row
per run to ``DIR/results.csv`` as it finishes (:mod:`retarget.reach.results`; ``resume=True``
continues an interrupted study), and writes ``DIR/summary.md`` (Table VII's shape per robot)
and ``DIR/reach_<robot>_<command>.png`` maps (:mod:`retarget.reach.maps`). A run is
task-successful when it is planned and faithful (:mod:`retarget.reach.fidelity`).

Example::

    from retarget.reach import StudyGrid, study, TABLE_VII_COMMANDS
    grid = StudyGrid.build(["panda"], TABLE_VII_COMMANDS, distances=[0.6, 0.8])
    result = study(grid, "out/reach")
    print(result.summary)
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .backends import (
    BACKENDS,
    Backend,
    BackendError,
    PoolBackend,
    RayBackend,
    SerialBackend,
    make_backend,
    safe_run,
)
from .fidelity import Fidelity, fidelity_threshold, motion_size, path_fidelity
from .results import (
    COLUMN_TYPES,
    COLUMNS,
    ResultsError,
    ResultsLog,
    read_results,
    summary_markdown,
    write_atomic,
)
from .run import Runner, plan_row, run_spec
from .spec import (
    POINT_COUNTS,
    TABLE_VII_COMMANDS,
    ReachSpecError,
    RunSpec,
    StudyGrid,
    parse_points,
    parse_range,
)

__all__ = [
    "BACKENDS",
    "COLUMNS",
    "COLUMN_TYPES",
    "POINT_COUNTS",
    "TABLE_VII_COMMANDS",
    "Backend",
    "BackendError",
    "Fidelity",
    "PoolBackend",
    "RayBackend",
    "ReachSpecError",
    "ResultsError",
    "ResultsLog",
    "RunSpec",
    "Runner",
    "SerialBackend",
    "StudyGrid",
    "StudyResult",
    "fidelity_threshold",
    "make_backend",
    "motion_size",
    "parse_points",
    "parse_range",
    "path_fidelity",
    "plan_row",
    "read_results",
    "run_spec",
    "safe_run",
    "study",
    "summary_markdown",
]

log = logging.getLogger(__name__)

STUDY_SCHEMA = "irmt.reach/1"


@dataclass(frozen=True)
class StudyResult:
    """What :func:`study` did.

    Attributes:
        grid: The study's axes.
        rows: One typed row per run of the grid (from this call and, when resumed, earlier
            ones), in the grid's order.
        ran: How many runs this call executed (the rest were already in ``results.csv``).
        elapsed: [s] wall time of those runs (backend start-up included).
        out: The output folder, or ``None`` for an in-memory study.
        summary: The ``summary.md`` text.
        maps: The map files written.
    """

    grid: StudyGrid
    rows: tuple[dict[str, Any], ...]
    ran: int
    elapsed: float
    out: Path | None
    summary: str
    maps: tuple[Path, ...] = field(default=())

    @property
    def runs_per_second(self) -> float:
        return self.ran / self.elapsed if self.elapsed > 0 else float("nan")


def study(
    grid: StudyGrid,
    out: str | Path | None = None,
    *,
    run_fn: Callable[[RunSpec], Mapping[str, Any]] | None = None,
    backend: str | Backend = "pool",
    workers: int | None = None,
    address: str | None = None,
    resume: bool = False,
    threshold: float | None = None,
    maps: bool = True,
    on_start: Callable[[int, int], None] | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> StudyResult:
    """Run every combination of ``grid`` and write the study's outputs into ``out``.

    Args:
        grid: The axes (:meth:`StudyGrid.build`).
        out: Output folder (``results.csv``, ``summary.md``, ``study.json``, maps); ``None``
            keeps everything in memory.
        run_fn: The run function (default ``Runner(threshold=threshold)``); any picklable
            ``f(spec) -> dict`` of result columns (tests pass cheap stubs).
        backend: "pool" (default, all cores), "ray", "serial", or a :class:`Backend`.
        workers: Processes for the pool / CPUs of a local Ray.
        address: A Ray cluster's address (backend "ray").
        resume: Continue the ``results.csv`` in ``out`` (otherwise an existing one is an error).
        threshold: Fidelity threshold for every motion (default: per motion).
        maps: Write the ``reach_<robot>_<command>.png`` maps (matplotlib).
        on_start: Called once with (runs to do, runs already done).
        on_row: Called with each row as its run finishes.
    """
    specs = grid.specs()
    ids = {s.id: i for i, s in enumerate(specs)}
    if len(ids) != len(specs):
        raise ReachSpecError("two runs of the grid share an id; check the axes for duplicates")
    fn = run_fn if run_fn is not None else Runner(threshold=threshold)
    be = (
        backend
        if isinstance(backend, Backend)
        else make_backend(backend, workers=workers, address=address)
    )
    out_dir = Path(out) if out is not None else None
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    ran = 0
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        with ResultsLog(out_dir / "results.csv", resume=resume) as results:
            write_atomic(out_dir / "study.json", _study_json(grid, threshold, fn) + "\n")
            done = results.done & set(ids)
            todo = [s for s in specs if s.id not in done]
            if on_start is not None:
                on_start(len(todo), len(done))
            t0 = time.perf_counter()
            for row in be.run(fn, todo):
                results.append(row)
                ran += 1
                if on_row is not None:
                    on_row(row)
            elapsed = time.perf_counter() - t0
            rows = [r for r in results.rows if r["id"] in ids]
    else:
        if on_start is not None:
            on_start(len(specs), 0)
        for row in be.run(fn, specs):
            rows.append(row)
            ran += 1
            if on_row is not None:
                on_row(row)
        elapsed = time.perf_counter() - t0
    rows.sort(key=lambda r: ids[r["id"]])
    summary = summary_markdown(
        rows, threshold_note=_threshold_note(threshold), commands=grid.commands, points=grid.points
    )
    written: list[Path] = []
    if out_dir is not None:
        write_atomic(out_dir / "summary.md", summary)
        if maps and rows:
            from .maps import write_maps

            written = write_maps(rows, out_dir)
    return StudyResult(grid, tuple(rows), ran, elapsed, out_dir, summary, tuple(written))


def _threshold_note(threshold: float | None) -> str:
    if threshold is not None:
        return f"fidelity ≤ {threshold:g} for every motion"
    from .fidelity import ARTICULATED_THRESHOLD, FREE_THRESHOLD

    return (
        f"fidelity ≤ {ARTICULATED_THRESHOLD:g} for motions of articulated objects (drawers, "
        f"doors, lids, taps), ≤ {FREE_THRESHOLD:g} for free motions"
    )


def _study_json(grid: StudyGrid, threshold: float | None, fn: Any) -> str:
    return json.dumps(
        {
            "schema": STUDY_SCHEMA,
            "grid": grid.to_json(),
            "runs": len(grid),
            "threshold": threshold,
            "run_function": repr(fn),
        },
        indent=2,
    )
