"""Seeing a plan: a Meshcat scene and animation, a self-contained HTML page, side-by-side
comparison of arms, and PNG plots.

Every function takes a plan as an ``irmt.plan/1`` dict (``Plan.to_json()``), a ``Plan`` or a
``plan.json`` path. Importing this package imports neither meshcat nor matplotlib; the
submodules do: :mod:`~irmt.viz.scene` (one plan into a Meshcat scene),
:mod:`~irmt.viz.animation` (its timed motion), :mod:`~irmt.viz.static` (the offline
page), :mod:`~irmt.viz.compare` (several plans side by side), :mod:`~irmt.viz.live`
(a live viewer on a free port), :mod:`~irmt.viz.plots` (matplotlib PNGs).
:mod:`~irmt.viz.gripper` moves the finger links with a phased plan's gripper command.
:mod:`irmt.reach.view` shows a reachability study's folder (``irmt reach --out DIR``) with
these parts: each robot at home and every run as a sphere at its start point, coloured by
outcome.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from irmt.viz.errors import PlanInputError, PlanRobotError, StudyInputError, VizError

__all__ = [
    "PlanInputError",
    "PlanRobotError",
    "StudyInputError",
    "VizError",
    "plan_page",
    "write_plan_outputs",
]


def plan_page(plans: Any, **kwargs: Any) -> str:
    """The self-contained HTML page of one plan, or of several side by side (see
    :func:`irmt.viz.static.plans_html` for the options)."""
    from irmt.viz.static import plans_html

    return plans_html(plans, **kwargs)[0]


def write_plan_outputs(
    plan_json: Any,
    out_dir: str | os.PathLike[str],
    *,
    html: bool = True,
    plots: bool = True,
    image: Any = None,
) -> list[Path]:
    """Write a plan's page and plots into ``out_dir`` (created if needed), each file atomically:
    ``plan.html`` (the animated 3-D replay, offline), ``joints.png``, ``waypoints.png`` and,
    when the prediction has a heatmap, ``heatmap.png``. ``image``: the object image (H, W, 3)
    uint8, shown in the page and under the heatmap. Returns the written paths, in that order.

    Raises :class:`PlanInputError` for a plan that is not ``irmt.plan/1`` and
    :class:`PlanRobotError` when its robot cannot be loaded; missing meshes only warn.
    """
    from irmt.viz.planio import load_plan_robot, read_plan

    plan = read_plan(plan_json)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    view_robot = load_plan_robot(plan) if html or plots else None
    if html:
        from irmt.viz.static import plans_html, write_text_atomic

        page, _ = plans_html(plan, image=image, view_robots=[view_robot])
        written.append(write_text_atomic(out / "plan.html", page))
    if plots:
        from irmt.viz.plots import plot_plan

        for info in plot_plan(plan, out, robot=view_robot.robot, image=image).values():
            written.append(Path(info["path"]))
    return written
