"""The direction check of a prediction's trajectory against its motion (``predictor.sanity``):
every template passes, a reversed one is flagged with its numbers, the threshold is where it
says."""

from __future__ import annotations

import numpy as np
import pytest

from predictor import MOTIONS, TABLE_I, Command, InvalidPredictionError, Prediction
from predictor.sanity import (
    REVERSAL_THRESHOLD,
    direction_reversals,
    expected_directions,
    prediction_reversals,
)
from predictor.templates import TEMPLATE_DEFAULTS, motion_template, template_prediction

# What the templates say, written out so that a change to a template's direction shows here.
CHECKED = {
    "pull open": {"x": -1},
    "revolute open": {"x": -1},  # y follows the hinge side, which a prediction does not carry
    "lift open": {"z": +1},
    "push close": {"x": +1},
    "revolute close": {"x": +1},
    "press close": {"z": -1},
    "take": {"x": -1, "z": +1},
    "put": {"x": +1, "z": -1},
    "throw": {"x": +1},
    "adjust": {"x": +1},
    "empty": {"z": +1},
    "pour": {"z": +1},
    "peel": {"x": +1},
    "scoop": {"x": -1, "z": +1},
    "move": {"y": -1},
    "remove": {"y": -1, "z": +1},
}
UNCHECKED = {
    "rotate open",
    "rotate close",
    "turn-off",
    "turn-on",
    "turn",
    "cut",
    "wash",
    "dry",
    "mix",
    "shake",
}


def _line(end) -> np.ndarray:
    """(31, 3) [m] from 0 straight to ``end``."""
    return np.outer(np.linspace(0.0, 1.0, 31), np.asarray(end, float))


def test_the_checked_axes_are_the_templates():
    assert set(CHECKED) | UNCHECKED == set(MOTIONS) and len(MOTIONS) == 26
    for motion in MOTIONS:
        got = {d.axis: d.sign for d in expected_directions(motion)}
        assert got == CHECKED.get(motion, {}), motion
        for d in expected_directions(motion):
            end = motion_template(motion).points[-1]
            assert d.template == pytest.approx(end["xyz".index(d.axis)], abs=1e-12)
            assert abs(d.template) > REVERSAL_THRESHOLD


@pytest.mark.parametrize("motion", MOTIONS)
@pytest.mark.parametrize(
    "params", [{}, {"hinge": "right"}, {"profile": "smooth"}], ids=["default", "right", "smooth"]
)
def test_every_template_passes(motion, params):
    given = {k: v for k, v in params.items() if k in TEMPLATE_DEFAULTS[motion]}
    assert direction_reversals(motion, motion_template(motion, **given).points) == ()
    spec = next(s for s in TABLE_I if s.name == motion)
    command = Command(action=spec.action, object=spec.objects[0], motion=motion)
    assert prediction_reversals(template_prediction(command, **given)) == ()


def test_a_reversed_pull_is_flagged_with_its_numbers():
    pull = template_prediction("pull open drawer")
    reversed_pull = pull.trajectory * np.array([-1.0, 1.0, 1.0])
    before = reversed_pull.copy()
    (found,) = direction_reversals("pull open", reversed_pull)
    np.testing.assert_array_equal(reversed_pull, before)  # the caller's array is kept
    assert (found.motion, found.axis) == ("pull open", "x")
    assert found.expected == pytest.approx(-0.25) and found.measured == pytest.approx(0.25)
    text = found.message()
    for part in ("pull open", "along x", "measured +0.250 m", "expected -0.250 m", "0.02 m"):
        assert part in text, text


def test_a_prediction_is_checked_by_its_command_motion():
    pull = template_prediction("pull open drawer")
    flipped = Prediction(trajectory=-pull.trajectory, command=pull.command)
    (found,) = prediction_reversals(flipped)
    assert (found.motion, found.axis) == ("pull open", "x")
    assert found.measured == pytest.approx(0.25)


def test_a_reversed_lift_is_flagged_along_z():
    lift = motion_template("lift open").points * np.array([1.0, 1.0, -1.0])
    (found,) = direction_reversals("lift open", lift)
    assert (found.axis, round(found.expected, 6), round(found.measured, 6)) == ("z", 0.1, -0.1)
    assert "lift open" in found.message() and "along z" in found.message()


def test_each_axis_of_a_two_axis_motion_is_checked_on_its_own():
    put = motion_template("put").points
    (found,) = direction_reversals("put", put * np.array([1.0, 1.0, -1.0]))  # rises 3 cm
    assert (found.axis, found.expected, found.measured) == ("z", pytest.approx(-0.03), 0.03)
    both = direction_reversals("put", -put)
    assert [f.axis for f in both] == ["x", "z"]


@pytest.mark.parametrize("motion, axis", [("pull open", 0), ("lift open", 2), ("move", 1)])
def test_the_threshold(motion, axis):
    sign = dict(CHECKED[motion])["xyz"[axis]]
    under = np.zeros(3)
    under[axis] = -sign * (REVERSAL_THRESHOLD - 1e-4)
    assert direction_reversals(motion, _line(under)) == ()
    over = np.zeros(3)
    over[axis] = -sign * (REVERSAL_THRESHOLD + 1e-4)
    (found,) = direction_reversals(motion, _line(over))
    assert found.measured == pytest.approx(over[axis])
    assert REVERSAL_THRESHOLD == 0.02


def test_short_sideways_and_unchecked_motions_pass():
    assert direction_reversals("pull open", _line([-0.03, 0.0, 0.0])) == ()  # short, right way
    assert direction_reversals("pull open", _line([0.0, 0.3, 0.2])) == ()  # not against x
    assert direction_reversals("shake", _line([0.0, 0.0, -0.3])) == ()
    assert direction_reversals("mix", _line([0.5, 0.5, 0.5])) == ()
    assert direction_reversals("wipe the table", _line([1.0, 0.0, 0.0])) == ()  # no template
    # a custom threshold
    assert direction_reversals("pull open", _line([0.05, 0, 0]), threshold=0.1) == ()


def test_the_net_displacement_is_the_last_point():
    """Only where the trajectory ends counts: a pull that first overshoots away is not flagged."""
    path = _line([-0.2, 0.0, 0.0])
    path[1:15, 0] = 0.1
    assert direction_reversals("pull open", path) == ()


def test_a_trajectory_that_is_not_points_is_refused():
    with pytest.raises(InvalidPredictionError, match=r"\(n, 3\)"):
        direction_reversals("pull open", np.zeros((31, 2)))
    with pytest.raises(InvalidPredictionError, match="finite"):
        direction_reversals("pull open", np.full((31, 3), np.nan))
