"""Demonstration trajectory extraction (Section IV.B): RGB-D recording + hand boxes → 31×3.

``extract_trajectory(recording, hand_boxes, intrinsics, camera_pose, options)`` chains the steps
of :mod:`predictor.extraction.steps` (one function each) and reports what each removed;
:mod:`predictor.extraction.library` turns several extracted trajectories into a motion
template; :mod:`predictor.extraction.synthetic` renders recordings with a known trajectory.
torch-free; matplotlib is imported only by :func:`plot_extraction`.
"""

from __future__ import annotations

from predictor.extraction.library import MeanTrajectory, align_yaw, mean_trajectory
from predictor.extraction.pipeline import (
    Extraction,
    ExtractionDiagnostics,
    ExtractionOptions,
    extract_trajectory,
)
from predictor.extraction.plot import plot_extraction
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

__all__ = [
    "Extraction",
    "ExtractionDiagnostics",
    "ExtractionOptions",
    "MeanTrajectory",
    "align_yaw",
    "box_centres",
    "centre_depths",
    "deproject_centres",
    "extract_trajectory",
    "mean_trajectory",
    "moving_average",
    "plot_extraction",
    "remove_blind_area",
    "remove_depth_jumps",
    "resample",
    "subtract_first",
    "to_interaction_frame",
    "to_robot_frame",
]
