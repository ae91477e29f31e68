"""Importers of public data set layouts into the project's ``irmt.dataset/1`` format.

- :mod:`predictor.datasets.hotspots` — the EPIC-KITCHENS layout of the interaction-hotspots code
  (Nagarajan et al., the paper's [4]), which the paper's Epic-kitchens-tra extends, with the
  trajectory attachment by motion.
- :mod:`predictor.datasets.demonstrations` — demonstrated trajectories (31 × 3) by motion, from
  an ``irmt extract`` data set, a JSON or a CSV file.

torch-free.
"""

from __future__ import annotations

from predictor.datasets.demonstrations import Demonstrations, load_demonstrations
from predictor.datasets.hotspots import (
    ANNOTATIONS_FILE,
    AnnotationFormatError,
    HotspotsAnnotations,
    ImportReport,
    MissingFramesError,
    hotspots_heatmap,
    import_hotspots,
    opencv_gaussian_kernel,
    read_annotations,
)

__all__ = [
    "ANNOTATIONS_FILE",
    "AnnotationFormatError",
    "Demonstrations",
    "HotspotsAnnotations",
    "ImportReport",
    "MissingFramesError",
    "hotspots_heatmap",
    "import_hotspots",
    "load_demonstrations",
    "opencv_gaussian_kernel",
    "read_annotations",
]
