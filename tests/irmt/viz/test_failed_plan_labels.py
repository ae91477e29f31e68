"""A failed plan's plots and page say FAILED (reason and waypoint); a successful plan's plots
label what they show."""

from __future__ import annotations

import json

import pytest

from irmt.viz.plots import plot_plan
from tests.irmt.cli.test_failed_plan_outputs import _plan


@pytest.mark.slow
def test_plots_of_a_failed_plan_say_so(tmp_path):
    _plan(tmp_path / "f", 0.95)
    failed = json.loads((tmp_path / "f" / "plan.json").read_text())
    got = plot_plan(failed, tmp_path / "f")
    assert set(got) >= {"joints", "waypoints", "heatmap"}
    f = failed["failure"]
    for name, info in got.items():
        assert info["title"].startswith(f"FAILED ({f['reason']} at waypoint {f['waypoint']})"), name
    _plan(tmp_path / "s", 0.6)
    ok = plot_plan(json.loads((tmp_path / "s" / "plan.json").read_text()), tmp_path / "s")
    assert not any("FAILED" in info["title"] for info in ok.values())
    assert "1 mm" in ok["waypoints"]["legend"]
    assert {"region box", "region centre"} <= set(ok["heatmap"]["legend"])


def test_a_failed_plan_page_says_failed(tmp_path):
    from irmt.viz.static import plans_html

    _plan(tmp_path, 0.95)
    failed = json.loads((tmp_path / "plan.json").read_text())
    page, _ = plans_html(failed)
    assert "<title>irmt: panda FAILED</title>" in page
    assert f"FAILED at waypoint {failed['failure']['waypoint']}" in page
