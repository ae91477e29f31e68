"""The plan's notes on the predicted motion itself (``retarget.plan.result.motion_notes``): one
that moves nothing, and one whose trajectory runs against its motion's direction."""

from __future__ import annotations

import numpy as np

from predictor.prediction import Prediction
from predictor.templates import template_prediction
from retarget.plan.result import motion_notes

PULL = template_prediction("pull open drawer")


def test_a_template_gets_no_note():
    assert motion_notes(PULL) == ()
    assert motion_notes(template_prediction("lift open box")) == ()


def test_a_reversed_pull_is_noted_with_its_numbers():
    away = Prediction(trajectory=PULL.trajectory * np.array([-1.0, 1.0, 1.0]), command=PULL.command)
    (note,) = motion_notes(away)
    for part in ("pull open", "along x", "measured +0.250 m", "expected -0.250 m"):
        assert part in note, note


def test_a_reversed_press_is_noted_along_z():
    press = template_prediction("press close box")
    up = Prediction(trajectory=-press.trajectory, command=press.command)
    (note,) = motion_notes(up)
    assert "press close" in note and "along z" in note and "measured +0.100 m" in note, note


def test_a_still_motion_is_noted_once():
    still = Prediction(trajectory=PULL.trajectory * 0.0, command=PULL.command)
    (note,) = motion_notes(still)
    assert "moves nothing" in note
