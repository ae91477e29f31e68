"""The camera: its model (pinhole with lens distortion, :mod:`.intrinsics`), the distortion
models and their inversion (:mod:`.distortion`), robust depth reading (:mod:`.depth`) and its
pose in the robot base frame (:mod:`.pose`). Torch-free."""

from predictor.camera.depth import (
    DEFAULT_DEPTH_RANGE,
    DEFAULT_DEPTH_WINDOW,
    depth_in_window,
    depth_to_metres,
    robust_depth,
)
from predictor.camera.distortion import (
    DISTORTION_LENGTHS,
    DISTORTION_MODELS,
    UNDISTORT_TOLERANCE_PX,
)
from predictor.camera.intrinsics import Intrinsics
from predictor.camera.pose import as_pose_matrix

__all__ = [
    "DEFAULT_DEPTH_RANGE",
    "DEFAULT_DEPTH_WINDOW",
    "DISTORTION_LENGTHS",
    "DISTORTION_MODELS",
    "UNDISTORT_TOLERANCE_PX",
    "Intrinsics",
    "as_pose_matrix",
    "depth_in_window",
    "depth_to_metres",
    "robust_depth",
]
