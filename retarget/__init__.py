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
    "Intrinsics": "predictor.camera",
    "Scene": "retarget.scene",
    "locate_start": "retarget.scene",
    "start_point": "retarget.scene",
    "GraspPreset": "retarget.grasp",
    "grasp_presets": "retarget.grasp",
    "CartesianPath": "retarget.waypoints",
    "build_waypoints": "retarget.waypoints",
    "IkOptions": "retarget.ik",
    "JointPath": "retarget.ik",
    "solve_path": "retarget.ik",
    "TimingOptions": "retarget.timing",
    "Trajectory": "retarget.timing",
    "time_parameterize": "retarget.timing",
    "Placement": "retarget.plan",
    "Plan": "retarget.plan",
    "PlanOptions": "retarget.plan",
    "plan_interaction": "retarget.plan",
    "load_plan": "retarget.export",
    "save_plan": "retarget.export",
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
