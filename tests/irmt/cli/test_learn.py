"""``irmt train``, ``irmt evaluate``, ``irmt predict`` on a tiny data set; the prediction file
validates with Prediction.load."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from irmt.cli import app
from predictor.command import Command
from predictor.prediction import Prediction
from tests.predictor.net.test_data import make_tiny_dataset


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global torch
    torch = pytest.importorskip("torch")


pytestmark = pytest.mark.torch

runner = CliRunner()

CONFIG = """
[model]
backbone = "resnet18"
stage = 3
image_size = 64
frames = 4
transformer_layers = 1
transformer_heads = 4
transformer_ff = 128
trajectory_hidden = [64, 64]

[train]
seed = 1
epochs = 1
batch_size = 4
lr = 0.001
threads = 2
"""


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("cli")
    data = make_tiny_dataset(root / "data", n=7, test=2)
    config = root / "config.toml"
    config.write_text(CONFIG)
    out = root / "run"
    res = runner.invoke(
        app,
        ["train", "--data", str(data), "--config", str(config), "--out", str(out), "--no-progress"],
    )
    assert res.exit_code == 0, res.output
    assert "checkpoint" in res.output
    return data, out


def test_train_writes_outputs(trained: tuple[Path, Path]) -> None:
    _, out = trained
    for name in ("checkpoint.pt", "config.json", "loss_log.csv", "loss_curves.png"):
        assert (out / name).is_file(), name
    recorded = json.loads((out / "config.json").read_text())
    assert recorded["train"]["seed"] == 1 and recorded["model"]["transformer_ff"] == 128
    assert recorded["train"]["batch_size"] == 4 and recorded["loss"]["margin_value"] == 2.0


def test_evaluate_prints_tables(trained: tuple[Path, Path], tmp_path: Path) -> None:
    data, out = trained
    figures = tmp_path / "figures.json"
    res = runner.invoke(
        app,
        [
            "evaluate",
            "--checkpoint",
            str(out / "checkpoint.pt"),
            "--data",
            str(data),
            "--json",
            str(figures),
        ],
    )
    assert res.exit_code == 0, res.output
    for text in ("Table II", "Center bias", "grad. from v and c", "Table III", "RMS_p", "Table V"):
        assert text in res.output, text
    report = json.loads(figures.read_text())
    assert set(report["table_ii"]) == {
        "Center bias",
        "IRMT-Net (grad. from v)",
        "IRMT-Net (grad. from v and c)",
    }
    assert report["table_ii"]["Center bias"]["count"] == 2
    assert set(report["table_iii"]) == {"IRMT-Net", "Per-motion mean"}


def test_predict_writes_a_valid_prediction(trained: tuple[Path, Path], tmp_path: Path) -> None:
    _, out = trained
    rgb = np.zeros((48, 40, 3), np.uint8)
    rgb[8:40, 6:34, 0] = 200
    image = tmp_path / "drawer.png"
    Image.fromarray(rgb).save(image)
    res = runner.invoke(
        app,
        [
            "predict",
            "--image",
            str(image),
            "--command",
            "pull open the drawer",
            "--checkpoint",
            str(out / "checkpoint.pt"),
            "--out",
            str(tmp_path / "pred"),
        ],
    )
    assert res.exit_code == 0, res.output
    pred = Prediction.load(tmp_path / "pred" / "prediction.json")
    assert pred.command == Command("open", "drawer", "pull open")
    assert pred.trajectory.shape == (31, 3) and np.all(pred.trajectory[0] == 0)
    assert pred.heatmap.shape == (48, 40) and pred.heatmap.max() == pytest.approx(1.0)
    assert pred.image_size == (40, 48) and pred.crop_box is None
    assert pred.source.startswith("irmt-net:checkpoint.pt")
    with Image.open(tmp_path / "pred" / "heatmap.png") as im:
        assert im.size == (40, 48)
    # with a detection box the network sees the square crop; the file records it
    res = runner.invoke(
        app,
        [
            "predict",
            "--image",
            str(image),
            "--command",
            "pull open drawer",
            "--checkpoint",
            str(out / "checkpoint.pt"),
            "--out",
            str(tmp_path / "crop"),
            "--crop",
            "6,8,34,40",
            "--variant",
            "v",
        ],
    )
    assert res.exit_code == 0, res.output
    pred = Prediction.load(tmp_path / "crop" / "prediction.json")
    assert pred.crop_box == (4.0, 8.0, 36.0, 40.0) and pred.heatmap.shape == (32, 32)
    assert pred.source.endswith("grad-v")


def test_predict_errors_name_the_input(trained: tuple[Path, Path], tmp_path: Path) -> None:
    _, out = trained
    image = tmp_path / "x.png"
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(image)
    ckpt = str(out / "checkpoint.pt")
    args = ["predict", "--image", str(image), "--checkpoint", ckpt, "--out", str(tmp_path)]
    res = runner.invoke(app, [*args, "--command", "mix bowl"])  # motion not in the checkpoint
    assert res.exit_code == 2 and "vocabulary" in res.output
    res = runner.invoke(app, [*args, "--command", "pull open drawer", "--variant", "c"])
    assert res.exit_code == 2 and "variant" in res.output
    missing = ["predict", "--image", str(tmp_path / "none.png"), "--command", "pull open drawer"]
    res = runner.invoke(app, [*missing, "--checkpoint", ckpt, "--out", str(tmp_path)])
    assert res.exit_code == 2 and "none.png" in res.output


def test_predict_then_plan_end_to_end(trained: tuple[Path, Path], tmp_path: Path) -> None:
    """`irmt predict` writes a Prediction that `irmt plan --prediction` plans: the plan's 32
    waypoints are the start point, then start + the predicted trajectory (bearing 0)."""
    _, out = trained
    rgb = np.zeros((48, 40, 3), np.uint8)
    rgb[8:40, 6:34, 1] = 180
    image = tmp_path / "drawer.png"
    Image.fromarray(rgb).save(image)
    args = [
        "predict",
        "--image",
        str(image),
        "--command",
        "pull open drawer",
        "--checkpoint",
        str(out / "checkpoint.pt"),
        "--out",
        str(tmp_path / "pred"),
    ]
    assert runner.invoke(app, args).exit_code == 0
    pred_file = tmp_path / "pred" / "prediction.json"
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "ur5",
            "--command",
            "pull open drawer",
            "--prediction",
            str(pred_file),
            "--distance",
            "0.6",
            "--no-approach",
            "--out",
            str(tmp_path / "plan"),
        ],
    )
    assert res.exit_code in (0, 1), res.output  # 1: planned, not every waypoint reached
    plan = json.loads((tmp_path / "plan" / "plan.json").read_text())
    traj = Prediction.load(pred_file).trajectory
    pos = np.array([w["position"] for w in plan["waypoints"]])
    assert pos.shape == (32, 3)
    np.testing.assert_allclose(pos[1:] - pos[0], traj, atol=1e-9)
    assert plan["prediction"]["source"].startswith("irmt-net:")
    assert plan["success"] == (res.exit_code == 0)


def test_damaged_checkpoints_are_named(trained: tuple[Path, Path], tmp_path: Path) -> None:
    """A checkpoint of the right format whose parts are missing, of the wrong type, do not fit
    its configuration or hold NaN: exit 2 naming the file (before: KeyError, RuntimeError of
    load_state_dict, ValueError: internal errors; NaN weights: 'trajectory holds NaN')."""
    import copy

    _, out = trained
    raw = torch.load(out / "checkpoint.pt", weights_only=True)
    cases = {}

    def damaged(name: str, change) -> None:
        ckpt = copy.deepcopy(raw)
        change(ckpt)
        torch.save(ckpt, tmp_path / name)
        cases[name] = tmp_path / name

    damaged("noconfig.pt", lambda c: c.pop("config"))
    damaged("wide.pt", lambda c: c["config"]["model"].update(transformer_ff=256))
    damaged("missing.pt", lambda c: c["model"].pop("position"))
    damaged("vocab.pt", lambda c: c.update(vocab={"x": 1}))
    damaged("epoch.pt", lambda c: c.update(epoch="abc"))
    damaged("nan.pt", lambda c: c["model"]["position"].fill_(float("nan")))
    needles = {
        "noconfig.pt": "is damaged: its 'config' is NoneType",
        "wide.pt": "its weights do not fit its model configuration",
        "missing.pt": "its weights do not fit its model configuration",
        "vocab.pt": "is damaged (no 'actions')",
        "epoch.pt": "is damaged (ValueError",
        "nan.pt": "hold NaN or inf (position, ...)",
    }
    image = tmp_path / "x.png"
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(image)
    for name, path in cases.items():
        dest = tmp_path / f"out_{name}"
        args = ["--image", str(image), "--command", "pull open drawer", "--out", str(dest)]
        res = runner.invoke(app, ["predict", *args, "--checkpoint", str(path)])
        text = " ".join(res.output.split())
        assert res.exit_code == 2, (name, text)
        assert f"checkpoint {path}" in text and needles[name] in text, (name, text)
        assert not dest.exists()


def test_predict_crop_far_larger_than_the_image(trained: tuple[Path, Path], tmp_path: Path) -> None:
    """--crop 0,0,1e300,1e300 on a 64×64 image is bad input, not an internal error (ValueError:
    Maximum allowed dimension exceeded), and 0,0,1e5,1e5 is not a 30 GB padded crop."""
    _, out = trained
    image = tmp_path / "x.png"
    Image.fromarray(np.zeros((64, 64, 3), np.uint8)).save(image)
    dest = tmp_path / "out"
    args = ["predict", "--image", str(image), "--command", "pull open drawer", "--out", str(dest)]
    res = runner.invoke(
        app, [*args, "--checkpoint", str(out / "checkpoint.pt"), "--crop", "0,0,1e300,1e300"]
    )
    text = " ".join(res.output.split())
    assert res.exit_code == 2 and "--crop '0,0,1e300,1e300'" in text, text
    assert "more than twice the 64×64 image" in text and not dest.exists()


def test_predict_image_past_the_pixel_limit(trained: tuple[Path, Path], tmp_path: Path) -> None:
    """A PNG whose header says 30000×30000 is bad input, not a DecompressionBombError."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    image = tmp_path / "huge.png"
    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 0, 0, 0, 0)
    body = chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(30001)))
    image.write_bytes(b"\x89PNG\r\n\x1a\n" + body + chunk(b"IEND", b""))
    _, out = trained
    dest = tmp_path / "out"
    args = ["predict", "--image", str(image), "--command", "pull open drawer", "--out", str(dest)]
    res = runner.invoke(app, [*args, "--checkpoint", str(out / "checkpoint.pt")])
    text = " ".join(res.output.split())
    assert res.exit_code == 2 and f"--image {image}" in text and "900000000 pixels" in text, text
    assert not dest.exists()


