"""The plan's motion as a Meshcat animation with the trajectory's real timing.

One keyframe per resampled trajectory sample (``fps`` per second, the last at the trajectory's
end), one clip per robot geometry node: the viewer's own Animations panel then plays, pauses and
scrubs it (its ``time`` slider is in seconds of the trajectory). Only placements are animated:
the meshes are sent once (:mod:`irmt.viz.scene`). The fixture's moving bodies (the drawer,
the door, a held cup) get a clip each too (:func:`irmt.viz.fixture.fixture_frames`), and
the finger links follow the gripper's closure per frame (:mod:`irmt.viz.gripper`).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import meshcat
import pinocchio as pin
from meshcat.animation import Animation

from irmt.viz.scene import PlanScene

__all__ = ["add_animation", "animation_duration", "plan_animation"]

log = logging.getLogger(__name__)


def plan_animation(scenes: PlanScene | Sequence[PlanScene], fps: float | None = None) -> Animation:
    """The animation of one or several drawn plans (their robots move together from t = 0; a
    shorter motion holds its last posture). ``fps`` defaults to the scenes' resampling rate."""
    if isinstance(scenes, PlanScene):
        scenes = [scenes]
    rates = {s.motion.fps for s in scenes if s.motion is not None}
    rate = float(fps or (rates.pop() if len(rates) == 1 else 30.0))
    anim = Animation(default_framerate=rate)
    for s in scenes:
        if s.motion is None or len(s.motion.t) < 2:
            continue
        viz = s.visualizer
        robot = s.robot
        gm, gd = viz.visual_model, viz.visual_data
        names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in gm.geometryObjects]
        data = viz.data
        fixture = s.fixture_frames or []
        rig, closure = s.fingers, s.closure
        fingers = {}  # closure -> placements relative to the parent joints (few distinct)
        moved = set(rig.geometry) if rig is not None and closure is not None else set()
        for k_frame, (t, a) in enumerate(zip(s.motion.t, s.motion.angles, strict=True)):
            frame = float(t) * rate
            q = robot.configuration(a)
            pin.forwardKinematics(robot.model, data, q)
            pin.updateGeometryPlacements(robot.model, data, gm, gd)
            fv = anim.at_frame(viz.viewer, frame)
            for k, name in enumerate(names):
                if k in moved:
                    continue  # a finger: placed below with the gripper's closure
                # The mesh scale stays in the node's static transform; animate pose only.
                fv[name].set_transform(gd.oMg[k].homogeneous)
            if moved:
                c = round(float(closure[min(k_frame, len(closure) - 1)]), 6)
                rel = fingers.get(c)
                if rel is None:
                    rel = fingers[c] = rig.placements(c)
                for j, (g, pj) in enumerate(zip(rig.geometry, rig.parent_joints, strict=True)):
                    fv[names[g]].set_transform(data.oMi[pj].homogeneous @ rel[j])
            if k_frame < len(fixture):  # the drawer slides, the door swings, with the hand
                for body, pose in fixture[k_frame].items():
                    fv[f"fixture/{body}"].set_transform(pose)
    return anim


def add_animation(
    vis: meshcat.Visualizer,
    scenes: PlanScene | Sequence[PlanScene],
    *,
    play: bool = True,
    repetitions: int = 1,
    fps: float | None = None,
) -> Animation | None:
    """Build :func:`plan_animation` and send it to ``vis`` (None when no plan has a motion)."""
    anim = plan_animation(scenes, fps=fps)
    if not anim.clips:
        log.info("no trajectory to animate")
        return None
    vis.set_animation(anim, play=play, repetitions=repetitions)
    return anim


def animation_duration(anim: Animation) -> float:
    """Length [s] of an animation built by :func:`plan_animation`."""
    end = 0.0
    for clip in anim.clips.values():
        for track in clip.tracks.values():
            if track.frames:
                end = max(end, track.frames[-1] / clip.fps)
    return end
