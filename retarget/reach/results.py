"""``results.csv`` (typed columns, one row per run, appended as runs finish) and ``summary.md``.

``results.csv`` is an append log, the one output not written whole: each row is written and
flushed as its run finishes, so a study killed at any moment keeps every finished run. A resumed
study (:class:`ResultsLog` with ``resume=True``) reads the ids already there, drops a torn last
line (a kill during a write) and any row repeated, and appends only the missing runs.

Columns (:data:`COLUMNS`, in order) and their types — ``bool`` is written ``true``/``false``,
a missing ``float`` (NaN) as an empty cell, ``inf`` as ``inf``; floats are written with
``repr`` (they read back exactly):

=====================  ======  =================================================================
column                 type    meaning
=====================  ======  =================================================================
id                     str     :attr:`RunSpec.id`, the row's key
robot, command         str     the arm, the canonical command text
motion                 str     the command's motion
distance, height       float   [m] the object point's placement (:class:`RunSpec`)
bearing                float   [rad]
points                 int     32, 16, 8 or 4 interaction points
prediction             str     "" (motion template) or the prediction file
status                 str     "ok", or "error" when the run raised (see ``error``)
success                bool    every waypoint reached and a trajectory within limits
fraction               float   fraction of the waypoints reached, in [0, 1]
failure_waypoint       int     index of the first failing waypoint (-1: none)
failure_reason         str     out_of_reach, joint_limit, singular, joint_jump, self_collision,
                               timing ("" when none)
start_x/y/z            float   [m] the start point (deprojected region centre), base frame
position_error         float   [m] worst position error over the reached waypoints
orientation_error      float   [rad] worst orientation error over the reached waypoints
manipulability         float   smallest manipulability over the reached waypoints
joint_margin           float   [rad or m] smallest joint-limit margin over the reached waypoints
duration               float   [s] duration of the timed trajectory (NaN: none)
deviation              float   [m] worst deviation of the executed path from the reference
motion_size            float   [m] the motion's size the deviation is divided by
fidelity               float   deviation / motion_size (:mod:`retarget.reach.fidelity`)
faithful               bool    fidelity <= the motion's threshold
task_success           bool    success and faithful
error                  str     "Type: message" of a run that raised ("" otherwise)
=====================  ======  =================================================================
"""

from __future__ import annotations

import csv
import io
import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from predictor.atomic import atomic_write_text
from retarget.errors import PlanningError

from .spec import RunSpec

__all__ = [
    "COLUMNS",
    "COLUMN_TYPES",
    "ResultsError",
    "ResultsLog",
    "error_row",
    "read_results",
    "spec_columns",
    "summary_markdown",
    "write_atomic",
]


class ResultsError(PlanningError):
    """A results file that cannot be used (exists without --resume, a foreign header)."""


COLUMN_TYPES: dict[str, type] = {
    "id": str,
    "robot": str,
    "command": str,
    "motion": str,
    "distance": float,
    "height": float,
    "bearing": float,
    "points": int,
    "prediction": str,
    "status": str,
    "success": bool,
    "fraction": float,
    "failure_waypoint": int,
    "failure_reason": str,
    "start_x": float,
    "start_y": float,
    "start_z": float,
    "position_error": float,
    "orientation_error": float,
    "manipulability": float,
    "joint_margin": float,
    "duration": float,
    "deviation": float,
    "motion_size": float,
    "fidelity": float,
    "faithful": bool,
    "task_success": bool,
    "error": str,
}
COLUMNS: tuple[str, ...] = tuple(COLUMN_TYPES)

_DEFAULTS: dict[type, Any] = {str: "", float: math.nan, int: -1, bool: False}


def spec_columns(spec: RunSpec) -> dict[str, Any]:
    """The columns a row takes from its spec."""
    return {
        "id": spec.id,
        "robot": spec.robot,
        "command": spec.command,
        "distance": spec.distance,
        "height": spec.height,
        "bearing": spec.bearing,
        "points": spec.points,
        "prediction": spec.prediction,
    }


def error_row(spec: RunSpec, exc: BaseException) -> dict[str, Any]:
    """The row of a run that raised: status "error", not successful, the error's text."""
    row = complete_row(spec, {})
    text = " ".join(str(exc).split())
    row.update(status="error", error=f"{type(exc).__name__}: {text}"[:500])
    return row


