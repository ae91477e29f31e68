"""The plan reader refuses a plan.json whose claims contradict each other (a success that names
a contact, a failure, a partial fraction or no trajectory) or whose phases the trajectory does
not hold (unknown names, samples past its end or out of order); real plans still read."""

from __future__ import annotations

import copy

import pytest

from predictor.templates import template_prediction
from retarget.plan.phases import PHASE_NAMES
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from retarget.planfile.reader import PlanFile, PlanFileError
from robots import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def plain(panda) -> dict:
    """A successful plan without phases (no start posture)."""
    plan = plan_interaction(
        panda, template_prediction("pull open drawer"), Placement(0.6), PlanOptions(points=8)
    )
    assert plan.success
    return plan.to_json()


@pytest.fixture(scope="module")
def phased(panda) -> dict:
    """A successful phased plan (from home: transit ... retreat)."""
    plan = plan_interaction(
        panda,
        template_prediction("pull open drawer"),
        Placement(0.6),
        PlanOptions(points=8),
        start_q="home",
    )
    assert plan.success and plan.phases
    return plan.to_json()


@pytest.fixture(scope="module")
def failed(panda) -> dict:
    """A plan that failed: the object beyond the arm's reach."""
    plan = plan_interaction(
        panda, template_prediction("pull open drawer"), Placement(1.5), PlanOptions(points=8)
    )
    assert not plan.success
    return plan.to_json()


def _refused(data: dict, *words: str) -> str:
    with pytest.raises(PlanFileError) as info:
        PlanFile.from_json(data, origin="some/plan.json")
    msg = str(info.value)
    assert msg.startswith("some/plan.json: "), msg
    for w in words:
        assert w in msg, msg
    return msg


def test_real_plans_read(plain, phased, failed):
    for data in (plain, phased, failed):
        assert PlanFile.from_json(data, origin="p").data is data
    assert failed["success"] is False and failed["failure"]["reason"] == "out_of_reach"


def test_a_success_whose_collision_check_names_a_contact_is_refused(plain):
    d = copy.deepcopy(plain)
    d["collision_check"]["collision"] = {
        "waypoint": 5,
        "phase": "interaction",
        "bodies": ["panda_link6_0", "ball"],
        "pairs": [["panda_link6_0", "ball"]],
    }
    _refused(d, "collision_check.collision", "panda_link6_0 / ball", "success", "irmt plan")


def test_a_success_with_a_failure_is_refused(plain):
    d = copy.deepcopy(plain)
    d["failure"] = {"waypoint": 3, "reason": "joint_limit", "detail": ""}
    _refused(d, "failure", "joint_limit", "success", "irmt plan")


def test_a_success_with_a_partial_fraction_is_refused(plain):
    d = copy.deepcopy(plain)
    d["fraction"] = 0.5
    _refused(d, "fraction", "0.5", "success", "irmt plan")


def test_a_success_without_a_trajectory_is_refused(plain):
    d = copy.deepcopy(plain)
    d["trajectory"] = None
    _refused(d, "trajectory", "success", "irmt plan")


def test_a_success_whose_transit_failed_is_refused(phased):
    d = copy.deepcopy(phased)
    d["transit"]["success"] = False
    _refused(d, "transit.success", "irmt plan")


def test_a_success_flag_that_is_not_a_boolean_is_refused(plain):
    d = copy.deepcopy(plain)
    d["success"] = "yes"
    _refused(d, "success", "true or false")


def test_an_unknown_phase_name_is_refused(phased):
    d = copy.deepcopy(phased)
    d["phases"][2]["name"] = "grab"
    msg = _refused(d, "phases[2].name", "'grab'")
    for name in PHASE_NAMES:
        assert name in msg


def test_a_phase_past_the_trajectory_is_refused(phased):
    n = len(phased["trajectory"]["t"])
    d = copy.deepcopy(phased)
    d["phases"][-1]["end_index"] = 10**9
    _refused(d, "phases[", "end_index", f"{n} samples")
    d = copy.deepcopy(phased)
    d["phases"][-1]["t_end"] = 1e9
    _refused(d, "phases[", "t_end", "trajectory")


def test_phases_out_of_order_are_refused(phased):
    d = copy.deepcopy(phased)
    d["phases"][0], d["phases"][1] = d["phases"][1], d["phases"][0]
    _refused(d, "phases[1]", "order")
    d = copy.deepcopy(phased)
    p = d["phases"][1]
    p["start_index"], p["end_index"] = p["end_index"], p["start_index"]
    _refused(d, "phases[1]", "start_index")


def test_a_malformed_phase_entry_is_refused(phased):
    d = copy.deepcopy(phased)
    d["phases"][0]["t_start"] = "soon"
    _refused(d, "phases[0].t_start")
    d = copy.deepcopy(phased)
    d["phases"] = {"transit": 0}
    _refused(d, "phases", "list")


def test_a_caller_may_allow_more_phase_names(phased):
    """A physics replay shows the simulator's phases, its settle before the plan's first."""
    d = copy.deepcopy(phased)
    d["phases"][0]["name"] = "settle"
    _refused(d, "phases[0].name", "'settle'")
    names = ("settle", *PHASE_NAMES)
    assert PlanFile.from_json(d, origin="replay", phase_names=names).data is d
