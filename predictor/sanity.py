"""A prediction's trajectory checked against its motion's direction.

A network can answer "pull open drawer" with a trajectory that goes into the drawer; planned
as given, the arm pushes where it was asked to pull. This module finds such a contradiction.

Where the check looks: the net displacement, the trajectory's last point (the interaction
frame of ``docs/contributing.md``: x from the robot towards the object, z up, y = z x x, the
robot's left; the start is the origin). Only where the motion ends counts, not its way there.

What a motion is expected to do comes from its template (:mod:`predictor.templates`), not from
a table written here: an axis is checked when the template's net displacement along it is
more than :data:`REVERSAL_THRESHOLD` for every choice of the template's word parameters
(``hinge``, ``profile``: :data:`~predictor.templates.TEMPLATE_CHOICES`) and keeps one sign
across them. Those are the displacements whose own reversal the check catches. The expected
sign is that sign; the expected displacement quoted is the default template's. A trajectory
is flagged on an axis when its net displacement there is more than the threshold (2 cm) the
wrong way; a short one, a sideways one, or one that stops short is not.

With the templates of this version that checks:

=================================  ============================================
motion                             expected net displacement (default template)
=================================  ============================================
pull open, revolute open           -x (towards the robot): 0.25 m, 0.30 m
push close, revolute close         +x (away from the robot): 0.25 m, 0.30 m
lift open / press close            +z / -z: 0.10 m
take                               -x 0.20 m and +z 0.05 m
put                                +x 0.20 m and -z 0.03 m
throw, adjust, peel                +x: 0.30, 0.03, 0.10 m
pour, empty                        +z 0.05 m (the lift while tilting)
scoop                              -x 0.08 m and +z 0.03 m
move                               -y (left to right seen from the robot) 0.20 m
remove                             -y 0.20 m and +z 0.05 m
=================================  ============================================

Not checked: the motions without a net direction, those that turn in place or rise by a
thread only (rotate open, rotate close, turn-off, turn-on, turn), the strokes that come back
to their start (cut, whose 2 cm sink is not more than the threshold; wash, dry, shake) and
the circles (mix); the y of revolute open / close, whose side follows the hinge, which a
prediction does not carry; the tool's rotation, which a prediction does not carry either;
user motions (no Table I template).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from predictor.errors import InvalidPredictionError, PredictionError
from predictor.prediction import Prediction
from predictor.templates import TEMPLATE_CHOICES, TEMPLATE_DEFAULTS, motion_template

__all__ = [
    "REVERSAL_THRESHOLD",
    "ExpectedDirection",
    "Reversal",
    "direction_reversals",
    "expected_directions",
    "prediction_reversals",
]

REVERSAL_THRESHOLD = 0.02
"""[m] How far a trajectory's net displacement may go against its motion's expected direction,
per axis, before it is flagged (and how far a template must go along an axis to be checked)."""

AXES = ("x", "y", "z")
_MEANING = {
    "x": "from the robot towards the object",
    "y": "towards the robot's left",
    "z": "up",
}


@dataclass(frozen=True)
class ExpectedDirection:
    """The direction a motion's template takes along one axis of the interaction frame.

    Attributes:
        motion: The motion name.
        axis: "x", "y" or "z" (interaction frame).
        sign: +1 or -1, the template's direction along ``axis``.
        template: [m] the default template's net displacement along ``axis``.
    """

    motion: str
    axis: str
    sign: int
    template: float


@dataclass(frozen=True)
class Reversal:
    """A trajectory whose net displacement runs against its motion along one axis.

    Attributes:
        motion: The motion name.
        axis: "x", "y" or "z" (interaction frame).
        expected: [m] the default template's net displacement along ``axis``.
        measured: [m] the trajectory's net displacement along ``axis`` (opposite sign).
        threshold: [m] the tolerance it exceeds.
    """

    motion: str
    axis: str
    expected: float
    measured: float
    threshold: float

    def message(self) -> str:
        """The finding in words, with the numbers [m] and what to do."""
        return (
            f"the predicted {self.motion} runs against its motion along {self.axis}"
            f" ({_MEANING[self.axis]}): measured {self.measured:+.3f} m, expected"
            f" {self.expected:+.3f} m (the motion template's); more than {self.threshold:.3g} m"
            " the wrong way: check the prediction (irmt predict) or plan the motion template"
        )


@functools.cache
def expected_directions(motion: str) -> tuple[ExpectedDirection, ...]:
    """The axes along which ``motion``'s template has a direction (see the module docstring),
    in x, y, z order; empty for a motion without one, or without a Table I template."""
    if motion not in TEMPLATE_DEFAULTS:
        return ()
    words = [k for k in TEMPLATE_CHOICES if k in TEMPLATE_DEFAULTS[motion]]
    ends = np.array(
        [
            motion_template(motion, dict(zip(words, combo, strict=True))).points[-1]
            for combo in itertools.product(*(TEMPLATE_CHOICES[k] for k in words))
        ]
    )
    default = motion_template(motion).points[-1]
    out = []
    for i, axis in enumerate(AXES):
        signs = set(np.sign(ends[:, i]).tolist())
        if len(signs) == 1 and np.all(np.abs(ends[:, i]) > REVERSAL_THRESHOLD):
            out.append(ExpectedDirection(motion, axis, int(signs.pop()), float(default[i])))
    return tuple(out)


def direction_reversals(
    motion: str, trajectory: ArrayLike, *, threshold: float = REVERSAL_THRESHOLD
) -> tuple[Reversal, ...]:
    """The axes along which ``trajectory`` ((n, 3) [m], interaction frame, relative to the
    start) ends more than ``threshold`` [m] against ``motion``'s expected direction; empty when
    it does not (or the motion has no direction). The caller's array is not changed."""
    if not (isinstance(threshold, (int, float)) and math.isfinite(threshold) and threshold >= 0):
        raise PredictionError(f"threshold must be a finite length >= 0 [m], got {threshold!r}")
    points = np.asarray(trajectory, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise InvalidPredictionError(
            f"a trajectory is (n, 3) points [m], got shape {points.shape}; pass the prediction's"
            " trajectory (31, 3)"
        )
    end = points[-1]
    if not np.all(np.isfinite(end)):
        raise InvalidPredictionError(f"the trajectory's last point {end.tolist()} is not finite")
    found = []
    for d in expected_directions(motion):
        measured = float(end[AXES.index(d.axis)])
        if -d.sign * measured > threshold:
            found.append(Reversal(motion, d.axis, d.template, measured, float(threshold)))
    return tuple(found)


def prediction_reversals(
    prediction: Prediction, *, threshold: float = REVERSAL_THRESHOLD
) -> tuple[Reversal, ...]:
    """:func:`direction_reversals` of a prediction's trajectory against its command's motion."""
    return direction_reversals(
        prediction.command.motion, prediction.trajectory, threshold=threshold
    )
