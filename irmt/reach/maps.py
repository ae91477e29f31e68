"""``reach_<robot>_<command>.png``: where in the x–y plane an arm can do a command.

One figure per robot and command. Each row of panels is a point count (32, 16, 8, 4); the left
panel colours every studied object placement by its outcome (task success / planned but
unfaithful / not planned / error), the right one by its fidelity (deviation / motion size, the
colour scale capped at 1; unplanned placements hollow). Axes: the robot base frame's x and y
[m], seen from above, at one height (:func:`map_height`: the studied height nearest the
middle of those studied). The robot base is drawn at the origin, its x axis as an arrow.

Drawn with matplotlib's object API (``Figure`` + Agg canvas), so pyplot's global state and
backend are untouched; files are written whole or not at all.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from predictor.atomic import atomic_write

__all__ = ["OUTCOME_COLOURS", "map_height", "map_name", "outcome", "plot_map", "write_maps"]

OUTCOME_COLOURS = {
    "task success": "#2ca02c",
    "planned, unfaithful": "#ff7f0e",
    "not planned": "#d62728",
    "error": "#444444",
}


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def map_name(robot: str, command: str) -> str:
    """The file name ``reach_<robot>_<command>.png`` (names slugged: ``pull-open-drawer``)."""
    stem = Path(robot).stem if ("/" in robot or "\\" in robot) else robot
    return f"reach_{_slug(stem)}_{_slug(command)}.png"


def outcome(row: Mapping[str, Any]) -> str:
    """One of :data:`OUTCOME_COLOURS`' keys for a result row."""
    if row["status"] == "error":
        return "error"
    if row["task_success"]:
        return "task success"
    if row["success"]:
        return "planned, unfaithful"
    return "not planned"


def map_height(heights: Iterable[float]) -> float:
    """The height a map shows: the studied height nearest the middle of the studied range."""
    hs = sorted(set(heights))
    mid = 0.5 * (hs[0] + hs[-1])
    return min(hs, key=lambda h: (abs(h - mid), h))


def plot_map(rows: Sequence[Mapping[str, Any]], *, title: str = "") -> Any:
    """A matplotlib ``Figure`` of one robot × command's rows (see the module docstring)."""
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    height = map_height(r["height"] for r in rows)
    rows = [r for r in rows if r["height"] == height]
    points = sorted({int(r["points"]) for r in rows}, reverse=True)
    xs = [r["distance"] * math.cos(r["bearing"]) for r in rows]
    ys = [r["distance"] * math.sin(r["bearing"]) for r in rows]
    lim_x = (min(-0.15, min(xs) - 0.1), max(0.3, max(xs) + 0.1))
    lim_y = (min(-0.25, min(ys) - 0.1), max(0.25, max(ys) + 0.1))
    span_x, span_y = lim_x[1] - lim_x[0], lim_y[1] - lim_y[0]
    panel_w = 4.0  # [in]
    panel_h = min(max(panel_w * span_y / span_x, 1.2), 6.0)
    per_metre = 72.0 * panel_w / span_x  # [pt/m]
    diameter = 0.8 * _spacing(xs, ys) * per_metre  # [pt]
    marker = max(6.0, min(160.0, diameter**2))

    fig = Figure(
        figsize=(2 * panel_w + 1.6, len(points) * (panel_h + 0.7) + 0.8), constrained_layout=True
    )
    axes = fig.subplots(len(points), 2, squeeze=False)
    norm = Normalize(0.0, 1.0)
    mappable = None
    for i, n in enumerate(points):
        sel = [r for r in rows if int(r["points"]) == n]
        px = [r["distance"] * math.cos(r["bearing"]) for r in sel]
        py = [r["distance"] * math.sin(r["bearing"]) for r in sel]
        left, right = axes[i]
        left.scatter(
            px, py, s=marker, c=[OUTCOME_COLOURS[outcome(r)] for r in sel], edgecolors="none"
        )
        fid = [r["fidelity"] for r in sel]
        have = [j for j, f in enumerate(fid) if not math.isnan(f)]
        none = [j for j, f in enumerate(fid) if math.isnan(f)]
        if have:
            mappable = right.scatter(
                [px[j] for j in have],
                [py[j] for j in have],
                s=marker,
                c=[min(fid[j], 1.0) for j in have],
                cmap="viridis_r",
                norm=norm,
                edgecolors="none",
            )
        if none:
            right.scatter(
                [px[j] for j in none],
                [py[j] for j in none],
                s=marker,
                facecolors="none",
                edgecolors="#999999",
                linewidths=0.8,
            )
        for ax, what in ((left, "task success"), (right, "fidelity")):
            _dress(ax, f"{n} points: {what}", lim_x, lim_y)
    _legend(fig)
    if mappable is not None:
        bar = fig.colorbar(mappable, ax=axes[:, 1].tolist(), shrink=0.8)
        bar.set_label("fidelity (deviation / motion size)", fontsize=8)
    fig.suptitle(f"{title}  (height {height:.2f} m; base at the origin)", fontsize=10)
    return fig


def _dress(ax: Any, title: str, lim_x: tuple[float, float], lim_y: tuple[float, float]) -> None:
    """One panel's base marker, limits [m], grid and labels."""
    from matplotlib.patches import FancyArrow, Rectangle

    # the base: a white square outlined in black, unlike every outcome's dot
    ax.add_patch(
        Rectangle(
            (-0.05, -0.05),
            0.1,
            0.1,
            facecolor="white",
            edgecolor="black",
            lw=1.2,
            zorder=3,
            gid="robot_base",
        )
    )
    ax.add_patch(FancyArrow(0, 0, 0.12, 0, width=0.012, head_width=0.04, color="#222222", zorder=4))
    ax.set_xlim(*lim_x)
    ax.set_ylim(*lim_y)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)


def _legend(fig: Any) -> None:
    """The outcome colours, the no-fidelity ring and the base, under the panels."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], marker="o", ls="", color=c, label=k) for k, c in OUTCOME_COLOURS.items()
    ]
    handles.append(
        Line2D([], [], marker="o", ls="", mfc="none", mec="#999999", label="no fidelity")
    )
    handles.append(Line2D([], [], marker="s", ls="", mfc="white", mec="black", label="robot base"))
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8, frameon=False)


def _spacing(xs: Sequence[float], ys: Sequence[float]) -> float:
    """The smallest distance [m] between two distinct placements (0.05 if only one)."""
    p = np.unique(np.round(np.column_stack([xs, ys]), 9), axis=0)
    if len(p) < 2:
        return 0.05
    d = np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(axis=2))
    d[np.arange(len(p)), np.arange(len(p))] = np.inf
    return float(d.min())


def write_maps(rows: Iterable[Mapping[str, Any]], out: str | Path) -> list[Path]:
    """One ``reach_<robot>_<command>.png`` per robot × command of ``rows``, in ``out``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    out = Path(out)
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["robot"], r["command"]), []).append(r)
    written = []
    for (robot, command), sel in groups.items():
        fig = plot_map(sel, title=f"{robot}: {command}")
        FigureCanvasAgg(fig)
        path = out / map_name(robot, command)
        atomic_write(path, lambda tmp, fig=fig: fig.savefig(tmp, format="png", dpi=110))
        written.append(path)
    return written
