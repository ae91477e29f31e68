"""Everything learned from demonstrations, and the contract a prediction fulfils.

This package's top level is torch-free: the Table I vocabulary and command parser
(:mod:`predictor.vocabulary`, :mod:`predictor.command`), the :class:`Prediction` contract
(:mod:`predictor.prediction`), the motion templates (:mod:`predictor.templates`) and the check
of a prediction's direction against them (:mod:`predictor.sanity`), the camera model
(:mod:`predictor.camera`), interaction regions (:mod:`predictor.region`), metrics, data sets
and demonstration extraction. The network lives in :mod:`predictor.net` and is imported
explicitly.
"""

from __future__ import annotations

from predictor.camera.intrinsics import Intrinsics, depth_to_metres, robust_depth
from predictor.command import Command
from predictor.errors import (
    AmbiguousCommandError,
    EmptyHeatmapError,
    InvalidPredictionError,
    MotionFileError,
    PredictionError,
    PredictionFileError,
    TemplateParameterError,
    UnknownWordError,
    VocabularyError,
)
from predictor.prediction import PREDICTION_SCHEMA, Prediction
from predictor.region import CropBox, crop_image, region_box, region_centre, square_crop
from predictor.sanity import (
    REVERSAL_THRESHOLD,
    ExpectedDirection,
    Reversal,
    direction_reversals,
    expected_directions,
    prediction_reversals,
)
from predictor.templates import (
    TEMPLATE_CHOICES,
    TEMPLATE_DEFAULTS,
    MotionTemplate,
    TemplateParams,
    motion_template,
    template_defaults,
    template_heatmap,
    template_prediction,
)
from predictor.vocabulary import (
    ACTIONS,
    DATA_OBJECTS,
    EXTRA_OBJECTS,
    MOTIONS,
    OBJECTS,
    TABLE_I,
    MotionSpec,
    Vocabulary,
    default_vocabulary,
    load_user_motions,
    motion_for,
    save_user_motion,
    table_i_vocabulary,
    user_motion_folder,
)

__all__ = [
    "ACTIONS",
    "DATA_OBJECTS",
    "EXTRA_OBJECTS",
    "MOTIONS",
    "OBJECTS",
    "PREDICTION_SCHEMA",
    "REVERSAL_THRESHOLD",
    "TABLE_I",
    "TEMPLATE_CHOICES",
    "TEMPLATE_DEFAULTS",
    "AmbiguousCommandError",
    "Command",
    "CropBox",
    "EmptyHeatmapError",
    "ExpectedDirection",
    "Intrinsics",
    "InvalidPredictionError",
    "MotionFileError",
    "MotionSpec",
    "MotionTemplate",
    "Prediction",
    "PredictionError",
    "PredictionFileError",
    "Reversal",
    "TemplateParameterError",
    "TemplateParams",
    "UnknownWordError",
    "Vocabulary",
    "VocabularyError",
    "crop_image",
    "default_vocabulary",
    "depth_to_metres",
    "direction_reversals",
    "expected_directions",
    "load_user_motions",
    "motion_for",
    "motion_template",
    "prediction_reversals",
    "region_box",
    "region_centre",
    "robust_depth",
    "save_user_motion",
    "square_crop",
    "table_i_vocabulary",
    "template_defaults",
    "template_heatmap",
    "template_prediction",
    "user_motion_folder",
]
