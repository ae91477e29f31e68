"""retarget: from a predicted interaction to an executable trajectory on one robot.

The main entry point is :func:`plan_interaction` (a :class:`Plan` from a robot, a prediction
and a scene). Names are loaded on first use so that ``import retarget`` stays light; importing
it never imports torch.
"""

from __future__ import annotations

import importlib
from typing import Any

from retarget.errors import PlanningError

_EXPORTS = {
    "Intrinsics": "predictor.camera.intrinsics",
    "Scene": "retarget.place.scene",
    "locate_start": "retarget.place.start",
    "start_point": "retarget.place.start",
    "GraspPreset": "retarget.path.grasp",
    "grasp_presets": "retarget.path.grasp",
    "CartesianPath": "retarget.path.waypoints",
    "build_waypoints": "retarget.path.waypoints",
    "IkOptions": "retarget.ik",
    "JointPath": "retarget.ik",
    "solve_path": "retarget.ik",
    "TimingOptions": "retarget.timing.options",
    "Trajectory": "retarget.timing.trajectory",
    "time_parameterize": "retarget.timing.toppra",
    "Placement": "retarget.place.start",
    "Plan": "retarget.plan.result",
    "PlanOptions": "retarget.plan.options",
    "plan_interaction": "retarget.plan.pipeline",
    "load_plan": "retarget.planfile.writer",
    "save_plan": "retarget.planfile.writer",
}

__all__ = ["PlanningError", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'retarget' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
