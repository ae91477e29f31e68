"""Prediction given wrong types: the package's own error naming what is wrong (never a foreign
TypeError / AttributeError)."""

from __future__ import annotations

import pytest

from predictor.errors import PredictionError
from predictor.prediction import Prediction
from predictor.templates import template_prediction

PRED = template_prediction("pull open drawer")


def _raises(call, error, needle):
    with pytest.raises(error) as info:
        call()
    assert needle in str(info.value), str(info.value)
    return info.value


def test_prediction_types():
    _raises(lambda: Prediction(trajectory=None, command=PRED.command), PredictionError, "shape")
    _raises(lambda: Prediction(trajectory="abc", command=PRED.command), PredictionError, "array")
    _raises(lambda: Prediction(PRED.trajectory, "pull open drawer"), PredictionError, "Command")
    _raises(lambda: Prediction(PRED.trajectory * 1e4, PRED.command), PredictionError, "units")
