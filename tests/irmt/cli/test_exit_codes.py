"""Exit codes 0/1/2/3 from ``irmt.cli.run``; hostile inputs to ``irmt plan`` exit 2 with the
irmt message (no traceback) and leave an older output set byte for byte; output sets are swapped
in whole; targets that are not regular files are refused; input text does not style the
terminal."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from irmt.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_NOT_MET, EXIT_OK, run
from predictor.templates import template_prediction
from retarget.place.scene import Scene

OLD = {"plan.json": b'{"old": true}\n', "trajectory.csv": b"t\n0\n", "plan.html": b"<old/>"}


def _flat(text: str) -> str:
    return " ".join(text.split())


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every entry under ``folder``: regular files by content, others by kind."""
    out: dict[str, bytes] = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        if p.is_symlink():
            out[rel] = b"symlink->" + os.readlink(p).encode()
        elif p.is_file():
            out[rel] = p.read_bytes()
        else:
            out[rel] = b"<dir>" if p.is_dir() else b"<other>"
    return out


def _old_set(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in OLD.items():
        (folder / name).write_bytes(data)
    return folder


def _plan_args(out: Path, *extra: str) -> list[str]:
    return ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out), *extra]


# ----------------------------------------------------------------------------- exit codes


def test_exit_0_success_writes_the_whole_set(tmp_path, capsys):
    out = _old_set(tmp_path / "out")
    assert run(_plan_args(out, "--distance", "0.6")) == EXIT_OK
    data = json.loads((out / "plan.json").read_text())
    assert data["success"] is True and data["schema"] == "irmt.plan/1"
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert rows[0].startswith("t,q:") and len(rows) == len(data["trajectory"]["t"]) + 1
    # plan.html belonged to the older set: not left beside the new plan.json
    assert not (out / "plan.html").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".tmp")]


def test_exit_1_planned_not_reached_writes_the_set(tmp_path, capsys):
    out = tmp_path / "far"
    assert run(_plan_args(out, "--distance", "1.4")) == EXIT_NOT_MET
    data = json.loads((out / "plan.json").read_text())
    assert data["success"] is False and data["fraction"] < 1.0
    assert data["failure"]["reason"]


def test_exit_2_bad_input_without_traceback(tmp_path, capsys):
    out = _old_set(tmp_path / "out")
    before = _snapshot(out)
    assert run(_plan_args(out, "--robot", "no_such_arm")) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "error:" in err and "no_such_arm" in err and "Traceback" not in err
    assert _snapshot(out) == before


def test_exit_2_for_usage_errors(tmp_path, capsys):
    assert run(["plan", "--robot", "panda", "--out", str(tmp_path)]) == EXIT_BAD_INPUT
    assert "--command" in capsys.readouterr().err
    assert run(_plan_args(tmp_path, "--speed", "fast")) == EXIT_BAD_INPUT
    assert run(["no-such-command"]) == EXIT_BAD_INPUT


def test_exit_3_internal_error_logs_the_traceback(tmp_path, capsys, monkeypatch):
    import retarget.plan.pipeline

    def broken(*args, **kwargs):
        return 1 / 0

    monkeypatch.setattr(retarget.plan.pipeline, "plan_interaction", broken)
    monkeypatch.setenv("IRMT_LOG_DIR", str(tmp_path / "logs"))
    out = _old_set(tmp_path / "out")
    before = _snapshot(out)
    assert run(_plan_args(out)) == EXIT_INTERNAL
    err = _flat(capsys.readouterr().err)
    assert "internal error" in err and "bug" in err and "Traceback" not in err
    logs = list((tmp_path / "logs").glob("irmt-crash-*.log"))
    assert len(logs) == 1 and str(logs[0]) in err
    text = logs[0].read_text()
    assert "ZeroDivisionError" in text and "Traceback" in text and "broken" in text
    assert _snapshot(out) == before


def test_main_exits_with_the_code(tmp_path, monkeypatch):
    from irmt.cli import main

    monkeypatch.setattr("sys.argv", ["irmt", "robots", "inspect", "no_such_arm"])
    with pytest.raises(SystemExit) as info:
        main()
    assert info.value.code == EXIT_BAD_INPUT


# ------------------------------------------------------------------- hostile plan inputs


def _prediction_file(tmp_path: Path, edit=None, raw: bytes | None = None) -> Path:
    path = tmp_path / "pred.json"
    if raw is not None:
        path.write_bytes(raw)
        return path
    data = template_prediction("pull open drawer").to_json()
    if edit is not None:
        edit(data)
    path.write_text(json.dumps(data))
    return path


def _scene_file(tmp_path: Path, edit=None) -> Path:
    path = tmp_path / "scene" / "scene.json"
    Scene.standard(0.6).save(path)
    if edit is not None:
        data = json.loads(path.read_text())
        edit(data)
        path.write_text(json.dumps(data))
    return path


