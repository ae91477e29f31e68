"""The collision engine: the arm's coal geometry, self pairs and the two-stage check.

:mod:`~retarget.collision.pairs` the arm's self pairs; :mod:`~retarget.collision.exact` the
one-stage mesh check; :mod:`~retarget.collision.hulls` convex hulls and shape points;
:mod:`~retarget.collision.screen_model` the screen's geometry; :mod:`~retarget.collision.screen`
the two-stage check :class:`HullScreen`; :mod:`~retarget.collision.self_collision` the arm's
:class:`SelfCollisionChecker`.
"""

from __future__ import annotations

from retarget.collision.exact import broad_phase, exact_check
from retarget.collision.hulls import convex_hull, shape_points
from retarget.collision.pairs import non_adjacent_pairs
from retarget.collision.screen import HullScreen, make_screen, screen_pays
from retarget.collision.screen_model import HULL_MARGIN, build_screen_model, mesh_only_pairs
from retarget.collision.self_collision import SelfCollisionChecker

__all__ = [
    "HULL_MARGIN",
    "HullScreen",
    "SelfCollisionChecker",
    "broad_phase",
    "build_screen_model",
    "convex_hull",
    "exact_check",
    "make_screen",
    "mesh_only_pairs",
    "non_adjacent_pairs",
    "screen_pays",
    "shape_points",
]
