"""A reachability study in the scene: each robot at home, every placement a coloured sphere.

A study folder (``irmt reach ... --out DIR``: ``DIR/results.csv`` and ``DIR/study.json``) is
read by :func:`read_study` into a :class:`Study`. :func:`add_study` draws it into a Meshcat
scene, one lane per robot (as :mod:`~irmt.viz.compare` lays out plans): the robot at its
home posture (``robot.q_home``) in its base frame, and one small sphere per run at the run's
start point (``start_x``, ``start_y``, ``start_z`` [m], base frame; the object placement
``distance``, ``height``, ``bearing`` for a run that raised and has none). Sphere colours (the
same as the ``reach_*.png`` maps, :data:`irmt.reach.maps.OUTCOME_COLOURS`):

- green: task success (planned and faithful);
- orange: planned but not faithful;
- red: not planned (the failure reason is in the sphere's node name and the caption);
- grey: the run raised an error.

**Selector.** The runs of one (command, point count) all stand at the same start points, so
each such group is one Meshcat node, ``/meshcat/studies/<i>_<robot>/placements/<command>/n<N>``
(command slugged: ``shake-bottle``), and the viewer's own scene tree (Open Controls → Scene)
toggles them. Only the first group (the study's first command, its first point count) is shown
at first; the others are drawn hidden, since overlapping spheres would hide each other. Each
sphere's node is named after its placement and outcome: ``d0.600_h0.300_b+0.000_out_of_reach``.

:func:`add_views` draws studies and plans together, in argument order, each robot of a study and
each plan in its own lane; :func:`views_html` writes the offline page of that (as
:func:`irmt.viz.static.plans_html` does for plans). Importing this module imports neither
meshcat nor matplotlib (the drawing functions do).

This module lives beside the study (it reads ``irmt.reach``'s results) and draws with
:mod:`irmt.viz`, so the arrow points from the study to the viewer and never back.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from irmt.reach.maps import outcome
from irmt.reach.results import COLUMNS, ResultsError, read_results
from irmt.viz.errors import PlanRobotError, StudyInputError
from irmt.viz.geometry import link_origins, scaled, translation
from irmt.viz.planio import ViewRobot, load_plan_robot, read_plan
from predictor.atomic import atomic_write_text

__all__ = [
    "OUTCOME_COLORS",
    "Marker",
    "Study",
    "StudyInputError",
    "StudyLane",
    "add_study",
    "add_views",
    "is_study_path",
    "load_study_robots",
    "read_study",
    "study_caption",
    "views_caption",
    "views_html",
    "write_views_html",
]

log = logging.getLogger(__name__)

OUTCOME_COLORS: dict[str, int] = {
    "task success": 0x2CA02C,
    "planned, unfaithful": 0xFF7F0E,
    "not planned": 0xD62728,
    "error": 0x444444,
}
"""Sphere colour (0xRRGGBB) per outcome: those of the ``reach_*.png`` maps."""

_WORDS = {
    "task success": "green",
    "planned, unfaithful": "orange",
    "not planned": "red",
    "error": "grey",
}


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", str(text).lower()).strip("-") or "x"


def _node_name(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in str(text))


# ------------------------------------------------------------------------------ reading


@dataclass(frozen=True, eq=False)
class Study:
    """A study's results as the viewer reads them.

    Attributes:
        path: The ``results.csv`` file.
        rows: Its typed rows (:func:`irmt.reach.read_results`), in file order.
        robots, commands, points: The axes in the study's order (``study.json``'s grid when
            it is there and readable, else first appearance; point counts high to low), only
            those with rows.
        grid: ``study.json``'s ``grid`` object (None without one).
    """

    path: Path
    rows: tuple[dict[str, Any], ...]
    robots: tuple[str, ...]
    commands: tuple[str, ...]
    points: tuple[int, ...]
    grid: dict[str, Any] | None = None

    @property
    def name(self) -> str:
        """The study folder's name."""
        return self.path.parent.name or str(self.path.parent)


def is_study_path(path: str | os.PathLike[str]) -> bool:
    """Whether ``irmt view`` reads ``path`` as a study: a folder, or a ``.csv`` file."""
    p = Path(path)
    return p.is_dir() or p.suffix.lower() == ".csv"


