"""The plan: options and their validation, the pipeline, the phased result."""

from __future__ import annotations

from retarget.place.start import Placement
from retarget.plan.options import PlanOptions
from retarget.plan.phases import PhaseOptions
from retarget.plan.pipeline import plan_interaction
from retarget.plan.result import PLAN_SCHEMA, Plan

__all__ = ["PLAN_SCHEMA", "PhaseOptions", "Placement", "Plan", "PlanOptions", "plan_interaction"]