def test_predict_detect_options_out_of_range(tmp_path: Path) -> None:
    """--threshold nan (every score compared False: 'nothing detected', exit 1), --max-objects 0,
    --detector-classes 1: refused as out of range (not run, nor reported as missing detector
    weights)."""
    image = tmp_path / "x.png"
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(image)
    args = ["predict", "--image", str(image), "--command", "pull open drawer", "--detect"]
    args += ["--checkpoint", str(tmp_path / "none.pt"), "--out", str(tmp_path / "out")]
    for extra, needle in (
        (["--threshold", "nan"], "--threshold nan: a detection score threshold within 0..1"),
        (["--threshold", "1.5"], "--threshold 1.5: a detection score threshold within 0..1"),
        (["--max-objects", "0"], "--max-objects 0: keep at least 1 detection"),
        (["--detector-classes", "1"], "--detector-classes 1: the background and at least one"),
    ):
        res = runner.invoke(app, [*args, *extra])
        assert res.exit_code == 2 and needle in " ".join(res.output.split()), res.output
    assert not (tmp_path / "out").exists()


def test_evaluate_threads_below_zero(trained: tuple[Path, Path]) -> None:
    """--threads -1 is bad input, not an internal error (torch: set_num_threads expects a
    positive integer)."""
    data, out = trained
    args = ["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--data", str(data)]
    res = runner.invoke(app, [*args, "--threads", "-1"])
    assert res.exit_code == 2 and "--threads -1: give a positive number" in res.output, res.output


def test_evaluate_json_target_refused_before_scoring(
    trained: tuple[Path, Path], tmp_path: Path
) -> None:
    """--json naming a folder is refused before the evaluation runs, naming --json (not
    after the tables, on the temporary file's rename)."""
    data, out = trained
    folder = tmp_path / "figures"
    folder.mkdir()
    args = ["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--data", str(data)]
    res = runner.invoke(app, [*args, "--json", str(folder)])
    text = " ".join(res.output.split())
    assert res.exit_code == 2 and f"--json {str(folder)!r} exists and is a folder" in text, text
    assert "object accuracy" not in text and list(folder.iterdir()) == []