def _ordered(first: Sequence[Any], present: Sequence[Any]) -> tuple[Any, ...]:
    have = list(dict.fromkeys(present))
    return tuple(
        [v for v in dict.fromkeys(first) if v in have] + [v for v in have if v not in first]
    )


def read_study(path: str | os.PathLike[str]) -> Study:
    """Read a study folder (or its ``results.csv``).

    Raises :class:`StudyInputError` naming the file: a folder without ``results.csv``, a file
    that cannot be read, a CSV whose header is not a study's columns, or one without runs. An
    unreadable ``study.json`` only warns (the rows carry everything drawn).
    """
    p = Path(path)
    hint = "give a study folder written by `irmt reach ... --out DIR` (or its results.csv)"
    if p.is_dir():
        csv = p / "results.csv"
        if not csv.is_file():
            extra = ""
            if (p / "plan.json").is_file():
                extra = f"; it holds plan.json: give {p / 'plan.json'} to view that plan"
            raise StudyInputError(f"{p}: no results.csv in this folder; {hint}{extra}")
    else:
        csv = p
    try:
        rows = read_results(csv)
    except ResultsError:
        raise StudyInputError(
            f"{csv}: not the results.csv of a reachability study (its header is not the "
            f"columns {', '.join(COLUMNS[:4])}, …, {COLUMNS[-1]}); {hint}"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyInputError(f"{csv}: cannot read the study results ({exc}); {hint}") from exc
    if not rows:
        raise StudyInputError(
            f"{csv}: holds no runs (a study that has not finished one yet?); finish it with "
            "`irmt reach ... --out DIR --resume`"
        )
    grid: dict[str, Any] | None = None
    meta = csv.parent / "study.json"
    if meta.is_file():
        try:
            data = json.loads(meta.read_text(encoding="utf-8"))
            grid = data["grid"] if isinstance(data.get("grid"), dict) else None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError, KeyError) as exc:
            log.warning("%s: unreadable (%s); ordering the study by its rows", meta, exc)
    g = grid or {}
    robots = _ordered(list(g.get("robots") or []), [r["robot"] for r in rows])
    commands = _ordered(list(g.get("commands") or []), [r["command"] for r in rows])
    present = sorted({int(r["points"]) for r in rows}, reverse=True)
    points = _ordered([int(n) for n in g.get("points") or []], present)
    return Study(csv, tuple(rows), robots, commands, points, grid)


def load_study_robots(study: Study) -> dict[str, ViewRobot]:
    """Each robot of ``study`` as the viewer shows it (missing meshes fall back, with
    warnings, as for plans). Raises :class:`PlanRobotError` naming the study file and robot."""
    out: dict[str, ViewRobot] = {}
    for name in study.robots:
        try:
            out[name] = load_plan_robot({"robot": name, "_origin": str(study.path)})
        except PlanRobotError as exc:
            raise PlanRobotError(
                f"{study.path}: the study's robot {name!r} cannot be loaded: {exc.__cause__ or exc}"
            ) from exc
    return out


# ------------------------------------------------------------------------------ drawing


@dataclass(frozen=True)
class Marker:
    """One run of a study drawn as a sphere.

    ``position`` [m] in the robot's base frame; ``node``: its path relative to the lane's root;
    ``outcome``: a key of :data:`OUTCOME_COLORS`; ``reason``: the failure reason of a run not
    planned, the error of one that raised ("" otherwise).
    """

    id: str
    command: str
    points: int
    position: tuple[float, float, float]
    outcome: str
    color: int
    reason: str
    node: str


