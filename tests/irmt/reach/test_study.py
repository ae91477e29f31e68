"""A study's guards and outputs: absurd grids capped and counted, the study folder's lock, the
resume fingerprint, a smaller grid on resume keeping earlier sections, results.csv columns that
say what they mean, summary.md with point counts, each cell's reasons and robot names as
headings (URDF paths in footnotes)."""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import shutil

import pytest

from irmt.cli import EXIT_BAD_INPUT, run
from irmt.reach import (
    COLUMNS,
    ReachSpecError,
    ResultsLog,
    Runner,
    StudyGrid,
    StudyLockError,
    StudySettingsError,
    parse_range,
    read_results,
    study,
    summary_markdown,
)
from irmt.reach.results import complete_row, format_row
from robots import builtin_arms


def stub(spec):
    """Deterministic: planned below 0.8 m (joint_limit beyond); 4-point runs unfaithful; one
    run raises."""
    if spec.distance == 0.5 and spec.points == 4:
        raise ValueError("stub refuses")
    ok = spec.distance < 0.8
    faithful = ok and spec.points != 4
    return {
        "success": ok,
        "fraction": 1.0 if ok else 0.5,
        "failure_waypoint": -1 if ok else 3,
        "failure_reason": "" if ok else "joint_limit",
        "fidelity": 0.01 if faithful else (0.9 if ok else math.nan),
        "faithful": faithful,
        "task_success": faithful,
    }


class Tuned:
    """A stub run function with its own settings (the fingerprint reads them)."""

    def __init__(self, speed=1.0):
        self.speed = speed

    def settings(self):
        return {"speed": self.speed}

    def __call__(self, spec):
        return stub(spec)


GRID = StudyGrid.build(["panda"], ["pull open drawer"], [0.3, 0.5, 0.9], points=[32, 4])


# ------------------------------------------------------------------------- grid caps


@pytest.mark.parametrize(
    "text, needle",
    [
        ("0.3:inf:0.1", "finite"),
        ("0.3:1.0:1e-7", "7,000,001 values"),
        ("nan:1:0.1", "finite"),
        ("0.3:1.0:0", "step > 0"),
        ("1,2,inf", "finite"),
        ("0.3:1e300:1e-300", "values, more than"),
    ],
)
def test_absurd_ranges_are_refused_at_once(text, needle):
    with pytest.raises(ReachSpecError, match=needle):
        parse_range(text)


def test_run_cap_and_max_runs(tmp_path, capsys):
    distances = parse_range("0.3:1.0:0.001")  # 701 values
    with pytest.raises(ReachSpecError, match="2,804 runs, more than 1,000"):
        StudyGrid.build(["panda"], ["pull open drawer"], distances, max_runs=1000)
    assert len(StudyGrid.build(["panda"], ["pull open drawer"], distances)) == 2804
    base = ["reach", "--robot", "panda", "--command", "pull open drawer", "--out", str(tmp_path)]
    assert run([*base, "--distances", "0.3:1.0:1e-7"]) == EXIT_BAD_INPUT
    assert "--max-runs" in capsys.readouterr().err
    assert run([*base, "--distances", "0.3:1.0:0.001", "--max-runs", "1000"]) == EXIT_BAD_INPUT
    assert "2,804 runs, more than 1,000" in " ".join(capsys.readouterr().err.split())
    assert run([*base, "--distances", "0.3:inf:0.1"]) == EXIT_BAD_INPUT
    assert not (tmp_path / "results.csv").exists()


