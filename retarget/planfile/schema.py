"""The plan file's vocabulary: its schema name and the phase names a phased plan carries.

Constants only, so that the planner (which writes plan.json) and the reader (which checks it)
share them without importing each other.
"""

from __future__ import annotations

__all__ = ["PHASE_NAMES", "PLAN_SCHEMA"]

#: The ``schema`` field of every plan.json (docs/plan-format.md).
PLAN_SCHEMA = "irmt.plan/1"
#: The phases of a phased plan, in the order they run.
PHASE_NAMES = ("transit", "approach", "grasp", "interaction", "release", "retreat")