@dataclass(eq=False)
class StudyLane:
    """One robot of a study drawn under ``/meshcat/<root>``.

    ``groups``: (command, points) → node path relative to the root, in the study's order;
    ``shown``: the group visible at first; ``bounds``: (2, 3) min / max corner [m] of what is
    drawn in the root's frame; ``offset``: where the root is placed [m].
    """

    study: Study
    robot_name: str
    root: str
    view_robot: ViewRobot
    visualizer: Any  # CompactMeshcatVisualizer
    markers: tuple[Marker, ...]
    groups: dict[tuple[str, int], str]
    shown: tuple[str, int]
    bounds: np.ndarray
    radius: float
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    warnings: list[str] = field(default_factory=list)

    @property
    def world_bounds(self) -> np.ndarray:
        return self.bounds + self.offset[None, :]

    @property
    def label(self) -> str:
        ok = sum(m.outcome == "task success" for m in self.markers)
        return f"{self.robot_name}: {ok}/{len(self.markers)} ok"

    def place(self, offset: Sequence[float]) -> None:
        """Move the lane (robot and spheres) to ``offset`` [m] in the scene."""
        self.offset = np.asarray(offset, float).reshape(3).copy()
        self.visualizer.viewer.set_transform(translation(self.offset))

    def counts(self, group: tuple[str, int] | None = None) -> dict[str, int]:
        """Runs per outcome (every key of :data:`OUTCOME_COLORS`), of one group or all."""
        out = dict.fromkeys(OUTCOME_COLORS, 0)
        for m in self.markers:
            if group is None or (m.command, m.points) == group:
                out[m.outcome] += 1
        return out

    def reasons(self, group: tuple[str, int] | None = None) -> dict[str, int]:
        """Not-planned runs per failure reason, of one (command, points) group or all."""
        out: dict[str, int] = {}
        for m in self.markers:
            if m.outcome == "not planned" and (group is None or (m.command, m.points) == group):
                key = m.reason or "unknown"
                out[key] = out.get(key, 0) + 1
        return dict(sorted(out.items()))


def _position(row: Mapping[str, Any]) -> tuple[float, float, float]:
    p = (float(row["start_x"]), float(row["start_y"]), float(row["start_z"]))
    if all(math.isfinite(v) for v in p):
        return p
    d, b = float(row["distance"]), float(row["bearing"])
    return (d * math.cos(b), d * math.sin(b), float(row["height"]))


def _radius(positions: np.ndarray) -> float:
    """Sphere radius [m]: 0.3 × the smallest spacing of distinct placements, in [6, 30] mm."""
    p = np.unique(np.round(positions, 4), axis=0)
    if len(p) < 2:
        return 0.015
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    d[d < 1e-3] = np.inf
    return float(np.clip(0.3 * d.min(), 0.006, 0.03))


_FOOTPRINT = np.array([[x, y, 0.0] for x in (-0.12, 0.12) for y in (-0.12, 0.12)])
"""[m] corners of a square around the base counted in a lane's bounds: link origins alone give
an arm at home a lane a few centimetres wide, and its meshes are wider."""


def _draw_robot(node: Any, vr: ViewRobot, resolution: float) -> Any:
    from irmt.viz.meshes import load_robot_meshes

    viz = load_robot_meshes(node, vr, resolution)
    viz.display(vr.robot.q_home)
    return viz


def _lane_groups(
    commands: Sequence[str], points: Sequence[int], rows: Sequence[Mapping[str, Any]]
) -> dict[tuple[str, int], str]:
    """(command, points) → node path under the lane root, for the groups that have rows, in
    the study's order."""
    groups: dict[tuple[str, int], str] = {}
    for c in commands:
        for n in points:
            if any(r["command"] == c and int(r["points"]) == n for r in rows):
                groups[(c, n)] = f"placements/{_slug(c)}/n{n}"
    return groups


def _marker_reason(kind: str, row: Mapping[str, Any]) -> str:
    """The failure reason of a run not planned, the error of one that raised, else ""."""
    return (
        row["error"]
        if kind == "error"
        else (row["failure_reason"] or "unknown")
        if kind == "not planned"
        else ""
    )


