"""``SimOptions`` checks every field in its constructor (the phases' times, the perturbation,
the flags), naming the field and what it takes: none is checked only when it is used."""

from __future__ import annotations

import math

import pytest

from irmt.sim.errors import SimInputError
from irmt.sim.options import SimOptions


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(armature=-0.1), "armature"),
        (dict(damping=math.nan), "damping"),
        (dict(impratio=0.0), "impratio"),
        (dict(finger_friction=-1.0), "finger_friction"),
        (dict(grasp_dwell=-0.1), "grasp_dwell"),
        (dict(release_dwell=math.inf), "release_dwell"),
        (dict(ease=-0.3), "ease"),
        (dict(retreat_distance=-0.06), "retreat_distance"),
        (dict(retreat_time=0.0), "retreat_time"),
        (dict(settle=-1.0), "settle"),
        (dict(object_yaw=math.nan), "object_yaw"),
        (dict(object_offset=(0.0, math.nan, 0.0)), "object_offset"),
        (dict(max_speed=0.0), "max_speed"),
        (dict(energy="yes"), "energy"),
        (dict(timestep="0.001"), "timestep"),
        (dict(grip_force="70"), "grip_force"),
    ],
)
def test_every_field_is_checked(kwargs, field):
    with pytest.raises(SimInputError, match=f"SimOptions.{field}="):
        SimOptions(**kwargs)


def test_the_defaults_and_a_trial_perturbation_pass():
    SimOptions()
    SimOptions(object_offset=(0.0099, -0.0012, 0.0), object_yaw=0.0487, friction_scale=1.02)
