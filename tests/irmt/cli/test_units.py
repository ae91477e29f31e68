"""Angles on the command line: degrees unless told otherwise, the same bearing unit in
``irmt plan`` and ``irmt reach``, and a bad bearing is bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from irmt.cli import app
from irmt.cli._units import AngleInputError, parse_angle, parse_angles
from irmt.reach import read_results

runner = CliRunner()


@pytest.mark.parametrize(
    "text,rad",
    [
        ("30", math.radians(30)),
        ("30deg", math.radians(30)),
        ("30°", math.radians(30)),
        ("0.5rad", 0.5),
        (" -45 DEG ", math.radians(-45)),
    ],
)
def test_one_angle_reads_degrees_unless_told(text, rad):
    assert parse_angle(text) == pytest.approx(rad, abs=1e-12)


def test_angle_lists_read_degrees_unless_told():
    assert parse_angles("-30:30:15") == pytest.approx(np.radians([-30, -15, 0, 15, 30]))
    assert parse_angles("0,0.5rad") == pytest.approx([0.0, 0.5])
    assert parse_angles("30") == pytest.approx([math.radians(30)])
    with pytest.raises(AngleInputError, match="--bearings '30grad'.*degrees"):
        parse_angles("30grad")
    with pytest.raises(AngleInputError, match="--bearing 'north'"):
        parse_angle("north")


def test_plan_and_reach_place_a_30_degree_object_at_the_same_start(tmp_path):
    """The same object at 30° through plan (--bearing 30) and reach (--bearings 30): the same
    start point, at 30° from the base x axis (not 30 rad = 278.9°)."""
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--distance",
            "0.5",
            "--bearing",
            "30",
            "--out",
            str(tmp_path / "p"),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    start_plan = np.asarray(json.loads((tmp_path / "p" / "plan.json").read_text())["start_point"])
    res = runner.invoke(
        app,
        [
            "reach",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--distances",
            "0.5",
            "--bearings",
            "30",
            "--points",
            "32",
            "--backend",
            "serial",
            "--no-maps",
            "--out",
            str(tmp_path / "r"),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    (row,) = read_results(tmp_path / "r" / "results.csv")
    start_reach = np.array([row["start_x"], row["start_y"], row["start_z"]])
    np.testing.assert_allclose(start_reach, start_plan, atol=1e-9)
    angle = math.degrees(math.atan2(start_plan[1], start_plan[0]))
    assert angle == pytest.approx(30.0, abs=1e-6)
    # the suffixes mean the same object
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--distance",
            "0.5",
            "--bearing",
            f"{math.radians(30)}rad",
            "--out",
            str(tmp_path / "q"),
        ],
    )
    start_rad = np.asarray(json.loads((tmp_path / "q" / "plan.json").read_text())["start_point"])
    np.testing.assert_allclose(start_rad, start_plan, atol=1e-9)


def test_bad_bearing_is_bad_input(tmp_path):
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--bearing",
            "north",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 2 and "--bearing 'north'" in res.output
    assert not (tmp_path / "plan.json").exists()
