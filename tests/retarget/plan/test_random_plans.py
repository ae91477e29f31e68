"""Property test: random Table I command × distance 0.2–1.2 m × height −0.2–0.6 m ×
bearing −90–90° × point count × built-in arm. Every successful plan passes the independent check
of ``tests/plan_check.py`` (fresh Pinocchio FK from the URDF named in plan.json, every waypoint
met in order, position / velocity / acceleration limits at every sample and at 1 kHz, qd
consistent with q, the tool within the path tolerance of the waypoints' polyline at 1 kHz, the
default joint margin); nothing raises outside the irmt error tree.

Hypothesis runs derandomized (the same cases every run): ``IRMT_PROPERTY_EXAMPLES`` examples
(default 320, 40 per arm); ``benchmarks/property_plans.py`` runs 10,000 and prints a table.
"""

from __future__ import annotations

import json
import math
import os
from functools import lru_cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from limits_check import limit_violation
from plan_check import check_plan

from predictor.errors import PredictionError
from predictor.templates import template_prediction
from predictor.vocabulary import table_i_vocabulary
from retarget.errors import PlanningError
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from robots import RobotError, builtin_arms, load_robot

EXAMPLES = int(os.environ.get("IRMT_PROPERTY_EXAMPLES", "320"))
COMMANDS = tuple(f"{m.name} {o}" for m in table_i_vocabulary().motions for o in m.objects)
ARMS = tuple(builtin_arms())
IRMT_ERRORS = (PlanningError, PredictionError, RobotError)


@lru_cache(maxsize=32)
def _robot(name: str, geometry: str):
    return load_robot(name, geometry=geometry)


@lru_cache(maxsize=128)
def _prediction(command: str):
    return template_prediction(command)


CASES = st.fixed_dictionaries(
    {
        "arm": st.sampled_from(ARMS),
        "geometry": st.sampled_from(("none", "none", "collision")),
        "command": st.sampled_from(COMMANDS),
        "distance": st.floats(0.2, 1.2),
        "height": st.floats(-0.2, 0.6),
        "bearing_deg": st.floats(-90.0, 90.0),
        "points": st.sampled_from((32, 16, 8, 4)),
    }
)


def plan_case(case: dict) -> tuple[str, list[str]]:
    """("success" | "not reached" | "refused: <Error>", problems) of one case. Raises anything
    outside the irmt error tree."""
    robot = _robot(case["arm"], case["geometry"])
    where = Placement(case["distance"], case["height"], math.radians(case["bearing_deg"]))
    try:
        plan = plan_interaction(
            robot, _prediction(case["command"]), where, PlanOptions(points=case["points"])
        )
    except IRMT_ERRORS as exc:
        return f"refused: {type(exc).__name__}", []
    if not plan.success:
        return "not reached", []
    data = json.loads(json.dumps(plan.to_json(), allow_nan=False))  # exactly plan.json
    problems = check_plan(data)
    excess = limit_violation(plan, rate_hz=1000.0)
    if excess > 1e-6:
        problems.append(f"a limit is exceeded by {excess:.3g} (relative) when resampled at 1 kHz")
    return "success", problems


def test_command_list_is_table_i():
    assert len({c.split()[-1] for c in COMMANDS}) >= 20 and len(COMMANDS) >= 60
    assert "pull open drawer" in COMMANDS and "shake bottle" in COMMANDS


def test_the_check_catches_a_broken_plan():
    """The checker is not vacuous: a good plan passes, each kind of corruption is caught."""
    robot = _robot("panda", "none")
    plan = plan_interaction(robot, _prediction("pull open drawer"), Placement(0.6))
    assert plan.success
    good = plan.to_json()
    assert check_plan(good) == []

    def broken(edit):
        data = json.loads(json.dumps(good))
        edit(data["trajectory"], data)
        return check_plan(data)

    def over_limit(tr, d):
        tr["q"][10][3] = d["limits"]["q_max"][3] + 1e-7

    def fast(tr, d):
        tr["qd"][20][0] = 1.01 * d["limits"]["v_max"][0]

    def jerky(tr, d):
        tr["qdd"][5][1] = 2.0 * d["limits"]["a_max"][1]

    def shifted(tr, d):
        d["waypoints"][12]["position"][2] += 0.01

    def reordered(tr, d):
        w = d["waypoints"]
        w[3], w[25] = w[25], w[3]

    def qd_lies(tr, d):
        for row in tr["qd"][30:40]:
            row[2] *= 0.5

    def bent(tr, d):  # the base joint turned 0.05 rad for 60 ms: the tool ~3 cm aside
        for row in tr["q"][40:46]:
            row[0] += 0.05

    def near_limit(tr, d):  # inside the limits, inside the 3 % margin
        lo, hi = d["limits"]["q_min"][3], d["limits"]["q_max"][3]
        tr["q"][10][3] = hi - 0.01 * (hi - lo)

    assert any("position limit" in p for p in broken(over_limit))
    assert any("velocity limit" in p for p in broken(fast))
    assert any("acceleration limit" in p for p in broken(jerky))
    assert any("waypoint 12 not met" in p for p in broken(shifted))
    assert any("not met in order" in p for p in broken(reordered))
    assert any("qd inconsistent" in p for p in broken(qd_lies))
    assert any("off the waypoints' polyline" in p for p in broken(bent))
    assert any("panda_joint4 1.0" in p and "margin 3 %" in p for p in broken(near_limit))


@pytest.mark.slow
@settings(
    max_examples=EXAMPLES,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(case=CASES)
def test_every_successful_plan_passes_the_independent_check(case):
    outcome, problems = plan_case(case)
    assert problems == [], (case, outcome, problems)
