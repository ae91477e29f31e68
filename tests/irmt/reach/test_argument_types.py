"""study() and StudyGrid.build given wrong types: a PlanningError naming the argument (never a
foreign TypeError / AttributeError), and nothing written."""

from __future__ import annotations

import pytest

from irmt.reach import StudyGrid, study
from retarget.errors import PlanningError


def _raises(call, error, needle):
    with pytest.raises(error) as info:
        call()
    assert needle in str(info.value), str(info.value)
    return info.value


def test_study_and_grid_types(tmp_path):
    grid = StudyGrid.build(["panda"], ["take cup"], [0.5], points=[4])
    _raises(lambda: study(None), PlanningError, "study(grid=...)")
    _raises(lambda: study(grid.to_json()), PlanningError, "StudyGrid")
    _raises(lambda: study(grid, 5), PlanningError, "study(out=...)")
    _raises(lambda: study(grid, tmp_path, run_fn="x"), PlanningError, "study(run_fn=...)")
    _raises(lambda: study(grid, threshold="0.1"), PlanningError, "study(threshold=...)")
    _raises(lambda: study(grid, resume="yes"), PlanningError, "study(resume=...)")
    _raises(lambda: StudyGrid.build("panda", ["take cup"]), PlanningError, "write ['panda']")
    _raises(lambda: StudyGrid.build(["panda"], ["take cup"], "0.6"), PlanningError, "distances")
    _raises(lambda: StudyGrid.build(["panda"], ["take cup"], ["0.6"]), PlanningError, "numbers")
    _raises(lambda: StudyGrid.build([None], ["take cup"]), PlanningError, "--robot None")
    assert not list(tmp_path.iterdir())  # nothing written by a refused call