def _draw_markers(
    node: Any,
    rows: Sequence[Mapping[str, Any]],
    positions: np.ndarray,
    groups: Mapping[tuple[str, int], str],
    radius: float,
) -> list[Marker]:
    """One sphere per run under ``node``, coloured by outcome, named after its placement."""
    import meshcat.geometry as mg

    markers: list[Marker] = []
    used: set[str] = set()
    for r, pos in zip(rows, positions, strict=True):
        kind = outcome(r)
        reason = _marker_reason(kind, r)
        tag = {"task success": "ok", "planned, unfaithful": "unfaithful"}.get(kind)
        tag = tag or ("error" if kind == "error" else _node_name(reason))
        base = (
            f"{groups[(r['command'], int(r['points']))]}/d{r['distance']:.3f}"
            f"_h{r['height']:.3f}_b{r['bearing']:+.3f}_{tag}"
        )
        path, i = base, 1
        while path in used:
            i += 1
            path = f"{base}_{i}"
        used.add(path)
        color = OUTCOME_COLORS[kind]
        sphere = node[path]
        sphere.set_object(mg.Sphere(radius), mg.MeshPhongMaterial(color=color))
        sphere.set_transform(translation(pos))
        markers.append(
            Marker(
                id=r["id"],
                command=r["command"],
                points=int(r["points"]),
                position=tuple(float(v) for v in pos),
                outcome=kind,
                color=color,
                reason=reason,
                node=path,
            )
        )
    return markers


def _lane_bounds(vr: ViewRobot, positions: np.ndarray, radius: float) -> np.ndarray:
    """(2, 3) min / max corner [m] of a lane: the arm at home, its footprint, the spheres; the
    floor (z = 0) included."""
    pts = np.vstack(
        [
            link_origins(vr.robot, None, vr.robot.q_home),
            _FOOTPRINT,
            positions + radius,
            positions - radius,
        ]
    )
    bounds = np.array([pts.min(axis=0), pts.max(axis=0)])
    bounds[0, 2] = min(bounds[0, 2], 0.0)
    return bounds


def add_study(
    vis: Any,
    study: Study | str | os.PathLike[str],
    *,
    view_robots: Mapping[str, ViewRobot] | None = None,
    resolution: float | None = None,
    first_lane: int = 0,
) -> list[StudyLane]:
    """Draw ``study`` into the meshcat ``Visualizer`` ``vis``: one lane per robot, under
    ``/meshcat/studies/<first_lane + k>_<robot>``, every lane at the origin (see
    :func:`add_views` for side by side). ``view_robots``: the robots if already loaded
    (:func:`load_study_robots`); ``resolution`` [m]: mesh decimation grid."""
    from irmt.viz.meshes import DEFAULT_RESOLUTION

    st = study if isinstance(study, Study) else read_study(study)
    robots = dict(view_robots) if view_robots is not None else load_study_robots(st)
    res = DEFAULT_RESOLUTION if resolution is None else resolution
    lanes: list[StudyLane] = []
    for k, name in enumerate(st.robots):
        vr = robots[name]
        root = f"studies/{first_lane + k}_{_node_name(Path(name).stem if '/' in name else name)}"
        node = vis[root]
        viz = _draw_robot(node, vr, res)
        mine = [r for r in st.rows if r["robot"] == name]
        positions = np.array([_position(r) for r in mine], float).reshape(-1, 3)
        radius = _radius(positions)
        groups = _lane_groups(st.commands, st.points, mine)
        markers = _draw_markers(node, mine, positions, groups, radius)
        shown = next(iter(groups))
        for g, path in groups.items():
            if g != shown:
                node[path].set_property("visible", False)
        lanes.append(
            StudyLane(
                study=st,
                robot_name=name,
                root=root,
                view_robot=vr,
                visualizer=viz,
                markers=tuple(markers),
                groups=groups,
                shown=shown,
                bounds=_lane_bounds(vr, positions, radius),
                radius=radius,
                warnings=list(vr.warnings),
            )
        )
    return lanes


def _front_camera(vis: Any, bounds: np.ndarray, fov_deg: float = 75.0) -> np.ndarray:
    """Place the default camera in front of the lanes (+x), a little to the side and high
    above, so the placements stand before the robots and the lanes side by side (the first on
    the left); returns the target [m].
    (:func:`~irmt.viz.camera.set_camera` looks along the lanes, from the side.)"""
    from irmt.viz.camera import draw_floor, three_coords

    draw_floor(vis, bounds)
    lo, hi = np.asarray(bounds, float)
    target = (lo + hi) / 2
    half = np.maximum((hi - lo) / 2, 0.15)
    direction = np.array([1.0, -0.35, 0.9])
    direction /= np.linalg.norm(direction)
    distance = float(np.linalg.norm(half)) / np.sin(np.radians(fov_deg) / 2)
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", three_coords(target + direction * distance)
    )
    return target


