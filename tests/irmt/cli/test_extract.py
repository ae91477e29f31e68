"""``irmt extract`` and ``irmt motions add``: appended or nothing, and on to ``irmt plan``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from irmt.cli import app
from predictor.camera.intrinsics import Intrinsics
from predictor.dataset import load_samples, load_trajectory
from predictor.extraction.synthetic import pull_path, synthetic_demonstration
from predictor.metrics import rms_p
from predictor.recordings import HandBoxes, save_hand_boxes, save_recording

runner = CliRunner()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A small synthetic demonstration (320×240, 40 frames) as a PNG folder and an .npz."""
    root = tmp_path_factory.mktemp("rec")
    demo = synthetic_demonstration(
        np.random.default_rng(7),
        pull_path(frames=40, rest=5),
        intrinsics=Intrinsics.standard().scaled(320, 240),
    )
    save_recording(demo.recording, root / "rec")
    save_recording(demo.recording, root / "rec.npz")
    save_hand_boxes(demo.boxes, root / "boxes.csv")
    save_hand_boxes(demo.boxes, root / "boxes.json")
    return root, demo


def _extract(root: Path, ds: Path, *extra: str, rec: str = "rec", boxes: str = "boxes.csv"):
    args = ["extract", str(root / rec), "--boxes", str(root / boxes), "--motion", "pull open"]
    return runner.invoke(app, [*args, "--out", str(ds), *extra])


@pytest.fixture(scope="module")
def extracted(recorded, tmp_path_factory):
    """A data set holding one extraction of the folder recording, and its Prediction JSON."""
    root, _ = recorded
    out = tmp_path_factory.mktemp("extracted")
    res = _extract(root, out / "ds", "--prediction", str(out / "pred.json"))
    assert res.exit_code == 0, res.output
    return out / "ds", out / "pred.json"


def _copy(ds: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(ds, tmp_path / "ds"))


def _samples_text(ds):
    return (ds / "samples.jsonl").read_text() if (ds / "samples.jsonl").exists() else None


def _plan_or_skip(args: list[str]):
    try:
        import retarget.plan.pipeline  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"irmt plan is not importable yet ({exc})")
    return runner.invoke(app, ["plan", "--robot", "panda", "--no-approach", *args])


def _check_plan_follows(out: Path, trajectory: np.ndarray) -> dict:
    """The plan is written and its 32 waypoints are the start, then start + J (bearing 0), the
    tool point kept the arm's grasp depth past them along the approach (+x here)."""
    plan = json.loads((out / "plan.json").read_text())
    pos = np.array([w["position"] for w in plan["waypoints"]])
    assert pos.shape == (32, 3)
    depth = np.array([plan["grasp_depth"], 0.0, 0.0])
    np.testing.assert_allclose(pos[0], np.array(plan["start_point"]) + depth, atol=1e-12)
    np.testing.assert_allclose(pos[1:] - pos[0], trajectory, atol=1e-9)
    return plan


def test_extract_appends_with_label_and_plot(recorded, extracted, tmp_path):
    root, demo = recorded
    ds = _copy(extracted[0], tmp_path)
    res = _extract(root, ds, rec="rec.npz", boxes="boxes.json")
    assert res.exit_code == 0, res.output
    samples = load_samples(ds)
    assert [s.id for s in samples] == ["extract-pull-open-rec", "extract-pull-open-rec-2"]
    s = samples[0]
    assert (s.action, s.object, s.motion, s.source) == ("open", "drawer", "pull open", "extraction")
    assert sum(s.meta["counts"].values()) == 40  # no_box + blind_area + depth_jump + kept
    traj = load_trajectory(ds, s)
    assert rms_p(traj, demo.truth) < 0.01
    np.testing.assert_allclose(load_trajectory(ds, samples[1]), traj)  # .npz = folder
    for sample in samples:
        assert (ds / "plots" / f"{sample.id}.png").read_bytes()[:4] == b"\x89PNG"
    pred = json.loads(extracted[1].read_text())
    assert pred["command"]["motion"] == "pull open" and len(pred["trajectory"]) == 31
    np.testing.assert_allclose(pred["trajectory"], traj)


@pytest.mark.parametrize(
    "change,match",
    [
        ("boxes_out_of_range", "frame"),
        ("no_depth", "no valid depth at any"),
        ("few_centres", "moving-average filter"),
        ("wrong_intrinsics", "640×480"),
        ("unknown_motion", "not in the vocabulary"),
    ],
)
def test_bad_input_appends_nothing(recorded, extracted, tmp_path, change, match):
    root, demo = recorded
    ds = _copy(extracted[0], tmp_path)
    before = _samples_text(ds)
    files_before = sorted(p.relative_to(ds) for p in ds.rglob("*"))
    args = ["extract", str(root / "rec"), "--boxes", str(root / "boxes.csv")]
    args += ["--motion", "pull open", "--out", str(ds)]
    b = demo.boxes
    if change == "boxes_out_of_range":
        save_hand_boxes(HandBoxes(b.frames + 1, b.boxes, b.scores), tmp_path / "b.csv")  # 1-based
        args[3] = str(tmp_path / "b.csv")
    elif change == "no_depth":
        args += ["--max-depth", "0.2"]
    elif change == "few_centres":
        keep = b.frames < 3
        save_hand_boxes(
            HandBoxes(b.frames[keep], b.boxes[keep], b.scores[keep]), tmp_path / "b.csv"
        )
        args[3] = str(tmp_path / "b.csv")
    elif change == "wrong_intrinsics":
        (tmp_path / "i.json").write_text(json.dumps(Intrinsics.standard().to_json()))
        args += ["--intrinsics", str(tmp_path / "i.json")]
    elif change == "unknown_motion":
        args[5] = "pull opne"
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert match in " ".join(res.output.split())
    assert _samples_text(ds) == before
    assert sorted(p.relative_to(ds) for p in ds.rglob("*")) == files_before


