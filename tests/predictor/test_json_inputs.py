"""The predictor's JSON readers on hostile content: Prediction (the heatmap cap before any
allocation, bad fields named by path), read_json (nesting, digits, size, BOM) and numbers."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from predictor.errors import InvalidPredictionError, PredictionError, PredictionFileError
from predictor.jsonfile import loads, numbers, read_json
from predictor.prediction import Prediction
from predictor.templates import template_prediction


def test_heatmap_cap_is_checked_before_allocating():
    huge = np.broadcast_to(np.float64(1.0), (5000, 5000))  # 25 M cells, no memory behind them
    traj = template_prediction("pull open drawer").trajectory
    cmd = template_prediction("pull open drawer").command
    with pytest.raises(InvalidPredictionError, match="25,000,000 cells"):
        Prediction(trajectory=traj, command=cmd, heatmap=huge)
    ok = Prediction(trajectory=traj, command=cmd, heatmap=np.ones((4096, 1)))
    assert ok.heatmap.shape == (4096, 1)


def test_prediction_from_json_names_paths():
    base = template_prediction("pull open drawer").to_json()
    bad = copy.deepcopy(base)
    bad["trajectory"][3][1] = "0.1"
    with pytest.raises(InvalidPredictionError, match=r"trajectory\[3\]\[1\]: expected a number"):
        Prediction.from_json(bad)
    bad = copy.deepcopy(base)
    bad["trajectory"][2][0] = True
    with pytest.raises(InvalidPredictionError, match=r"trajectory\[2\]\[0\]"):
        Prediction.from_json(bad)
    bad = copy.deepcopy(base)
    bad["heatmap"][0] = bad["heatmap"][0][:-1]
    with pytest.raises(InvalidPredictionError, match=r"heatmap\[0\]|heatmap\[1\]"):
        Prediction.from_json(bad)
    same = Prediction.from_json(base)
    assert np.array_equal(same.trajectory, template_prediction("pull open drawer").trajectory)


def test_read_json_limits(tmp_path):
    f = tmp_path / "x.json"
    f.write_bytes(b"[" * 65 + b"]" * 65)
    with pytest.raises(PredictionFileError, match="nested more than 64 levels"):
        read_json(f, what="input", error=PredictionFileError)
    f.write_bytes(b"[" * 64 + b"]" * 64)
    assert read_json(f, what="input", error=PredictionFileError) is not None
    f.write_bytes(b'{"a": [1, 2, 3' + b"9" * 5000 + b"]}")
    with pytest.raises(PredictionFileError, match=r"5,001 digits at line 1, column 14"):
        read_json(f, what="input", error=PredictionFileError)
    f.write_bytes('{"a": "\u00e9"}'.encode("utf-8-sig"))  # a BOM is fine
    assert read_json(f, what="input", error=PredictionFileError) == {"a": "\u00e9"}
    with pytest.raises(PredictionFileError, match="larger|MB"):
        read_json(f, what="input", error=PredictionFileError, max_bytes=4)
    with pytest.raises(PredictionFileError, match="file path"):
        read_json(None, what="input", error=PredictionFileError)  # type: ignore[arg-type]


def test_numbers_reports_the_first_bad_element():
    with pytest.raises(PredictionError, match=r"m\[1\]\[2\]: expected a number, got str"):
        numbers([[1, 2, 3], [4, 5, "6"]], "m", PredictionError, ndim=2)
    with pytest.raises(PredictionError, match=r"m\[1\]: expected 3 entries like the first row"):
        numbers([[1, 2, 3], [4, 5]], "m", PredictionError, ndim=2)
    with pytest.raises(PredictionError, match="more than the 10 allowed"):
        numbers([[0] * 4] * 3, "m", PredictionError, ndim=2, max_size=10)
    assert loads("[NaN]", what="t", error=PredictionError)[0] != 0  # NaN read, checked later