def _draw_items(
    vis: Any,
    items: Sequence[Any],
    view_robots: Sequence[Any],
    image: np.ndarray | None,
    resolution: float,
    fps: float,
) -> list[Any]:
    """Each item's lanes, in order: a study's one per robot, a plan's one."""
    from irmt.viz.scene import add_plan

    lanes: list[Any] = []
    for item, vr in zip(items, view_robots, strict=True):
        if isinstance(item, Study) or (
            isinstance(item, (str, os.PathLike)) and is_study_path(item)
        ):
            lanes += add_study(
                vis, item, view_robots=vr, resolution=resolution, first_lane=len(lanes)
            )
        else:
            plan = read_plan(item)
            name = _node_name(plan.get("robot"))
            lanes.append(
                add_plan(
                    vis,
                    plan,
                    root=f"plans/{len(lanes)}_{name}",
                    view_robot=vr,
                    image=image,
                    resolution=resolution,
                    fps=fps,
                )
            )
    return lanes


def _place_lanes(vis: Any, lanes: Sequence[Any], margin: float, front: bool) -> None:
    """Set the lanes side by side, ``margin`` [m] apart, each titled above its top."""
    from irmt.viz.compare import lane_label, lane_offsets, lane_widths
    from irmt.viz.scene import PlanScene, label_scale, text_sprite

    widths = lane_widths(lanes)
    centres = [float(s.bounds[:, 1].mean()) for s in lanes]
    offsets = lane_offsets(widths, margin)
    if front:  # seen from +x, -y is on the left: the first lane goes there
        offsets[:, 1] *= -1
    for s, off, c in zip(lanes, offsets, centres, strict=True):
        s.place(off - np.array([0.0, c, 0.0]))
        top = s.bounds[1].copy()
        top[:2] = [0.0, 0.0]
        if isinstance(s, PlanScene):
            label = lane_label(s.plan)
        else:
            label = s.label
        node = vis[s.root]["title"]
        node.set_object(text_sprite(label))
        node.set_transform(
            scaled(translation(top + np.array([0.0, 0.0, 0.12])), label_scale(label))
        )


def add_views(
    vis: Any,
    items: Sequence[Any],
    *,
    view_robots: Sequence[Any] | None = None,
    image: np.ndarray | None = None,
    resolution: float | None = None,
    fps: float = 30.0,
    animate: bool = True,
    play: bool = True,
    margin: float = 0.35,
) -> tuple[list[Any], np.ndarray]:
    """Draw studies and plans side by side into ``vis``, aim the camera, animate the plans.

    ``items``: each a :class:`Study` (or a study folder / ``results.csv`` path, read with
    :func:`read_study`) or a plan (dict, ``Plan`` or ``plan.json`` path); ``view_robots``:
    per item, a study's robots (name → :class:`ViewRobot`) or a plan's :class:`ViewRobot`, or
    None to load them. Lanes follow the items' order (a study: one lane per robot): plan lanes
    under ``/meshcat/plans/<i>_<robot>``, study lanes ``/meshcat/studies/<i>_<robot>``, ``i``
    the lane's index. Returns the lanes (:class:`StudyLane` and
    :class:`~irmt.viz.scene.PlanScene`) and the camera target [m].
    """
    from irmt.viz.animation import add_animation
    from irmt.viz.camera import set_camera
    from irmt.viz.meshes import DEFAULT_RESOLUTION
    from irmt.viz.scene import PlanScene

    if not items:
        raise ValueError("add_views needs at least one study or plan")
    res = DEFAULT_RESOLUTION if resolution is None else resolution
    robots_ = list(view_robots) if view_robots is not None else [None] * len(items)
    lanes = _draw_items(vis, items, robots_, image, res, fps)
    front = any(isinstance(s, StudyLane) for s in lanes)
    if len(lanes) > 1:
        _place_lanes(vis, lanes, margin, front)
    lo = np.min([s.world_bounds[0] for s in lanes], axis=0)
    hi = np.max([s.world_bounds[1] for s in lanes], axis=0)
    if front:
        target = _front_camera(vis, np.array([lo, hi]))
    else:
        target = set_camera(vis, np.array([lo, hi]), many=len(lanes) > 1)
    plans = [s for s in lanes if isinstance(s, PlanScene)]
    if animate and plans:
        add_animation(vis, plans, play=play)
    return lanes, target