def complete_row(spec: RunSpec, values: Mapping[str, Any]) -> dict[str, Any]:
    """A full row: the spec's columns, ``values``, and defaults for the rest (typed)."""
    row = {name: _DEFAULTS[kind] for name, kind in COLUMN_TYPES.items()}
    row["status"] = "ok"
    row["motion"] = spec.command.rsplit(" ", 1)[0] if " " in spec.command else spec.command
    unknown = set(values) - set(COLUMN_TYPES)
    if unknown:
        raise ResultsError(f"a run returned unknown columns {sorted(unknown)}; see COLUMNS")
    row.update(values)
    row.update(spec_columns(spec))
    for name, kind in COLUMN_TYPES.items():
        row[name] = _coerce(row[name], kind)
    return row


def _coerce(value: Any, kind: type) -> Any:
    if kind is bool:
        return bool(value)
    if kind is int:
        return int(value)
    if kind is float:
        return float(value)
    return "" if value is None else str(value)


def _format(value: Any, kind: type) -> str:
    if kind is bool:
        return "true" if value else "false"
    if kind is float:
        v = float(value)
        return "" if math.isnan(v) else repr(v)
    return str(value)


def _parse(text: str, kind: type) -> Any:
    if kind is bool:
        if text not in ("true", "false"):
            raise ValueError(text)
        return text == "true"
    if kind is float:
        return math.nan if text == "" else float(text)
    if kind is int:
        return int(text)
    return text


def format_row(row: Mapping[str, Any]) -> str:
    """One CSV line (with its newline) of a full row."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(
        [_format(row[name], kind) for name, kind in COLUMN_TYPES.items()]
    )
    return buf.getvalue()


def _header() -> str:
    return ",".join(COLUMNS) + "\n"


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """The typed rows of ``results.csv`` (a torn last line and repeated ids dropped)."""
    rows, _ = _read(Path(path))
    return rows


def _read(path: Path) -> tuple[list[dict[str, Any]], bool]:
    """(rows, clean): ``clean`` is False when a line had to be dropped."""
    text = path.read_text(encoding="utf-8")
    if not text:
        return [], False
    lines = text.splitlines(keepends=True)
    if lines[0] != _header():
        raise ResultsError(
            f"{path}: its header is not this version's columns; it was written by another "
            "irmt (or by hand). Move it away, or study into another --out folder."
        )
    clean = True
    rows: list[dict[str, Any]] = []
    seen: set[str] = set()
    body = lines[1:]
    if body and not body[-1].endswith("\n"):
        body, clean = body[:-1], False  # torn by a kill during the write
    for cells in csv.reader(body):
        try:
            if len(cells) != len(COLUMNS):
                raise ValueError
            row = {
                name: _parse(cell, kind)
                for (name, kind), cell in zip(COLUMN_TYPES.items(), cells, strict=True)
            }
        except ValueError:
            clean = False
            continue
        if row["id"] in seen:
            clean = False
            continue
        seen.add(row["id"])
        rows.append(row)
    return rows, clean


def write_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all (temp file + ``os.replace``), UTF-8."""
    return atomic_write_text(path, text)


@dataclass
class ResultsLog:
    """The append log ``results.csv``; use as a context manager.

    ``resume=False`` refuses an existing non-empty file (:class:`ResultsError`); ``resume=True``
    keeps its rows (:attr:`rows`, :attr:`done`), rewriting it first (atomically) if it held a
    torn or repeated line. :meth:`append` writes one row and flushes it.
    """

    path: Path
    resume: bool = False

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        self.rows: list[dict[str, Any]] = []
        self._file: Any = None

    @property
    def done(self) -> set[str]:
        return {r["id"] for r in self.rows}

    def __enter__(self) -> ResultsLog:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        exists = self.path.exists() and self.path.stat().st_size > 0
        if exists and not self.resume:
            raise ResultsError(
                f"{self.path} already holds results; pass --resume (resume=True) to continue "
                "that study, or choose another --out folder"
            )
        if exists:
            self.rows, clean = _read(self.path)
            if not clean:
                write_atomic(self.path, _header() + "".join(format_row(r) for r in self.rows))
        else:
            write_atomic(self.path, _header())
        self._file = open(self.path, "a", encoding="utf-8", newline="")
        return self

    def append(self, row: Mapping[str, Any]) -> None:
        """Write one full row and flush it to the OS."""
        self._file.write(format_row(row))
        self._file.flush()
        self.rows.append(dict(row))

    def __exit__(self, *exc: object) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