@pytest.mark.parametrize("text", ["1e300", "361", "0,7rad", "-720:0:90"])
def test_bearings_beyond_a_full_turn_are_refused(tmp_path, capsys, text):
    # as irmt plan --bearing: 1e300 deg planned with every digit of the angle lost
    base = ["reach", "--robot", "panda", "--command", "pull open drawer", "--out", str(tmp_path)]
    assert run([*base, "--distances", "0.6", "--points", "4", "--bearings", text]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert f"--bearings {text!r}" in err and "full turn" in err
    assert not (tmp_path / "results.csv").exists()
    with pytest.raises(ReachSpecError, match="--bearings 1e\\+300 rad: more than a full turn"):
        StudyGrid.build(["panda"], ["pull open drawer"], [0.6], bearings=[1e300])


def test_distances_and_heights_beyond_1000_m_are_refused(tmp_path, capsys):
    # each run was an error row ("more than 1000 m from the base") and the study exited 0
    base = ["reach", "--robot", "panda", "--command", "pull open drawer", "--out", str(tmp_path)]
    for flag, value in (("--distances", "0.6,1e300"), ("--heights", "1e300")):
        args = ["--distances", "0.6", "--points", "4", flag, value]
        assert run([*base, *args]) == EXIT_BAD_INPUT
        err = " ".join(capsys.readouterr().err.split())
        assert f"{flag} 1e+300: more than 1000 m" in err
        assert not (tmp_path / "results.csv").exists()
    with pytest.raises(ReachSpecError, match="--heights -2000: more than 1000 m"):
        StudyGrid.build(["panda"], ["pull open drawer"], [0.6], heights=[-2000.0])


def test_runs_sharing_an_id_name_the_axis(tmp_path, capsys):
    # before: "two runs of the grid share an id; check the axes for duplicates", no axis named
    from urdf_factory import write_urdf

    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        write_urdf(tmp_path / sub / "arm.urdf")
    a, b = str(tmp_path / "a" / "arm.urdf"), str(tmp_path / "b" / "arm.urdf")
    out = tmp_path / "out"
    base = ["reach", "--command", "pull open drawer", "--points", "4", "--out", str(out)]
    for args, needle in (
        (["--robot", a, "--robot", b], f"--robot {a!r} and {b!r}"),
        (["--robot", "panda", "--distances", "0.6,0.60000001"], "--distances 0.6 and 0.60000001"),
        (["--robot", "panda", "--heights", "0.1,0.10000001"], "--heights 0.1 and 0.10000001"),
    ):
        assert run([*base, "--backend", "serial", "--no-maps", *args]) == EXIT_BAD_INPUT
        err = " ".join(capsys.readouterr().err.split())
        assert needle in err and "same run in results.csv" in err, err
    assert not out.exists()


# ---------------------------------------------------------------------- lock and resume


def _hold_lock(folder, ready, release):
    from irmt.reach import _StudyLock

    with _StudyLock(folder):
        ready.set()
        release.wait(30)


def test_second_writer_refuses(tmp_path):
    ctx = mp.get_context("fork")
    ready, release = ctx.Event(), ctx.Event()
    holder = ctx.Process(target=_hold_lock, args=(tmp_path, ready, release))
    holder.start()
    try:
        assert ready.wait(30)
        with pytest.raises(StudyLockError, match=rf"pid {holder.pid}"):
            study(GRID, tmp_path, run_fn=stub, backend="serial", maps=False)
        assert not (tmp_path / "results.csv").exists()
    finally:
        release.set()
        holder.join(30)
    res = study(GRID, tmp_path, run_fn=stub, backend="serial", maps=False)  # free again
    assert res.ran == 6


def test_resume_with_other_settings_is_refused(tmp_path):
    study(GRID, tmp_path, run_fn=Tuned(1.0), backend="serial", maps=False, threshold=0.1)
    meta = json.loads((tmp_path / "study.json").read_text())
    assert meta["settings"] == {"threshold": 0.1, "speed": 1.0}
    before = (tmp_path / "results.csv").read_text()
    with pytest.raises(StudySettingsError, match=r"--threshold = 0\.1, this call has 0\.2"):
        study(GRID, tmp_path, run_fn=Tuned(1.0), backend="serial", resume=True, threshold=0.2)
    with pytest.raises(StudySettingsError, match=r"--speed = 1\.0, this call has 0\.5"):
        study(GRID, tmp_path, run_fn=Tuned(0.5), backend="serial", resume=True, threshold=0.1)
    assert (tmp_path / "results.csv").read_text() == before
    same = study(GRID, tmp_path, run_fn=Tuned(1.0), backend="serial", resume=True, threshold=0.1)
    assert same.ran == 0 and len(same.rows) == 6


def test_runner_settings_cover_its_options():
    r = Runner(threshold=0.2, scene="camera", speed=0.5, rate_hz=50.0, geometry="none")
    assert r.settings() == {
        "threshold": 0.2,
        "scene": "camera",
        "speed": 0.5,
        "rate_hz": 50.0,
        "geometry": "none",
    }


def test_resume_refuses_a_changed_urdf(tmp_path):
    urdf = tmp_path / "arm.urdf"
    shutil.copy(builtin_arms()["so101"].urdf, urdf)
    grid = StudyGrid.build([str(urdf)], ["take cup"], [0.2], points=[4])
    study(grid, tmp_path / "s", run_fn=stub, backend="serial", maps=False)
    urdf.write_text(urdf.read_text().replace("<robot", "<!-- edited -->\n<robot", 1))
    with pytest.raises(StudySettingsError, match="arm.urdf changed"):
        study(grid, tmp_path / "s", run_fn=stub, backend="serial", maps=False, resume=True)


def test_smaller_grid_on_resume_keeps_earlier_sections(tmp_path):
    big = StudyGrid.build(["panda", "ur5"], ["pull open drawer", "take cup"], [0.3, 0.9])
    study(big, tmp_path, run_fn=stub, backend="serial", maps=False)
    small = StudyGrid.build(["ur5"], ["take cup"], [0.3, 0.5])
    res = study(small, tmp_path, run_fn=stub, backend="serial", maps=False, resume=True)
    assert res.ran == 4 and len(res.rows) == 8  # the grid's rows; the new distance ran
    text = (tmp_path / "summary.md").read_text()
    assert "## panda" in text and "## ur5" in text
    assert text.count("| 90 cm |") == 4  # both robots, in the table and the reasons table
    meta = json.loads((tmp_path / "study.json").read_text())
    assert meta["grid"]["robots"] == ["panda", "ur5"]
    assert meta["grid"]["distances"] == [0.3, 0.9, 0.5]
    assert len(meta["grids"]) == 2
    assert len(read_results(tmp_path / "results.csv")) == 36


# ------------------------------------------------------------------- columns and summary


def test_results_columns_say_what_they_mean(tmp_path):
    res = study(GRID, tmp_path, run_fn=stub, backend="serial", maps=False)
    rows = {(r["distance"], r["points"]): r for r in read_results(tmp_path / "results.csv")}
    raised = rows[(0.5, 4)]
    assert raised["status"] == "error" and not raised["ran_without_error"]
    assert not raised["planned"] and not raised["task_success"]
    failed = rows[(0.9, 32)]  # ran, did not plan: status says "ok", the new names do not lie
    assert failed["status"] == "ok" and failed["ran_without_error"]
    assert not failed["planned"] and not failed["success"] and not failed["task_success"]
    unfaithful = rows[(0.3, 4)]
    assert unfaithful["planned"] and not unfaithful["task_success"]
    assert all(r["planned"] == r["success"] for r in res.rows)
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    assert header == list(COLUMNS) and {"ran_without_error", "planned"} <= set(header)


def test_results_written_before_the_new_columns_still_resume(tmp_path):
    old_cols = [c for c in COLUMNS if c not in ("ran_without_error", "planned")]
    spec = GRID.specs()[0]
    row = complete_row(spec, stub(spec))
    line = format_row(row).rstrip("\n").split(",")
    old_line = [v for c, v in zip(COLUMNS, line, strict=True) if c in old_cols]
    path = tmp_path / "results.csv"
    path.write_text(",".join(old_cols) + "\n" + ",".join(old_line) + "\n")
    rows = read_results(path)
    assert rows[0]["planned"] is True and rows[0]["ran_without_error"] is True
    with ResultsLog(path, resume=True) as log:
        assert len(log.rows) == 1
    assert path.read_text().splitlines()[0] == ",".join(COLUMNS)  # upgraded once
    path.write_text("id,colour\nx,red\n")
    with pytest.raises(Exception, match="unknown: colour"):
        read_results(path)


def test_summary_counts_points_reasons_and_names_robots(tmp_path):
    urdf = tmp_path / "model.urdf"
    text = builtin_arms()["so101"].urdf.read_text()
    urdf.write_text(text)
    robot_name = text.split("<robot", 1)[1].split('name="', 1)[1].split('"', 1)[0]
    grid = StudyGrid.build(
        ["panda", str(urdf)], ["pull open drawer"], [0.3, 0.5, 0.9], points=[32, 4]
    )
    res = study(grid, tmp_path / "s", run_fn=stub, backend="serial", maps=False)
    md = res.summary
    assert "| Distance | Motion | Object | 32 points | 4 points | Avg. task success (%) |" in md
    assert f"## {robot_name}[^1]" in md and f"## {tmp_path}" not in md
    assert f"[^1]: {robot_name}: URDF `{urdf}`" in md
    # each cell's reasons: 30 cm 4 points planned but unfaithful, 50 cm 4 points raised,
    # 90 cm joint_limit in both columns
    assert "| 30 cm | pull open | drawer | all succeeded | unfaithful 1 |" in md
    assert "| 50 cm | pull open | drawer | all succeeded | error 1 |" in md
    assert "| 90 cm | pull open | drawer | joint_limit 1 | joint_limit 1 |" in md


def test_summary_escapes_table_breaking_text():
    row = complete_row(GRID.specs()[0], stub(GRID.specs()[0]))
    row["robot"] = "evil|robot\n## injected"
    md = summary_markdown([row])
    assert "## evil robot ## injected" in md and "\n## injected" not in md


@pytest.mark.slow
def test_cli_resume_with_other_settings_exits_2(tmp_path, capsys):
    out = tmp_path / "s"
    base = ["reach", "--robot", "so101", "--command", "take cup", "--distances", "0.2"]
    base += ["--points", "4", "--backend", "serial", "--no-maps", "--out", str(out)]
    assert run([*base, "--threshold", "0.1"]) == 0
    before = (out / "results.csv").read_bytes()
    printed = capsys.readouterr().out
    assert "study: 1 runs in the grid, 1 to run" in printed  # the count, before starting
    assert printed.index("study: 1 runs") < printed.index("results:")
    assert run([*base, "--threshold", "0.2", "--resume"]) == EXIT_BAD_INPUT
    err = " ".join(capsys.readouterr().err.split())
    assert "--threshold = 0.1, this call has 0.2" in err
    assert run([*base, "--threshold", "0.1", "--scene", "camera", "--resume"]) == EXIT_BAD_INPUT
    assert "--scene = 'placement', this call has 'camera'" in " ".join(
        capsys.readouterr().err.split()
    )
    assert (out / "results.csv").read_bytes() == before
    assert run([*base, "--threshold", "0.1", "--resume"]) == 0


def test_study_folder_that_cannot_be_one(tmp_path):
    from retarget.planfile.writer import OutputPathError

    f = tmp_path / "file"
    f.write_text("keep")
    for out, needle in ((f, "is a file"), (f / "sub", "lies under"), ("/proc/x", "/proc")):
        with pytest.raises(OutputPathError, match=needle):
            study(GRID, out, run_fn=stub, backend="serial", maps=False)
    assert f.read_text() == "keep"
