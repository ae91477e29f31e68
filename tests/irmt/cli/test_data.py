"""``irmt data import`` on a hand-made interaction-hotspots layout, then ``irmt train`` and
``irmt evaluate`` on the imported data set, end to end; ``irmt data synth``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from irmt.cli import app
from predictor import dataset as ds
from tests.predictor.datasets.test_hotspots import DEMOS, make_hotspots_layout

runner = CliRunner()

CONFIG = """
[model]
backbone = "resnet18"
stage = 3
image_size = 32
frames = 4
transformer_layers = 1
transformer_heads = 4
transformer_ff = 64
trajectory_hidden = [32, 32]

[train]
seed = 2
epochs = 1
batch_size = 4
lr = 0.001
threads = 2
"""


def _demos_file(path: Path) -> Path:
    path.write_text(json.dumps({m: [t.tolist() for t in ts] for m, ts in DEMOS.items()}))
    return path


def test_import_cli_summary_and_strict(tmp_path: Path) -> None:
    root = make_hotspots_layout(tmp_path / "epic")
    demos = _demos_file(tmp_path / "demos.json")
    out = tmp_path / "data"
    res = runner.invoke(
        app,
        ["data", "import", str(root), "--out", str(out), "--demos", str(demos), "--frames", "4"],
    )
    assert res.exit_code == 0, res.output
    assert "no motion: train_clips[4] (open, onion)" in res.output
    assert "frame_0000000420.jpg" in res.output
    assert ds.verify_dataset(out) == 8
    res = runner.invoke(
        app, ["data", "import", str(root), "--out", str(tmp_path / "s"), "--strict"]
    )
    assert res.exit_code == 2 and "onion" in res.output
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "annotations.json").write_text('{"verbs": []}')
    res = runner.invoke(
        app, ["data", "import", str(tmp_path / "bad"), "--out", str(tmp_path / "b")]
    )
    assert res.exit_code == 2 and "missing key 'nouns'" in res.output


def test_synth_cli_matches_the_function(tmp_path: Path) -> None:
    from predictor.synthetic import generate_dataset

    res = runner.invoke(
        app,
        [
            "data",
            "synth",
            "--out",
            str(tmp_path / "a"),
            "-n",
            "3",
            "--seed",
            "5",
            "--image-size",
            "24x32",
            "--frames",
            "2",
            "--motion",
            "pull open",
            "--motion",
            "take",
        ],
    )
    assert res.exit_code == 0, res.output
    generate_dataset(
        tmp_path / "b", 3, seed=5, image_size=(24, 32), frames=2, motions=["pull open", "take"]
    )
    a = ds.load_samples(tmp_path / "a")
    b = ds.load_samples(tmp_path / "b")
    assert [s.to_json() for s in a] == [s.to_json() for s in b]
    assert {s.motion for s in a} <= {"pull open", "take"}
    np.testing.assert_array_equal(
        ds.load_clip(tmp_path / "a", a[0]), ds.load_clip(tmp_path / "b", b[0])
    )
    assert ds.load_clip(tmp_path / "a", a[0]).shape == (2, 24, 32, 3)


@pytest.mark.torch
@pytest.mark.slow
def test_imported_data_trains_and_evaluates(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    root = make_hotspots_layout(tmp_path / "epic")
    demos = _demos_file(tmp_path / "demos.json")
    data = tmp_path / "data"
    res = runner.invoke(
        app,
        ["data", "import", str(root), "--out", str(data), "--demos", str(demos), "--frames", "4"],
    )
    assert res.exit_code == 0, res.output
    config = tmp_path / "c.toml"
    config.write_text(CONFIG)
    run = tmp_path / "run"
    res = runner.invoke(
        app,
        ["train", "--data", str(data), "--config", str(config), "--out", str(run), "--no-progress"],
    )
    assert res.exit_code == 0, res.output
    figures = tmp_path / "f.json"
    res = runner.invoke(
        app,
        [
            "evaluate",
            "--checkpoint",
            str(run / "checkpoint.pt"),
            "--data",
            str(data),
            "--json",
            str(figures),
        ],
    )
    assert res.exit_code == 0, res.output
    got = json.loads(figures.read_text())
    # 3 test samples with a positive image; 2 carry a region ground truth
    assert got["meta"]["samples"] == 3
    assert got["table_ii"]["Center bias"]["count"] == 2
    assert got["table_iii"]["IRMT-Net"]["count"] == 3
    assert np.isfinite(got["table_iii"]["IRMT-Net"]["rms_p_m"])


@pytest.mark.parametrize(
    "flag,value",
    [
        ("--sample-rate", "0"),
        ("--sample-rate", "-3"),
        ("--expand", "nan"),
        ("--expand", "-5"),
        ("--expand", "inf"),
        ("--frames", "100000000"),
        ("--max-clips", "-1"),
        ("--seed", "-1"),
    ],
)
def test_import_bad_option_writes_nothing(tmp_path: Path, flag: str, value: str) -> None:
    """Out-of-range options (--sample-rate 0 / -3, --expand inf / nan / -5, --frames 1e8,
    --seed -1, --max-clips -1): exit 2 naming the option, and no OUT (not an internal error
    after OUT was made, nor a success with clips missing or values taken as 0)."""
    root = make_hotspots_layout(tmp_path / "epic")
    out = tmp_path / "data"
    res = runner.invoke(app, ["data", "import", str(root), "--out", str(out), flag, value])
    assert res.exit_code == 2, res.output
    assert flag[2:].replace("-", "_") in res.output
    assert not out.exists()


def test_import_failure_leaves_no_folder(tmp_path: Path) -> None:
    """--strict stopping at an entry: OUT is not created (no dataset.json with the samples
    imported so far, which a rerun would find 'already exists')."""
    root = make_hotspots_layout(tmp_path / "epic")
    out = tmp_path / "data"
    res = runner.invoke(app, ["data", "import", str(root), "--out", str(out), "--strict"])
    assert res.exit_code == 2 and "train_clips[4]" in res.output
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["epic"]