# ------------------------------------------------------------------------------ summary.md


def _cell(rows: Sequence[Mapping[str, Any]]) -> str:
    if not rows:
        return "—"
    return f"{sum(bool(r['task_success']) for r in rows)}/{len(rows)}"


def _fmt_m(v: float) -> str:
    cm = 100.0 * v
    return f"{cm:.0f} cm" if abs(cm - round(cm)) < 1e-6 else f"{cm:.1f} cm"


def summary_markdown(
    rows: Iterable[Mapping[str, Any]],
    *,
    threshold_note: str = "",
    commands: Sequence[str] | None = None,
    points: Sequence[int] | None = None,
    title: str = "Reachability study",
) -> str:
    """``summary.md``: per robot, a Table VII-shaped table of task success rates.

    Rows: distance × command (commands in ``commands`` order); columns: point counts, then the
    average task success rate [%]; a cell is ``successes/runs`` over the heights and bearings
    of that distance. Below each table, a line per point count with the median fidelity by
    command, and the count of each failure kind.
    """
    rows = list(rows)
    if commands is None:
        commands = list(dict.fromkeys(r["command"] for r in rows))
    if points is None:
        points = sorted({int(r["points"]) for r in rows}, reverse=True)
    out = [f"# {title}", ""]
    out.append(
        f"Cells: task successes / runs (a run succeeds when it is planned — every waypoint "
        "reached, a trajectory within limits — and faithful: "
        f"{threshold_note or 'fidelity within its threshold'}; retarget/reach/fidelity.py "
        "defines it). Each cell pools the heights and bearings studied at that distance."
    )
    out.append("")
    for robot in dict.fromkeys(r["robot"] for r in rows):
        mine = [r for r in rows if r["robot"] == robot]
        out += [f"## {robot}", ""]
        head = ["Distance", "Motion", "Object", *[str(n) for n in points], "Avg. task success (%)"]
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "|".join(["---"] * 3 + ["---:"] * (len(points) + 1)) + "|")
        for d in sorted({r["distance"] for r in mine}):
            first = True
            for c in commands:
                sel = [r for r in mine if r["distance"] == d and r["command"] == c]
                if not sel:
                    continue
                motion = sel[0]["motion"]
                obj = c[len(motion) :].strip()
                cells = [_cell([r for r in sel if r["points"] == n]) for n in points]
                rate = 100.0 * sum(bool(r["task_success"]) for r in sel) / len(sel)
                out.append(
                    "| "
                    + " | ".join([_fmt_m(d) if first else "", motion, obj, *cells, f"{rate:.1f}"])
                    + " |"
                )
                first = False
        total = len(mine)
        planned = sum(bool(r["success"]) for r in mine)
        task = sum(bool(r["task_success"]) for r in mine)
        errors = sum(r["status"] == "error" for r in mine)
        reasons: dict[str, int] = {}
        for r in mine:
            if not r["success"] and r["status"] == "ok":
                key = r["failure_reason"] or "unknown"
                reasons[key] = reasons.get(key, 0) + 1
        out.append("")
        out.append(
            f"{total} runs: {planned} planned, {task} task-successful, {planned - task} planned "
            f"but unfaithful, {errors} raised an error."
            + (
                " Not planned: " + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())) + "."
                if reasons
                else ""
            )
        )
        out += ["", "Median fidelity of the planned runs (deviation / motion size):", ""]
        out.append("| Motion | " + " | ".join(str(n) for n in points) + " |")
        out.append("|---|" + "|".join(["---:"] * len(points)) + "|")
        for c in commands:
            vals = []
            for n in points:
                f = sorted(
                    r["fidelity"]
                    for r in mine
                    if r["command"] == c
                    and r["points"] == n
                    and r["success"]
                    and not math.isnan(r["fidelity"])
                )
                vals.append(f"{statistics.median(f):.3f}" if f else "—")
            if any(r["command"] == c for r in mine):
                out.append(f"| {c} | " + " | ".join(vals) + " |")
        out.append("")
    return "\n".join(out) + "\n"