# ------------------------------------------------------------------------------ captions


def _counts_text(c: Mapping[str, int]) -> str:
    return "/".join(str(c[k]) for k in ("task success", "planned, unfaithful", "not planned"))


def study_caption(lane: StudyLane, max_groups: int = 8) -> str:
    """Lines saying what a study lane shows: runs per colour, reasons, the shown group."""
    c = lane.counts()
    parts = [f"{c['task success']} green", f"{c['planned, unfaithful']} orange"]
    reasons = lane.reasons()
    red = f"{c['not planned']} red"
    if reasons:
        red += " (" + ", ".join(f"{k} {v}" for k, v in reasons.items()) + ")"
    parts.append(red)
    if c["error"]:
        parts.append(f"{c['error']} grey (raised an error)")
    lines = [
        f"{lane.robot_name} — study {lane.study.name}: {len(lane.markers)} runs: "
        + ", ".join(parts)
    ]
    by_cmd: dict[str, list[str]] = {}
    for cmd, n in list(lane.groups)[:max_groups]:
        cell = f"{n} pts {_counts_text(lane.counts((cmd, n)))}"
        why = lane.reasons((cmd, n))
        if why:  # each cell's failure reasons, not only the lane's
            cell += " [" + ", ".join(f"{k} {v}" for k, v in why.items()) + "]"
        by_cmd.setdefault(cmd, []).append(cell)
    for cmd, cells in by_cmd.items():
        lines.append(f"  {cmd}: " + ", ".join(cells) + " (green/orange/red)")
    if len(lane.groups) > max_groups:
        lines.append(f"  … {len(lane.groups) - max_groups} more (command, points) groups")
    return "\n".join(lines)


def views_caption(lanes: Sequence[Any]) -> str:
    """The page's caption: a legend, then one entry per lane (plans: their outcome)."""
    from irmt.viz.compare import plan_caption
    from irmt.viz.scene import PlanScene

    studies = [s for s in lanes if isinstance(s, StudyLane)]
    lines: list[str] = []
    if studies:
        lines.append(
            "Study placements, one sphere per run at its start point: green = task success, "
            "orange = planned but not faithful, red = not planned (its reason in [brackets],"
            " and in the sphere's name in the scene tree), grey = the run raised; the robot"
            " stands at its base."
        )
    for s in lanes:
        lines.append(plan_caption(s.plan) if isinstance(s, PlanScene) else study_caption(s))
        for w in s.warnings:
            lines.append(f"warning: {w}")
    if any(len(s.groups) > 1 for s in studies):
        cmd, n = studies[0].shown
        lines.append(
            f"Shown: {cmd}, {n} points; other groups: Open Controls → Scene → meshcat → "
            "studies → <lane> → placements."
        )
    return "\n".join(lines)


def views_html(
    items: Sequence[Any] | Any,
    *,
    image: Any = None,
    resolution: float | None = None,
    fps: float = 30.0,
    title: str | None = None,
    view_robots: Sequence[Any] | None = None,
) -> tuple[str, list[Any]]:
    """The self-contained page of studies and plans side by side: ``(html, lanes)`` (the
    arguments as :func:`add_views`; ``image`` is shown with the plans)."""
    from irmt.viz.static import recording_visualizer, static_html

    many = list(items) if isinstance(items, (list, tuple)) else [items]
    vis = recording_visualizer()
    lanes, target = add_views(
        vis, many, view_robots=view_robots, image=image, resolution=resolution, fps=fps
    )
    names = []
    for s in lanes:
        robot = s.robot_name if isinstance(s, StudyLane) else s.plan.get("robot")
        names.append(str(robot))
    name = title or "irmt: " + ", ".join(dict.fromkeys(names))
    page = static_html(vis, title=name, caption=views_caption(lanes), camera_target=target)
    return page, lanes


def write_views_html(path: str | os.PathLike[str], items: Any, **kwargs: Any) -> Path:
    """Write :func:`views_html` to ``path`` atomically; returns the path."""
    text, _ = views_html(items, **kwargs)
    return atomic_write_text(path, text)
