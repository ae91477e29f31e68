"""Writing a plan out: ``plan.json`` and ``trajectory.csv``, whole or not at all."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping
from pathlib import Path

from predictor.atomic import atomic_write_text  # re-exported: callers import it from here

from .errors import PlanningError

__all__ = ["PlanFileError", "atomic_write_text", "load_plan", "save_plan", "trajectory_csv"]


class PlanFileError(PlanningError):
    """A plan file that does not parse or is of another schema."""


def trajectory_csv(plan_json: Mapping) -> str:
    """The CSV text: ``t``, then ``q:<joint>``, ``qd:<joint>``, ``qdd:<joint>`` per arm joint
    ([s], [rad or m], [/s], [/s²]); only a header when the plan has no trajectory."""
    names = plan_json["joint_names"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        ["t", *[f"q:{n}" for n in names], *[f"qd:{n}" for n in names], *[f"qdd:{n}" for n in names]]
    )
    traj = plan_json.get("trajectory")
    if traj:
        for k, t in enumerate(traj["t"]):
            row = [t, *traj["q"][k], *traj["qd"][k], *traj["qdd"][k]]
            w.writerow([f"{v:.9g}" for v in row])
    return buf.getvalue()


def save_plan(plan_json: Mapping, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``out_dir/plan.json`` and ``out_dir/trajectory.csv``; returns both paths.

    Both texts are built before either file is touched, then each is written atomically.
    """
    out = Path(out_dir)
    text_json = json.dumps(plan_json, indent=1, allow_nan=False)
    text_csv = trajectory_csv(plan_json)
    out.mkdir(parents=True, exist_ok=True)
    pj, pc = out / "plan.json", out / "trajectory.csv"
    atomic_write_text(pj, text_json)
    atomic_write_text(pc, text_csv)
    return pj, pc


def load_plan(path: str | Path) -> dict:
    """Read a ``plan.json`` (a file, or a folder holding one) and check its schema."""
    from .plan import PLAN_SCHEMA

    p = Path(path)
    if p.is_dir():
        p = p / "plan.json"
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise PlanFileError(f"plan file {str(p)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanFileError(f"cannot read plan file {str(p)!r}: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise PlanFileError(
            f"plan file {str(p)!r} is not JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc
    if not isinstance(data, dict) or data.get("schema") != PLAN_SCHEMA:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise PlanFileError(
            f"plan file {str(p)!r} has schema {got!r}, expected {PLAN_SCHEMA!r}; write it with"
            " `irmt plan` of this version"
        )
    return data
