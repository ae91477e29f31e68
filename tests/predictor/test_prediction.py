"""The Prediction contract: validation, JSON, files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from predictor.command import Command
from predictor.errors import EmptyHeatmapError, InvalidPredictionError, PredictionFileError
from predictor.prediction import PREDICTION_SCHEMA, Prediction

COMMAND = Command(action="open", object="drawer", motion="pull open")


def _trajectory(rng: np.random.Generator) -> np.ndarray:
    traj = np.cumsum(rng.normal(scale=0.01, size=(31, 3)), axis=0)
    return traj - traj[0]


def _prediction(seed: int = 0) -> Prediction:
    rng = np.random.default_rng(seed)
    return Prediction(
        trajectory=_trajectory(rng),
        command=COMMAND,
        heatmap=rng.random((48, 40)),
        crop_box=(100.25, 50.0, 228.0, 190.5),
        image_size=(640, 480),
        source="irmt-net:test",
    )


def test_json_round_trip_is_exact():
    pred = _prediction()
    data = json.loads(json.dumps(pred.to_json()))
    assert data["schema"] == PREDICTION_SCHEMA == "irmt.prediction/1"
    back = Prediction.from_json(data)
    assert back == pred
    np.testing.assert_array_equal(back.trajectory, pred.trajectory)
    np.testing.assert_array_equal(back.heatmap, pred.heatmap)
    assert back.crop_box == (100.25, 50.0, 228.0, 190.5) and back.image_size == (640, 480)


def test_minimal_prediction_round_trip():
    pred = Prediction(trajectory=np.zeros((31, 3)), command=COMMAND)
    assert pred.heatmap is None and pred.source == "unknown"
    assert Prediction.from_json(pred.to_json()) == pred
    assert pred.points.shape == (32, 3)


def test_save_and_load(tmp_path):
    pred = _prediction(3)
    path = pred.save(tmp_path / "p.json")
    assert Prediction.load(path) == pred
    assert [p.name for p in tmp_path.iterdir()] == ["p.json"]  # no temp file left behind


def test_arrays_are_copied_and_read_only():
    rng = np.random.default_rng(1)
    traj = _trajectory(rng)
    heat = rng.random((8, 8))
    pred = Prediction(trajectory=traj, command=COMMAND, heatmap=heat)
    traj[5] = 9.0
    heat[0, 0] = 9.0
    assert pred.trajectory[5, 0] != 9.0 and pred.heatmap[0, 0] != 9.0
    with pytest.raises(ValueError):
        pred.trajectory[1, 1] = 0.0


def test_wrong_shape_reports_the_shape():
    with pytest.raises(InvalidPredictionError, match=r"\(30, 3\)"):
        Prediction(trajectory=np.zeros((30, 3)), command=COMMAND)
    with pytest.raises(InvalidPredictionError, match=r"\(31, 2\)"):
        Prediction(trajectory=np.zeros((31, 2)), command=COMMAND)


def test_nan_and_inf_are_refused():
    traj = np.zeros((31, 3))
    traj[7, 2] = np.nan
    with pytest.raises(InvalidPredictionError, match=r"NaN or inf at point\(s\) \[7\]"):
        Prediction(trajectory=traj, command=COMMAND)
    heat = np.ones((4, 4))
    heat[1, 1] = np.inf
    with pytest.raises(InvalidPredictionError, match="heatmap holds NaN"):
        Prediction(trajectory=np.zeros((31, 3)), command=COMMAND, heatmap=heat)


def test_first_point_within_one_millimetre():
    traj = np.zeros((31, 3))
    traj[:, 0] = 0.0009  # 0.9 mm: accepted
    Prediction(trajectory=traj, command=COMMAND)
    traj[:, 0] = 0.002  # 2 mm
    with pytest.raises(InvalidPredictionError, match="subtract the first point"):
        Prediction(trajectory=traj, command=COMMAND)


def test_heatmap_values():
    zeros = np.zeros((31, 3))
    with pytest.raises(InvalidPredictionError, match="negative"):
        Prediction(trajectory=zeros, command=COMMAND, heatmap=-np.ones((4, 4)))
    with pytest.raises(EmptyHeatmapError, match="all zero"):
        Prediction(trajectory=zeros, command=COMMAND, heatmap=np.zeros((4, 4)))
    with pytest.raises(InvalidPredictionError, match="2-D"):
        Prediction(trajectory=zeros, command=COMMAND, heatmap=np.ones(4))


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"heatmap": np.ones((4, 4)), "crop_box": (10, 10, 5, 20)}, "x2 > x1"),
        ({"heatmap": np.ones((4, 4)), "crop_box": (0, 0, 1)}, "crop_box"),
        ({"crop_box": (0, 0, 10, 10)}, "without a heatmap"),
        ({"image_size": (640, 0)}, "image_size"),
        ({"image_size": (640.5, 480)}, "image_size"),
    ],
)
def test_box_and_size_validation(kwargs, fragment):
    with pytest.raises(InvalidPredictionError, match=fragment):
        Prediction(trajectory=np.zeros((31, 3)), command=COMMAND, **kwargs)


def test_other_schema_and_unparsable_files_name_the_file(tmp_path):
    data = _prediction().to_json()
    data["schema"] = "irmt.prediction/2"
    other = tmp_path / "other.json"
    other.write_text(json.dumps(data))
    with pytest.raises(PredictionFileError, match=r"other\.json.*irmt\.prediction/2"):
        Prediction.load(other)
    broken = tmp_path / "broken.json"
    broken.write_text('{"schema": "irmt.prediction/1", ')
    with pytest.raises(PredictionFileError, match=r"broken\.json.*not valid JSON"):
        Prediction.load(broken)
    with pytest.raises(PredictionFileError, match="missing.json"):
        Prediction.load(tmp_path / "missing.json")
    nan = tmp_path / "nan.json"
    text = json.dumps(_prediction().to_json())
    nan.write_text(text.replace(json.dumps(_prediction().trajectory[3, 1]), "NaN", 1))
    with pytest.raises(InvalidPredictionError, match=r"nan\.json.*NaN"):
        Prediction.load(nan)


def test_heatmap_to_image():
    pred = Prediction(
        trajectory=np.zeros((31, 3)),
        command=COMMAND,
        heatmap=np.ones((64, 64)),
        crop_box=(100.0, 50.0, 228.0, 178.0),  # 128 px square: 2 px per cell
    )
    np.testing.assert_allclose(pred.heatmap_to_image([0, 0]), [100.5, 50.5])
    np.testing.assert_allclose(pred.heatmap_to_image([[63, 63]]), [[226.5, 176.5]])
    whole = Prediction(
        trajectory=np.zeros((31, 3)), command=COMMAND, heatmap=np.ones((48, 64)),
        image_size=(640, 480),
    )  # fmt: skip
    np.testing.assert_allclose(whole.heatmap_to_image([31.5, 23.5]), [319.5, 239.5])
