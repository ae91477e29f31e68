"""Complex numbers where real arrays are taken in are refused, naming the input (never cast to
their real part with only a numpy warning)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from predictor.command import Command
from predictor.errors import PredictionError
from predictor.prediction import Prediction
from predictor.templates import motion_template, template_prediction

PRED = template_prediction("pull open drawer")


def _refused(call, needle: str) -> str:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a ComplexWarning would mean a silent cast
        with pytest.raises(PredictionError) as info:
            call()
    text = str(info.value)
    assert needle in text and "complex" in text, text
    return text


def test_complex_trajectory_is_refused():
    traj = PRED.trajectory.astype(complex) + 1e-3j
    _refused(lambda: Prediction(trajectory=traj, command=PRED.command), "trajectory")


def test_complex_trajectory_with_zero_imaginary_part_is_refused_too():
    traj = PRED.trajectory.astype(complex)
    _refused(lambda: Prediction(trajectory=traj, command=PRED.command), "trajectory")


def test_complex_trajectory_as_a_list_is_refused():
    traj = [[complex(v) for v in row] for row in PRED.trajectory]
    _refused(lambda: Prediction(trajectory=traj, command=PRED.command), "trajectory")


def test_complex_heatmap_is_refused():
    heat = np.ones((4, 4), complex)
    _refused(
        lambda: Prediction(trajectory=PRED.trajectory, command=PRED.command, heatmap=heat),
        "heatmap",
    )


def test_complex_crop_box_is_refused():
    box = np.array([0, 0, 10, 10], complex)
    _refused(
        lambda: Prediction(
            trajectory=PRED.trajectory,
            command=PRED.command,
            heatmap=np.ones((4, 4)),
            crop_box=box,
        ),
        "crop_box",
    )


def test_complex_template_parameter_is_refused():
    _refused(lambda: motion_template("pull open", length=np.complex128(0.2 + 0.1j)), "length")


def test_complex_in_a_prediction_json_dict_is_refused():
    data = PRED.to_json()
    data["trajectory"] = [[complex(v) for v in row] for row in data["trajectory"]]
    _refused(lambda: Prediction.from_json(data), "trajectory")


def test_real_inputs_still_pass():
    p = Prediction(trajectory=PRED.trajectory.tolist(), command=Command.parse("pull open drawer"))
    assert p.trajectory.dtype == float