def _set(data, keys, value):
    for k in keys[:-1]:
        data = data[k]
    data[keys[-1]] = value


def _traj_scaled(data, scale):
    data["trajectory"] = (np.asarray(data["trajectory"]) * scale).tolist()


_DEEP = b"[" * 100_000 + b"]" * 100_000

BAD_PREDICTIONS = {
    "string in trajectory": (lambda d: _set(d, ["trajectory", 3, 1], "0.1"), "trajectory[3][1]"),
    "NaN waypoint": (lambda d: _set(d, ["trajectory", 5, 2], float("nan")), "trajectory[5][2]"),
    "short trajectory": (lambda d: d["trajectory"].pop(), "31 entries"),
    "ragged row": (lambda d: d["trajectory"][4].append(0.0), "trajectory[4]"),
    "crop box as a string": (lambda d: _set(d, ["crop_box"], "0,0,10,10"), "crop_box"),
    "command as a string": (lambda d: _set(d, ["command"], "pull open drawer"), "command"),
    "motion as a number": (lambda d: _set(d, ["command", "motion"], 7), "command.motion"),
    "image size strings": (lambda d: _set(d, ["image_size"], ["640", "480"]), "image_size[0]"),
    "heatmap of strings": (lambda d: _set(d, ["heatmap", 2, 3], "x"), "heatmap[2][3]"),
    "kilometre trajectory": (lambda d: _traj_scaled(d, 5000.0), "units"),
    "trajectory beyond the arm": (lambda d: _traj_scaled(d, 20.0), "spans"),
    "schema as a list": (lambda d: _set(d, ["schema"], ["irmt.prediction/1"]), "schema"),
}

BAD_PREDICTION_BYTES = {
    "not UTF-8": ("{'x': 'caf\xe9'}".encode("latin-1"), "not UTF-8"),
    "UTF-16": (json.dumps({"schema": "irmt.prediction/1"}).encode("utf-16"), "UTF-8"),
    "deeply nested": (_DEEP, "nested more than"),
    "5000-digit number": (b'{"schema": "irmt.prediction/1", "x": 1' + b"0" * 5000 + b"}", "digits"),
    "5000-digit float": (b'{"x": 1.' + b"5" * 5000 + b"}", "characters"),
    "not JSON": (b"{trajectory: [", "not valid JSON"),
    "empty file": (b"", "not valid JSON"),
    "a JSON list": (b"[1, 2, 3]", "JSON object"),
}


@pytest.mark.parametrize("case", sorted(BAD_PREDICTIONS))
def test_bad_prediction_fields_exit_2_named(case, tmp_path, capsys):
    edit, needle = BAD_PREDICTIONS[case]
    pred = _prediction_file(tmp_path, edit)
    out = _old_set(tmp_path / "out")
    before = _snapshot(out)
    assert run(_plan_args(out, "--prediction", str(pred))) == EXIT_BAD_INPUT, case
    err = _flat(capsys.readouterr().err)
    assert needle in err and "Traceback" not in err, err
    assert _snapshot(out) == before


@pytest.mark.parametrize("case", sorted(BAD_PREDICTION_BYTES))
def test_bad_prediction_files_exit_2_named(case, tmp_path, capsys):
    raw, needle = BAD_PREDICTION_BYTES[case]
    pred = _prediction_file(tmp_path, raw=raw)
    out = _old_set(tmp_path / "out")
    before = _snapshot(out)
    assert run(_plan_args(out, "--prediction", str(pred))) == EXIT_BAD_INPUT, case
    err = _flat(capsys.readouterr().err)
    assert needle in err and "pred.json" in err.replace(" ", ""), err
    assert _snapshot(out) == before


