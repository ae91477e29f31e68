"""``extract_trajectory``: recording + hand boxes → the 31-point trajectory (Section IV.B)."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from predictor.camera.intrinsics import DEFAULT_DEPTH_RANGE, DEFAULT_DEPTH_WINDOW, Intrinsics
from predictor.camera.pose import as_pose_matrix
from predictor.errors import ExtractionError, IntrinsicsMismatchError, NoValidCentresError
from predictor.extraction.steps import (
    box_centres,
    centre_depths,
    deproject_centres,
    moving_average,
    remove_blind_area,
    remove_depth_jumps,
    resample,
    subtract_first,
    to_interaction_frame,
    to_robot_frame,
)
from predictor.recordings.frames import Recording
from predictor.recordings.hand_boxes import HandBoxes

__all__ = [
    "Extraction",
    "ExtractionDiagnostics",
    "ExtractionOptions",
    "extract_trajectory",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ExtractionOptions:
    """Every parameter of Section IV.B, defaulting to the paper's value (or ours, marked).

    Attributes:
        depth_window: side [px] of the median window of the depth at a centre (ours: 5).
        depth_scale: metres per raw depth unit; ``None`` = the recording's.
        depth_range: ``(min, max)`` [m] of valid depth; outside is the blind area (ours:
            0.1–10 m, RealSense D4xx-like).
        max_depth_change: the paper's 10 % (0.10) depth change from the previous kept centre;
            ``None`` disables the step.
        anchor: how the first reference depth is chosen (``"median"``, ours, or ``"first"``,
            see :func:`~predictor.extraction.steps.remove_depth_jumps`).
        filter_width: the paper's moving-average width, 5; 1 disables the filter.
        filter_edges: the filter's end handling (``"truncate"``, ``"shrink"``, ``"valid"``).
        points: the paper's 31 points.
        min_score: hand boxes scoring below are ignored (ours: 0, keep all).
    """

    depth_window: int = DEFAULT_DEPTH_WINDOW
    depth_scale: float | None = None
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE
    max_depth_change: float | None = 0.10
    anchor: str = "median"
    filter_width: int = 5
    filter_edges: str = "truncate"
    points: int = 31
    min_score: float = 0.0

    @classmethod
    def unfiltered(cls, **kwargs: Any) -> ExtractionOptions:
        """The pipeline without its noise filters: no depth-jump removal, no moving average,
        single-pixel depth (the blind-area removal stays: there is no point without a depth)."""
        base = {"max_depth_change": None, "filter_width": 1, "depth_window": 1}
        base.update(kwargs)
        return cls(**base)


@dataclass(frozen=True, eq=False)
class ExtractionDiagnostics:
    """What each step did.

    Attributes:
        frames: frames in the recording (T).
        removed: step → frame indices it removed, in step order: ``"no_box"`` (no hand box
            at or above ``min_score``), ``"blind_area"`` (no valid depth at the centre),
            ``"depth_jump"`` (depth changed by more than ``max_depth_change``).
        kept_frames: ``(K,)`` the frames that survive, in order.
        centres: ``(T, 2)`` box centres [px] (NaN: no box).
        depths: ``(T,)`` robust depth [m] at each centre (NaN: none valid).
        filtered: ``(K', 3)`` ``(u, v, depth)`` after the moving average (``K' = K`` except
            with ``filter_edges="valid"``).
        path_base: ``(K', 3)`` [m] the filtered centres deprojected, in the base frame.
        times: ``(K',)`` the times [s or frames] of ``filtered``.
    """

    frames: int
    removed: Mapping[str, tuple[int, ...]]
    kept_frames: np.ndarray
    centres: np.ndarray
    depths: np.ndarray
    filtered: np.ndarray
    path_base: np.ndarray
    times: np.ndarray

    def counts(self) -> dict[str, int]:
        """Frames removed per step, and those kept."""
        out = {k: len(v) for k, v in self.removed.items()}
        out["kept"] = len(self.kept_frames)
        return out

    def to_json(self) -> dict[str, Any]:
        """Counts and frame lists (JSON-ready)."""
        return {
            "frames": self.frames,
            "counts": self.counts(),
            "removed": {k: list(v) for k, v in self.removed.items()},
            "kept_frames": self.kept_frames.tolist(),
        }


@dataclass(frozen=True, eq=False)
class Extraction:
    """An extracted demonstration trajectory.

    Attributes:
        trajectory: ``(31, 3)`` [m] in the interaction frame (x horizontal from the base towards
            the start point, z up, y = z × x), ``trajectory[0] = 0``.
        start: ``(3,)`` [m] the first point in the robot base frame.
        bearing: [rad] of the start point from the base, ``atan2(y, x)``.
        points_base: ``(31, 3)`` [m] the resampled points in the base frame (absolute).
        diagnostics: :class:`ExtractionDiagnostics`.
        options: the options used.
    """

    trajectory: np.ndarray
    start: np.ndarray
    bearing: float
    points_base: np.ndarray
    diagnostics: ExtractionDiagnostics
    options: ExtractionOptions = field(default_factory=ExtractionOptions)


def _readonly(a: np.ndarray) -> np.ndarray:
    out = np.array(a)
    out.setflags(write=False)
    return out


def _checked_inputs(
    recording: Recording,
    hand_boxes: HandBoxes | Any,
    intrinsics: Intrinsics | None,
    camera_pose: Any | None,
    opts: ExtractionOptions,
) -> tuple[Intrinsics, np.ndarray, np.ndarray, float]:
    """The camera, its 4×4 pose in the base frame, ``(T, 4)`` boxes [px] (NaN rows: none) and
    the depth scale [m per unit], each the given one or the recording's, checked."""
    cam = intrinsics if intrinsics is not None else recording.intrinsics
    t_frames = recording.n_frames
    h, w = recording.depth.shape[1:]
    if cam.shape != (h, w):
        raise IntrinsicsMismatchError(
            f"the intrinsics are for {cam.width}×{cam.height} px but the frames of "
            f"{recording.source} are {w}×{h}; give the depth stream's intrinsics"
        )
    pose = camera_pose if camera_pose is not None else recording.camera_pose
    if pose is None:
        raise ExtractionError(
            f"no camera pose for {recording.source}: give the camera's pose in the robot base "
            "frame (camera_pose.json in the recording folder, --camera-pose FILE, or a scene)"
        )
    pose = as_pose_matrix(pose)
    if isinstance(hand_boxes, HandBoxes):
        boxes = hand_boxes.best_per_frame(t_frames, opts.min_score)
    else:
        boxes = np.asarray(hand_boxes, dtype=float)
        if boxes.shape != (t_frames, 4):
            raise ExtractionError(
                f"hand_boxes as an array must be ({t_frames}, 4), one box (or NaN row) per frame; "
                f"got {boxes.shape}"
            )
    scale = opts.depth_scale if opts.depth_scale is not None else recording.depth_scale
    return cam, pose, boxes, scale


def _kept_centres(
    recording: Recording, boxes: np.ndarray, scale: float, opts: ExtractionOptions
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, tuple[int, ...]]]:
    """Steps 1–4: the ``(T, 2)`` box centres [px], their ``(T,)`` depths [m], the frames kept,
    and the frames each step removed."""
    t_frames = recording.n_frames
    # 1. box centres
    centres = box_centres(boxes)
    has_box = np.isfinite(centres).all(axis=1)
    no_box = np.flatnonzero(~has_box)
    if not has_box.any():
        raise NoValidCentresError(
            f"no hand box in any of the {t_frames} frames of {recording.source} (at score >= "
            f"{opts.min_score}); check the boxes file"
        )
    # 2. depth at each centre
    depths = centre_depths(
        recording.depth,
        centres,
        window=opts.depth_window,
        depth_scale=scale,
        depth_range=opts.depth_range,
    )
    # 3. blind area
    keep = remove_blind_area(depths, has_box, opts.depth_range)
    blind = np.flatnonzero(has_box & ~keep)
    if not keep.any():
        raise NoValidCentresError(
            f"no valid depth at any of the {int(has_box.sum())} hand-box centres of "
            f"{recording.source} (window {opts.depth_window} px, range {opts.depth_range[0]}–"
            f"{opts.depth_range[1]} m, depth scale {scale} m/unit): the hand is in the camera's "
            "blind area throughout, or the depth scale or the boxes are wrong"
        )
    # 4. depth jumps
    before = keep
    if opts.max_depth_change is not None:
        keep = remove_depth_jumps(depths, keep, opts.max_depth_change, anchor=opts.anchor)
    jumps = np.flatnonzero(before & ~keep)
    kept = np.flatnonzero(keep)
    removed = {
        "no_box": tuple(int(i) for i in no_box),
        "blind_area": tuple(int(i) for i in blind),
        "depth_jump": tuple(int(i) for i in jumps),
    }
    return centres, depths, kept, removed


def extract_trajectory(
    recording: Recording,
    hand_boxes: HandBoxes | Any,
    intrinsics: Intrinsics | None = None,
    camera_pose: Any | None = None,
    options: ExtractionOptions | None = None,
) -> Extraction:
    """The motion trajectory of a demonstration (Section IV.B), step by step.

    Args:
        recording: the depth (and colour) frames, :func:`predictor.recordings.load_recording`.
        hand_boxes: :class:`~predictor.recordings.HandBoxes`, or ``(T, 4)`` boxes per frame
            (NaN rows: no box), ``(x1, y1, x2, y2)`` [px, edge coordinates].
        intrinsics: the depth camera's; ``None`` = the recording's.
        camera_pose: the camera frame in the robot base frame (``pinocchio.SE3`` or 4×4);
            ``None`` = the recording's.
        options: :class:`ExtractionOptions` (the paper's values by default).

    Raises:
        IntrinsicsMismatchError: the intrinsics are for another frame size.
        HandBoxesError: boxes for frames the recording does not have.
        NoValidCentresError: no valid depth at any centre, or fewer kept centres than the
            moving-average filter needs.
        ExtractionError: no camera pose, or another inconsistent input.
    """
    opts = options if options is not None else ExtractionOptions()
    cam, pose, boxes, scale = _checked_inputs(recording, hand_boxes, intrinsics, camera_pose, opts)
    centres, depths, kept, removed = _kept_centres(recording, boxes, scale, opts)
    # 5. moving average over (u, v, depth)
    raw = np.column_stack([centres[kept], depths[kept]])
    filtered = moving_average(raw, opts.filter_width, edges=opts.filter_edges)
    times = recording.times[kept]
    if opts.filter_edges == "valid" and opts.filter_width > 1:
        half = opts.filter_width // 2
        times = times[half : len(times) - half]
    # 6–7. deprojection, robot frame
    path_cam = deproject_centres(cam, filtered[:, :2], filtered[:, 2])
    path_base = to_robot_frame(path_cam, pose)
    # 8. resampling
    if len(path_base) < 2:
        raise NoValidCentresError(
            f"only {len(path_base)} centre(s) of {recording.source} survive the noise removal; "
            "a trajectory needs at least 2"
        )
    points = resample(path_base, times, opts.points)
    # 9. relative to the first point, in the interaction frame
    start = points[0].copy()
    trajectory = to_interaction_frame(subtract_first(points), start)
    trajectory[0] = 0.0
    diag = ExtractionDiagnostics(
        frames=recording.n_frames,
        removed=MappingProxyType(removed),
        kept_frames=_readonly(kept),
        centres=_readonly(centres),
        depths=_readonly(depths),
        filtered=_readonly(filtered),
        path_base=_readonly(path_base),
        times=_readonly(times),
    )
    logger.info(
        "extracted %s: %s",
        recording.source,
        ", ".join(f"{k} {v}" for k, v in diag.counts().items()),
    )
    return Extraction(
        trajectory=_readonly(trajectory),
        start=_readonly(start),
        bearing=math.atan2(start[1], start[0]),
        points_base=_readonly(points),
        diagnostics=diag,
        options=opts,
    )
