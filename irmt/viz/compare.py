"""Several plans in one scene, each robot in its own lane, for comparing arms on one motion.

Each plan is drawn whole (robot, object, interaction, paths: :func:`irmt.viz.scene.add_plan`)
in its robot's base frame, then its root node is moved sideways (along the scene's y axis) into
its own lane, so every arm shows the same object and interaction at the same place relative to
its own base. A label above each lane names the robot and its outcome. One plan is one lane at
the origin.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import meshcat
import numpy as np

from irmt.viz.animation import add_animation
from irmt.viz.camera import set_camera
from irmt.viz.geometry import scaled, translation
from irmt.viz.meshes import DEFAULT_RESOLUTION
from irmt.viz.planio import ViewRobot, read_plan
from irmt.viz.scene import PlanScene, add_plan, label_scale, text_sprite

__all__ = ["add_plans", "lane_label", "lane_offsets", "lane_widths", "plan_caption"]

log = logging.getLogger(__name__)


def lane_offsets(widths: Sequence[float], margin: float = 0.35) -> np.ndarray:
    """Lane centres (n, 3) [m] along y, in plan order from +y to −y (left to right seen from
    the front), each lane ``widths[i]`` [m] wide plus ``margin``, centred on the origin."""
    w = np.asarray(widths, float) + margin
    edges = np.r_[0.0, np.cumsum(w)]
    centres = (edges[:-1] + edges[1:]) / 2 - edges[-1] / 2
    out = np.zeros((len(w), 3))
    out[:, 1] = -centres
    return out


def lane_label(plan: dict[str, Any]) -> str:
    """The label over a plan's lane: ``"panda: success"`` or ``"ur5: joint_limit at 15"``
    (the failure's reason and waypoint)."""
    robot = plan.get("robot", "?")
    if plan.get("success"):
        return f"{robot}: success"
    f = plan.get("failure") or {}
    where = f" at {f['waypoint']}" if isinstance(f.get("waypoint"), int) else ""
    return f"{robot}: {f.get('reason', 'failed')}{where}"


def lane_widths(scenes: Sequence[Any]) -> list[float]:
    """Each lane's width [m] along y: what is drawn, and at least the arm's reach bound (so
    arms spaced by their reach never overlap in the default view, whatever they do)."""
    return [
        max(float(s.bounds[1, 1] - s.bounds[0, 1]), float(getattr(s, "reach", 0.0))) for s in scenes
    ]


def plan_caption(plan: dict[str, Any]) -> str:
    """One line saying which robot, which command, and how the plan went."""
    cmd = plan.get("command") or {}
    what = " ".join(str(cmd.get(k, "")) for k in ("action", "object")).strip()
    motion = cmd.get("motion")
    if motion:
        what += f" ({motion})"
    n = len(plan.get("waypoints") or [])
    reached = sum(bool(d.get("reached")) for d in plan.get("diagnostics") or [])
    traj = plan.get("trajectory")
    dur = f", {traj['t'][-1] - traj['t'][0]:.2f} s" if traj and traj.get("t") else ", no trajectory"
    if plan.get("success"):
        outcome = f"success, {reached}/{n} waypoints{dur}"
    else:
        f = plan.get("failure") or {}
        outcome = f"FAILED at waypoint {f.get('waypoint')}: {f.get('reason', '?')}"
        if f.get("detail"):
            outcome += f" ({f['detail']})"
        outcome += f"; {reached}/{n} waypoints reached{dur}"
    return f"{plan.get('robot', '?')}: {what or 'plan'} — {outcome}"


def add_plans(
    vis: meshcat.Visualizer,
    plans: Sequence[Any],
    *,
    view_robots: Sequence[ViewRobot | None] | None = None,
    image: np.ndarray | None = None,
    resolution: float = DEFAULT_RESOLUTION,
    fps: float = 30.0,
    animate: bool = True,
    play: bool = True,
    margin: float = 0.35,
    fixture_qs: Sequence[Any] | None = None,
) -> tuple[list[PlanScene], np.ndarray]:
    """Draw ``plans`` side by side into ``vis``, aim the camera at them and add the animation.

    Returns the scenes and the camera target [m] (the middle of everything drawn).

    ``fixture_qs``: per plan, its fixture's joint values per frame when known (a physics
    replay), or None to derive them from the tool path (see ``add_plan(fixture_q=...)``).

    Plan ``i`` goes under ``/meshcat/plans/<i>_<robot>``. Plans answering different commands
    are drawn anyway (with a warning): the comparison is then of different motions.
    """
    if not plans:
        raise ValueError("add_plans needs at least one plan")
    dicts = [read_plan(p) for p in plans]
    cmds = {str(sorted((d.get("command") or {}).items())) for d in dicts}
    if len(cmds) > 1:
        log.warning("the plans answer different commands; comparing different motions")
    robots_ = list(view_robots) if view_robots is not None else [None] * len(dicts)
    scenes: list[PlanScene] = []
    fqs = list(fixture_qs) if fixture_qs is not None else [None] * len(dicts)
    for i, (plan, vr, fq) in enumerate(zip(dicts, robots_, fqs, strict=True)):
        name = "".join(c if c.isalnum() or c in "-_" else "_" for c in str(plan.get("robot")))
        scenes.append(
            add_plan(
                vis,
                plan,
                root=f"plans/{i}_{name}",
                view_robot=vr,
                image=image,
                resolution=resolution,
                fps=fps,
                fixture_q=fq,
            )
        )
    if len(scenes) > 1:
        widths = lane_widths(scenes)
        centres = [float(s.bounds[:, 1].mean()) for s in scenes]
        for s, off, c in zip(scenes, lane_offsets(widths, margin), centres, strict=True):
            s.place(off - np.array([0.0, c, 0.0]))
            top = s.bounds[1].copy()
            top[:2] = [0.0, 0.0]
            label = lane_label(s.plan)
            node = vis[s.root]["title"]
            node.set_object(text_sprite(label))
            node.set_transform(
                scaled(translation(top + np.array([0.0, 0.0, 0.12])), label_scale(label))
            )
    lo = np.min([s.world_bounds[0] for s in scenes], axis=0)
    hi = np.max([s.world_bounds[1] for s in scenes], axis=0)
    target = set_camera(vis, np.array([lo, hi]), many=len(scenes) > 1)
    if animate:
        add_animation(vis, scenes, play=play)
    return scenes, target
