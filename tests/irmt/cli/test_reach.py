"""``irmt reach``: a small study end to end, resume, and errors that name the fix."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from irmt.cli import app
from irmt.reach import read_results

runner = CliRunner()


@pytest.mark.slow
def test_reach_writes_results_summary_and_maps_and_resumes(tmp_path):
    out = tmp_path / "study"
    base = [
        "reach",
        "--robot",
        "ur5",
        "--command",
        "shake bottle",
        "--distances",
        "0.6",
        "--backend",
        "serial",
        "--out",
        str(out),
    ]
    res = runner.invoke(app, [*base, "--points", "32,4"])
    assert res.exit_code == 0, res.output
    assert "2 runs" in res.output and "1 task-successful" in res.output
    rows = read_results(out / "results.csv")
    assert sorted(r["points"] for r in rows) == [4, 32]
    assert (out / "summary.md").read_text().count(
        "| 60 cm | shake | bottle | 1/1 | 0/1 | 50.0 |"
    ) == 1
    assert (out / "reach_ur5_shake-bottle.png").stat().st_size > 10_000

    again = runner.invoke(app, [*base, "--points", "32,4"])
    assert again.exit_code == 2 and "--resume" in again.output

    more = runner.invoke(app, [*base, "--points", "32,16,8,4", "--resume", "--no-maps"])
    assert more.exit_code == 0, more.output
    assert "resuming: 2 runs" in more.output and "4 runs (2 now" in more.output
    rows = read_results(out / "results.csv")
    assert len(rows) == 4 and len({r["id"] for r in rows}) == 4


def test_reach_bad_input_names_it(tmp_path):
    res = runner.invoke(
        app, ["reach", "--robot", "nope", "--command", "take cup", "--out", str(tmp_path)]
    )
    assert res.exit_code == 2 and "--robot 'nope'" in res.output
    res = runner.invoke(
        app,
        [
            "reach",
            "--robot",
            "ur5",
            "--command",
            "take cup",
            "--distances",
            "1:0:1",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 2 and "start:stop:step" in res.output
    res = runner.invoke(app, ["reach", "--robot", "ur5", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "--command" in res.output


def test_reach_bad_range_names_its_flag(tmp_path):
    # before: "' , ' gives no finite values", not saying whether --distances or --heights
    base = ["reach", "--robot", "ur5", "--command", "take cup", "--out", str(tmp_path / "o")]
    for flag, text in (("--distances", " , "), ("--heights", "1:0:1"), ("--heights", "abc")):
        res = runner.invoke(app, [*base, flag, text])
        assert res.exit_code == 2 and f"{flag}: " in res.output and repr(text) in res.output
    assert not (tmp_path / "o").exists()


def test_reach_bad_threshold_and_scene_name_the_flag(tmp_path):
    # before: "study(threshold=...): expected a positive number" and "scene='bogus'": the
    # library's argument names, not the flags
    base = ["reach", "--robot", "ur5", "--command", "take cup", "--out", str(tmp_path / "o")]
    for args, needle in (
        (["--threshold", "nan"], "--threshold nan"),
        (["--threshold", "-1"], "--threshold -1.0"),
        (["--threshold", "0"], "--threshold 0.0"),
        (["--scene", "bogus"], "--scene 'bogus': choose one of"),
    ):
        res = runner.invoke(app, [*base, *args])
        assert res.exit_code == 2 and needle in res.output, res.output
    assert not (tmp_path / "o").exists()
