"""The study grid: ranges, normalisation, stable ids."""

from __future__ import annotations

import math

import pytest

from irmt.reach import TABLE_VII_COMMANDS, ReachSpecError, RunSpec, StudyGrid, parse_range
from irmt.reach.spec import parse_points
from retarget.place.scene import STANDARD_HEIGHT


def test_range_inclusive_and_normalised():
    d = parse_range("0.3:1.0:0.05")
    assert len(d) == 15 and d[0] == 0.3 and d[-1] == 1.0
    assert d[2] == 0.4  # not 0.39999999999999997
    assert parse_range("0.6,0.8") == (0.6, 0.8)
    assert parse_range("0.6") == (0.6,)
    b = parse_range("-30:30:15deg", angle=True)
    assert len(b) == 5 and math.isclose(b[0], -math.pi / 6, abs_tol=1e-9) and b[2] == 0.0


@pytest.mark.parametrize("bad", ["0.3:0.1:0.05", "0.3:1.0:0", "a:b:c", "1:2", "", "0.3:1.0:-1"])
def test_bad_range_names_the_text(bad):
    with pytest.raises(ReachSpecError, match="start:stop:step|no finite|values"):
        parse_range(bad)


def test_points():
    assert parse_points("32,16,8,4") == (32, 16, 8, 4)
    assert parse_points([4, 4, 8]) == (4, 8)
    with pytest.raises(ReachSpecError, match="32, 16, 8, 4"):
        parse_points("5")


def test_table_vii_grid_is_840_runs_with_unique_stable_ids():
    grid = StudyGrid.build(["panda", "ur5"], TABLE_VII_COMMANDS, parse_range("0.3:1.0:0.05"))
    assert grid.heights == (STANDARD_HEIGHT,)
    grid = StudyGrid.build(
        ["panda", "ur5"], TABLE_VII_COMMANDS, parse_range("0.3:1.0:0.05"), heights=[0.3]
    )
    specs = grid.specs()
    assert len(grid) == len(specs) == 840
    ids = [s.id for s in specs]
    assert len(set(ids)) == 840
    again = StudyGrid.build(
        ["panda", "ur5"], list(TABLE_VII_COMMANDS), [0.3 + 0.05 * k for k in range(15)], [0.3]
    )
    assert [s.id for s in again.specs()] == ids
    assert specs[0].id == "panda/pull-open-drawer/d0.3000/h0.3000/b+0.0000/n32"
    assert specs[-1] == RunSpec("ur5", "shake bottle", 1.0, 0.3, 0.0, 4)


def test_commands_are_canonicalised():
    grid = StudyGrid.build(["panda"], ["pull open drawer", "pull open drawer"], [0.6])
    assert grid.commands == ("pull open drawer",)
    with pytest.raises(ReachSpecError, match="--command 'fly away'"):
        StudyGrid.build(["panda"], ["fly away"], [0.6])
    with pytest.raises(ReachSpecError, match="robot"):
        StudyGrid.build([], ["take cup"], [0.6])
    with pytest.raises(ReachSpecError, match="distances"):
        StudyGrid.build(["panda"], ["take cup"], [-0.2])


def test_prediction_file_adds_its_command(tmp_path):
    from predictor.templates import template_prediction

    path = template_prediction("shake bottle").save(tmp_path / "shake.json")
    grid = StudyGrid.build(
        ["panda"], ["take cup"], [0.6], heights=[0.3], points=[4], predictions=[path]
    )
    specs = grid.specs()
    assert [s.command for s in specs] == ["take cup", "shake bottle"]
    assert specs[0].prediction == "" and specs[1].prediction == str(path.resolve())
    assert specs[1].id.startswith("panda/shake-bottle/d0.6000/h0.3000/b+0.0000/n4/p")
