"""Execute a plan in physics (MuJoCo, the ``sim`` extra): the plan's URDF arm and the plan's
fixture in one model, a 1 kHz joint controller, a grasp by the fingers or an idealised
attachment, and the task judged from what the object did.

    from irmt.sim import simulate, SimOptions
    result = simulate(plan_json)              # plan_json: a plan.json dict
    print(result.task_completed, result.failure_reason, result.summary["real_time_factor"])

``import irmt.sim`` does not import MuJoCo; :func:`simulate` does, and raises
:class:`SimUnavailableError` (install ``.[sim]``) when it is missing. docs/sim.md has the
decisions (controller, timestep, contacts, grasp) and the task rules.
"""

from __future__ import annotations

from irmt.sim.errors import MeshCompileError, SimError, SimInputError, SimUnavailableError
from irmt.sim.execute import load_fixture, simulate
from irmt.sim.model import SimModel, SimOptions, build_model
from irmt.sim.phases import PHASES, plan_phases
from irmt.sim.result import SIM_SCHEMA, SimResult, save_sim
from irmt.sim.tasks import RULES, TaskOutcome, measure_task

__all__ = [
    "PHASES",
    "RULES",
    "SIM_SCHEMA",
    "MeshCompileError",
    "SimError",
    "SimInputError",
    "SimModel",
    "SimOptions",
    "SimResult",
    "SimUnavailableError",
    "TaskOutcome",
    "build_model",
    "load_fixture",
    "measure_task",
    "plan_phases",
    "save_sim",
    "simulate",
]
