"""Option dataclasses check every field in their constructor, whatever else is given (never
only when another field or a scene makes it matter), raising the package's error that names the
field and the allowed values."""

from __future__ import annotations

import pytest

from retarget import PlanOptions
from retarget.errors import PlanningError
from retarget.ik import IkOptions
from retarget.plan.phases import PhaseOptions
from retarget.world.transit import TransitOptions


def _raises(call, *needles: str) -> None:
    with pytest.raises(PlanningError) as info:
        call()
    for needle in needles:
        assert needle in str(info.value), str(info.value)


def test_region_method_is_checked_without_a_scene():
    _raises(lambda: PlanOptions(region_method="bogus"), "region_method", "'box'", "'peak'")


@pytest.mark.parametrize("threshold", [0.0, -0.1, 1.5])
def test_region_threshold_is_checked_without_a_scene(threshold):
    _raises(lambda: PlanOptions(region_threshold=threshold), "region_threshold", "(0, 1]")


def test_region_threshold_with_the_peak_method_is_still_checked():
    _raises(lambda: PlanOptions(region_method="peak", region_threshold=2.0), "region_threshold")


def test_valid_region_options_pass():
    assert PlanOptions(region_method="peak", region_threshold=1.0).region_method == "peak"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(seed=1.5), "seed"),
        (dict(seed=True), "seed"),
        (dict(simplify="no"), "simplify"),
        (dict(budget=True), "budget"),
    ],
)
def test_transit_options_fields_are_checked(kwargs, field):
    _raises(lambda: TransitOptions(**kwargs), f"TransitOptions.{field}")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(extrapolate="yes"), "extrapolate"),
        (dict(check_self_collision=1), "check_self_collision"),
        (dict(solver=3), "solver"),
        (dict(seed="0"), "seed"),
    ],
)
def test_ik_options_fields_are_checked(kwargs, field):
    _raises(lambda: IkOptions(**kwargs), field)


@pytest.mark.parametrize(
    ("kwargs", "field"), [(dict(dwell=True), "dwell"), (dict(retreat=False), "retreat")]
)
def test_phase_options_refuse_a_flag_for_a_number(kwargs, field):
    _raises(lambda: PhaseOptions(**kwargs), f"PhaseOptions.{field}")
