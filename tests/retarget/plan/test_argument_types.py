"""The planner's API given wrong types: the package's own error naming the argument (never a
foreign TypeError / AttributeError); a trajectory no arm could follow is refused at once, and a
still motion is noted."""

from __future__ import annotations

import time

import numpy as np
import pytest

from predictor.prediction import Prediction
from predictor.templates import template_prediction
from retarget import Placement, PlanOptions, load_plan, plan_interaction, save_plan
from retarget.errors import PlanningError
from retarget.plan.validate import TrajectoryBeyondReachError, chain_length
from robots import load_robot

PRED = template_prediction("pull open drawer")


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda", geometry="none")


def _raises(call, error, needle):
    with pytest.raises(error) as info:
        call()
    assert needle in str(info.value), str(info.value)
    return info.value


PLACEMENTS = {
    "distance None": (dict(distance=None), "Placement(distance=...)"),
    "distance text": (dict(distance="0.6"), "Placement(distance=...): expected a number [m]"),
    "height list": (dict(height=[0.1]), "Placement(height=...)"),
    "bearing bool": (dict(bearing=True), "Placement(bearing=...)"),
    "anchor number": (dict(anchor=1), "Placement(anchor=...)"),
    "distance inf": (dict(distance=float("inf")), "distance must be positive"),
    # 1e20 m reached the IK and ended in "daqp failed on an IK step" (overflow warnings)
    "distance 1e20": (dict(distance=1e20), "more than 1000 m from the base"),
    "height -1e20": (dict(height=-1e20), "height=-1e+20): more than 1000 m"),
}


@pytest.mark.parametrize("case", sorted(PLACEMENTS))
def test_placement_types(case):
    kwargs, needle = PLACEMENTS[case]
    _raises(lambda: Placement(**kwargs), PlanningError, needle)


def test_placement_accepts_numpy_numbers():
    p = Placement(distance=np.float64(0.7), height=np.int64(0), bearing=np.float32(0.5))
    np.testing.assert_allclose(p.point(), [0.7 * np.cos(0.5), 0.7 * np.sin(0.5), 0.0], atol=1e-7)


OPTIONS = {
    "points text": (dict(points="32"), "PlanOptions(points=...)"),
    "points float": (dict(points=32.0), "PlanOptions(points=...)"),
    "speed text": (dict(speed="fast"), "PlanOptions(speed=...)"),
    "speed None": (dict(speed=None), "PlanOptions(speed=...)"),
    "rate text": (dict(rate_hz="100"), "PlanOptions(rate_hz=...)"),
    "approach text": (dict(approach="yes"), "PlanOptions(approach=...)"),
    "ik dict": (dict(ik={"tol_position": 1e-3}), "PlanOptions(ik=...)"),
    "timing number": (dict(timing=5), "PlanOptions(timing=...)"),
    "region method None": (dict(region_method=None), "PlanOptions(region_method=...)"),
}


@pytest.mark.parametrize("case", sorted(OPTIONS))
def test_plan_options_types(case):
    kwargs, needle = OPTIONS[case]
    _raises(lambda: PlanOptions(**kwargs), PlanningError, needle)


def test_plan_interaction_argument_types(panda):
    _raises(lambda: plan_interaction("panda", PRED), PlanningError, "robots.load_robot")
    _raises(lambda: plan_interaction(panda, None), PlanningError, "plan_interaction(prediction")
    _raises(lambda: plan_interaction(panda, PRED.to_json()), PlanningError, "got dict")
    _raises(lambda: plan_interaction(panda, PRED, 0.6), PlanningError, "plan_interaction(scene")
    _raises(
        lambda: plan_interaction(panda, PRED, None, {"points": 4}),
        PlanningError,
        "plan_interaction(options",
    )


def test_trajectory_beyond_reach_is_refused_at_once(panda):
    far = Prediction(trajectory=PRED.trajectory * 50.0, command=PRED.command)  # tens of metres
    t0 = time.perf_counter()
    err = _raises(lambda: plan_interaction(panda, far), TrajectoryBeyondReachError, "spans")
    assert time.perf_counter() - t0 < 1.0  # was 43 s of IK before "out_of_reach"
    assert "panda" in str(err) and "units" in str(err)
    bound = 2 * chain_length(panda)
    assert 1.8 < bound < 2.4  # Panda: reach ~0.95 m from the shoulder, chain 1.09 m
    # a trajectory just inside the bound is planned (a result, not an error)
    span = float(np.linalg.norm(PRED.trajectory, axis=1).max())
    ok = Prediction(trajectory=PRED.trajectory * (0.9 * bound / span), command=PRED.command)
    assert plan_interaction(panda, ok, Placement(0.5)).fraction < 1.0


def test_save_and_load_plan_types(tmp_path, panda):
    plan = plan_interaction(panda, PRED, Placement(0.6), PlanOptions(points=4))
    _raises(lambda: save_plan(None, tmp_path), PlanningError, "save_plan(plan_json=...)")
    _raises(lambda: save_plan({"schema": "x"}, tmp_path), PlanningError, "'x'")
    _raises(lambda: save_plan(plan, None), PlanningError, "save_plan(out_dir=...)")
    _raises(lambda: save_plan(plan, 5), PlanningError, "save_plan(out_dir=...)")
    _, pc = save_plan(plan, tmp_path / "p")  # a Plan is accepted as well as its dict
    assert load_plan(tmp_path / "p")["points"] == 4 and pc.read_text().startswith("t,")
    _raises(lambda: load_plan(None), PlanningError, "load_plan(path=...)")
    _raises(lambda: load_plan(tmp_path / "none"), PlanningError, "does not exist")
    (tmp_path / "bad.json").write_bytes(b"\xff\xfe{")
    _raises(lambda: load_plan(tmp_path / "bad.json"), PlanningError, "not UTF-8")
    (tmp_path / "deep.json").write_text("[" * 5000 + "]" * 5000)
    _raises(lambda: load_plan(tmp_path / "deep.json"), PlanningError, "nested")


@pytest.mark.parametrize("scale", [0.0, 1e-12])
def test_a_still_motion_is_noted(panda, scale):
    """A prediction whose motion collapsed to (almost) nothing plans as a success that does
    nothing, and the plan says so (plan.json notes); a real motion has no such note."""
    still = Prediction(trajectory=PRED.trajectory * scale, command=PRED.command)
    plan = plan_interaction(panda, still, Placement(0.6))
    notes = [n for n in plan.notes if "moves nothing" in n]
    assert len(notes) == 1 and "mm of its start" in notes[0], plan.notes
    assert plan.to_json()["notes"] == list(plan.notes)
    moving = plan_interaction(panda, PRED, Placement(0.6))
    assert float(np.linalg.norm(PRED.trajectory, axis=1).max()) > 0.1
    assert not [n for n in moving.notes if "moves nothing" in n]