def test_motions_add_and_plan_with_it(recorded, extracted, tmp_path, monkeypatch):
    root, demo = recorded
    monkeypatch.setenv("IRMT_HOME", str(tmp_path / "home"))
    ds = _copy(extracted[0], tmp_path)
    res = _extract(root, ds, boxes="boxes.json")
    assert res.exit_code == 0, res.output
    add = ["motions", "add", "yank", "--from", str(ds), "--motion", "pull open"]
    res = runner.invoke(app, add)
    assert res.exit_code == 0, res.output
    spec = json.loads((tmp_path / "home" / "motions" / "yank.json").read_text())
    assert (spec["name"], spec["action"], spec["objects"]) == ("yank", "open", ["drawer"])
    assert rms_p(np.array(spec["trajectory"]), demo.truth) < 0.01
    again = runner.invoke(app, add)
    assert again.exit_code == 2 and "--force" in again.output
    assert runner.invoke(app, [*add, "--force"]).exit_code == 0
    unusable = runner.invoke(
        app, ["motions", "add", "my pull", "--from", str(ds), "--motion", "pull open"]
    )
    assert unusable.exit_code == 2 and "would not parse" in unusable.output  # "my": a stop word
    assert not (tmp_path / "home" / "motions" / "my_pull.json").exists()
    missing = runner.invoke(app, ["motions", "add", "wipe", "--from", str(ds)])
    assert missing.exit_code == 2
    assert "no trajectory labelled 'wipe'" in " ".join(missing.output.split())

    from predictor.command import Command
    from predictor.templates import motion_template

    assert Command.parse("yank drawer").motion == "yank"
    np.testing.assert_allclose(motion_template("yank").points, spec["trajectory"])
    res = _plan_or_skip(["--command", "yank drawer", "--out", str(tmp_path / "plan")])
    assert res.exit_code == 0, res.output
    plan = _check_plan_follows(tmp_path / "plan", np.array(spec["trajectory"]))
    assert plan["success"] and plan["fraction"] == 1.0


def test_extracted_prediction_feeds_plan(extracted, tmp_path):
    _, pred = extracted
    args = [
        "--command",
        "pull open drawer",
        "--prediction",
        str(pred),
        "--out",
        str(tmp_path / "p"),
    ]
    res = _plan_or_skip(args)
    assert res.exit_code == 0, res.output
    plan = _check_plan_follows(tmp_path / "p", np.array(json.loads(pred.read_text())["trajectory"]))
    assert plan["success"] and plan["fraction"] == 1.0


def test_a_failing_plot_or_prediction_appends_nothing(recorded, extracted, tmp_path, monkeypatch):
    """--plot FOLDER, or a --prediction whose write fails: nothing is appended (the data set
    is unchanged), the plot written is removed again and the message names the path."""
    from predictor.prediction import Prediction

    root, _ = recorded
    ds = _copy(extracted[0], tmp_path)
    before = _samples_text(ds)
    files_before = sorted(p.relative_to(ds) for p in ds.rglob("*"))
    (tmp_path / "adir").mkdir()
    res = _extract(root, ds, "--plot", str(tmp_path / "adir"))
    assert res.exit_code == 2 and "adir" in res.output and "folder" in res.output
    assert _samples_text(ds) == before

    def refuse(self, path):
        raise OSError(f"{path}: disk full")

    monkeypatch.setattr(Prediction, "save", refuse)
    res = _extract(root, ds, "--prediction", str(tmp_path / "p.json"))
    assert res.exit_code == 2 and "p.json: disk full" in res.output
    assert _samples_text(ds) == before
    assert sorted(p.relative_to(ds) for p in ds.rglob("*")) == files_before


@pytest.mark.parametrize("value", ["nan", "-1"])
def test_a_nan_or_negative_max_depth_change_is_refused(recorded, tmp_path, value):
    """--max-depth-change nan / -1 is not taken as 0 (the step off): exit 2 naming the flag,
    nothing written."""
    root, _ = recorded
    res = _extract(root, tmp_path / "ds", "--max-depth-change", value)
    assert res.exit_code == 2 and "--max-depth-change" in res.output
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize("flag", ["--intrinsics", "--camera-pose", None])
def test_a_file_not_in_utf8_is_named(recorded, tmp_path, flag):
    """--intrinsics / --camera-pose / the recording's camera_pose.json in another encoding:
    the message names the flag and the file (not a bare UnicodeDecodeError)."""
    root, _ = recorded
    bad = tmp_path / "latin1.json"
    bad.write_bytes(b"\xff\xfe{")
    if flag is None:
        rec = Path(shutil.copytree(root / "rec", tmp_path / "rec"))
        (rec / "camera_pose.json").write_bytes(bad.read_bytes())
        args = ["extract", str(rec), "--boxes", str(root / "boxes.csv")]
        res = runner.invoke(app, [*args, "--motion", "pull open", "--out", str(tmp_path / "d")])
        assert res.exit_code == 2 and "camera_pose.json" in res.output
    else:
        res = _extract(root, tmp_path / "d", flag, str(bad))
        assert res.exit_code == 2 and f"{flag} '{bad}'" in " ".join(res.output.split())
    assert not (tmp_path / "d").exists()