def test_prediction_that_is_a_pipe_or_folder_is_refused(tmp_path, capsys):
    fifo = tmp_path / "pred.fifo"
    os.mkfifo(fifo)  # reading it would block forever
    assert run(_plan_args(tmp_path / "o", "--prediction", str(fifo))) == EXIT_BAD_INPUT
    assert "not a regular file" in _flat(capsys.readouterr().err)
    assert run(_plan_args(tmp_path / "o", "--prediction", str(tmp_path))) == EXIT_BAD_INPUT
    assert "is a folder" in _flat(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()


def test_heatmap_over_the_cap_is_refused(tmp_path, capsys, monkeypatch):
    pred = _prediction_file(tmp_path)
    monkeypatch.setenv("IRMT_MAX_HEATMAP_PIXELS", "1000")  # the template's is 64 × 64
    assert run(_plan_args(tmp_path / "o", "--prediction", str(pred))) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    assert "4,096 cells" in err and "IRMT_MAX_HEATMAP_PIXELS" in err


BAD_SCENES = {
    "depth_range scalar": (lambda d: _set(d, ["depth_range"], 0.3), "depth_range"),
    "quaternion as a string": (
        lambda d: _set(d, ["camera_pose", "quaternion"], "0 0 0 1"),
        "camera_pose.quaternion",
    ),
    "position with a string": (
        lambda d: _set(d, ["camera_pose", "position", 1], "0.2"),
        "camera_pose.position[1]",
    ),
    "huge image size": (lambda d: _set(d, ["intrinsics", "width"], 10**9), "intrinsics.width"),
    "width as text": (lambda d: _set(d, ["intrinsics", "width"], "640"), "intrinsics.width"),
    "object box as a string": (lambda d: _set(d, ["object_box"], "1,2,3,4"), "object_box"),
    "depth window 2.5": (lambda d: _set(d, ["depth_window"], 2.5), "depth_window"),
    "pose as a list": (lambda d: _set(d, ["camera_pose"], [0, 0, 0]), "camera_pose"),
    "depth of wrong shape": (lambda d: _set(d, ["depth"], [[1.0, 2.0]]), "depth"),
    "depth file missing": (lambda d: _set(d, ["depth"], "gone.npy"), "gone.npy"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_files_exit_2_named(case, tmp_path, capsys):
    edit, needle = BAD_SCENES[case]
    scene = _scene_file(tmp_path, edit)
    out = _old_set(tmp_path / "out")
    before = _snapshot(out)
    assert run(_plan_args(out, "--scene", str(scene))) == EXIT_BAD_INPUT, case
    err = _flat(capsys.readouterr().err)
    assert needle in err.replace(" ", "") or needle in err, err
    assert _snapshot(out) == before


# ------------------------------------------------------------------------ output paths


def test_output_folder_that_is_a_file_or_under_one(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("keep")
    assert run(_plan_args(f)) == EXIT_BAD_INPUT
    assert "is a file, not a folder" in _flat(capsys.readouterr().err)
    assert run(_plan_args(f / "sub")) == EXIT_BAD_INPUT
    assert "lies under" in _flat(capsys.readouterr().err)
    assert f.read_text() == "keep"


def test_output_folder_on_proc_or_sys(capsys):
    for folder in ("/proc/irmt-out", "/sys/irmt-out"):
        assert run(_plan_args(Path(folder))) == EXIT_BAD_INPUT
        assert "pseudo-file-system" in _flat(capsys.readouterr().err)


def test_blocked_csv_leaves_the_old_set(tmp_path, capsys):
    out = _old_set(tmp_path / "out")
    (out / "trajectory.csv").unlink()
    (out / "trajectory.csv").mkdir()  # a folder where the csv goes
    before = _snapshot(out)
    assert run(_plan_args(out)) == EXIT_BAD_INPUT
    assert "trajectory.csv" in _flat(capsys.readouterr().err)
    assert _snapshot(out) == before  # no new plan.json beside it


@pytest.mark.parametrize("kind", ["symlink", "fifo", "symlink out of the folder"])
def test_non_regular_targets_are_refused(kind, tmp_path, capsys):
    out = _old_set(tmp_path / "out")
    outside = tmp_path / "outside.json"
    outside.write_text("precious")
    (out / "plan.json").unlink()
    if kind == "fifo":
        os.mkfifo(out / "plan.json")
    elif kind == "symlink":
        os.symlink("trajectory.csv", out / "plan.json")
    else:
        os.symlink(outside, out / "plan.json")
    before = _snapshot(out)
    assert run(_plan_args(out)) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    assert "plan.json" in err and "regular files" in err
    assert _snapshot(out) == before and outside.read_text() == "precious"


def test_output_set_rolls_back_when_a_move_fails(tmp_path, monkeypatch):
    """The swap itself failing half-way puts every old file back."""
    from retarget.planfile import writer as export

    out = _old_set(tmp_path / "out")
    before = _snapshot(out)
    real = os.replace
    calls = {"n": 0}

    def flaky(src, dst):
        calls["n"] += 1
        if calls["n"] == 4:  # after plan.json is in place, before trajectory.csv
            raise OSError(28, "No space left on device", str(dst))
        return real(src, dst)

    monkeypatch.setattr(export.os, "replace", flaky)
    data = {"schema": "irmt.plan/1", "joint_names": ["a"], "trajectory": None}
    with pytest.raises(OSError, match="No space"):
        export.write_plan_set(data, out)
    monkeypatch.setattr(export.os, "replace", real)
    assert _snapshot(out) == before
    assert not [p for p in out.iterdir() if p.name.startswith(".tmp")]


def test_view_html_refuses_devices_pipes_and_symlinks(tmp_path, capsys):
    plan_dir = tmp_path / "p"
    assert run(_plan_args(plan_dir)) == EXIT_OK
    os.mkfifo(tmp_path / "page.fifo")
    os.symlink(tmp_path / "elsewhere.html", tmp_path / "link.html")
    for target in ("/dev/null", tmp_path / "page.fifo", tmp_path / "link.html"):
        code = run(["view", str(plan_dir / "plan.json"), "--html", str(target)])
        assert code == EXIT_BAD_INPUT, target
        assert "--html" in _flat(capsys.readouterr().err)
    assert not (tmp_path / "elsewhere.html").exists()


# ---------------------------------------------------------------------- escaped text


def test_input_text_does_not_style_the_terminal(tmp_path, capsys):
    hostile = "pull open [bold red]drawer\x1b[2J\x1b]0;pwned\x07"
    assert run(_plan_args(tmp_path / "o", "--command", hostile)) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x07" not in err
    assert "[bold red]" in err and "\\x1b" in err


def test_safe_escapes_markup_and_control_codes():
    from rich.console import Console

    from irmt.cli._common import safe

    console = Console(record=True, force_terminal=True, width=200)
    console.print(safe("[red]x[/red] \x1b[31mred\x9b1m"))
    text = console.export_text(clear=False)
    assert text.strip() == "[red]x[/red] \\x1b[31mred\\x9b1m"
    styled = console.export_text(styles=True)
    assert re.sub(r"\x1b\[[0-9;]*m", "", styled).strip() == text.strip()


def test_urdf_names_do_not_style_robots_inspect(tmp_path, capsys):
    from urdf_factory import write_urdf

    urdf = write_urdf(tmp_path / "arm.urdf", name="[blink]evil[/blink][on red]")
    assert run(["robots", "inspect", str(urdf)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "[blink]evil[/blink][on red]" in out  # printed as text, not applied as style


def test_absurd_distance_exits_2_naming_it(tmp_path, capsys):
    """Was exit 2 with numpy overflow warnings and "daqp failed on an IK step; try
    IkOptions(solver='proxqp')", a fix that does not apply."""
    assert run(_plan_args(tmp_path / "o", "--distance", "1e20")) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    assert "distance=1e+20" in err and "1000 m" in err and "Warning" not in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("kind", ["missing", "file"])
def test_package_dir_that_is_not_a_folder_exits_2_naming_it(kind, tmp_path, capsys):
    """A mistyped --package-dir was accepted without a word (its meshes were then missing,
    or never looked for)."""
    bad = tmp_path / "nope"
    if kind == "file":
        bad.write_text("x")
    assert run(_plan_args(tmp_path / "o", "--package-dir", str(bad))) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    what = "no such folder" if kind == "missing" else "a file, not a folder"
    assert f"--package-dir '{bad}'" in err and what in err, err
    assert not (tmp_path / "o").exists()
    assert run(["robots", "inspect", "panda", "--package-dir", str(bad)]) == EXIT_BAD_INPUT
    assert what in _flat(capsys.readouterr().err)


@pytest.mark.parametrize("text", ["1e300", "361", "6.3rad", "-400deg"])
def test_bearing_beyond_a_full_turn_exits_2(text, tmp_path, capsys):
    """--bearing 1e300 planned: every digit of the angle lost in its cosine."""
    assert run(_plan_args(tmp_path / "o", "--bearing", text)) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    assert f"--bearing '{text}'" in err and "-360..360 deg" in err, err
    assert not (tmp_path / "o").exists()


def test_bearing_of_a_full_turn_is_accepted(tmp_path):
    from irmt.cli._units import parse_angle

    assert parse_angle("360") == pytest.approx(2 * np.pi)
    assert parse_angle("-6.28rad") == pytest.approx(-6.28)


def test_robot_given_as_a_folder_says_so(tmp_path, capsys):
    """Was "is neither an existing file nor a built-in robot name" for a folder that exists."""
    assert run(["robots", "inspect", str(tmp_path)]) == EXIT_BAD_INPUT
    err = _flat(capsys.readouterr().err)
    assert "is a folder, not a URDF file" in err and ".urdf file inside it" in err, err
    assert run(_plan_args(tmp_path / "o", "--robot", str(tmp_path))) == EXIT_BAD_INPUT
    assert "is a folder, not a URDF file" in _flat(capsys.readouterr().err)


def test_motions_folder_that_is_a_file_exits_2(tmp_path, capsys):
    """irmt motions --folder FILE listed the built-in motions as if the folder were empty."""
    f = tmp_path / "motions.txt"
    f.write_text("x")
    assert run(["motions", "--folder", str(f)]) == EXIT_BAD_INPUT
    assert f"--folder '{f}' is a file" in _flat(capsys.readouterr().err)
