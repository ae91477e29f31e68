"""PNG plots of a plan and ``write_plan_outputs`` (no display needed)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from irmt.viz import PlanInputError, write_plan_outputs
from irmt.viz.plots import plot_heatmap, plot_joints, plot_plan, plot_waypoints
from irmt.viz.synthetic import synthetic_plan
from predictor.region import region_box, region_centre
from robots import load_robot


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5", geometry="none")


@pytest.fixture(scope="module")
def ur5_plan(ur5):
    return synthetic_plan(ur5, fail_at=12)


def _heatmap_prediction(plan):
    yy, xx = np.mgrid[0:56, 0:56]
    heat = np.exp(-((xx - 30.0) ** 2 + (yy - 20.0) ** 2) / 40.0)
    return {
        "schema": "irmt.prediction/1",
        "command": plan["command"],
        "trajectory": [[0.0, 0.0, 0.0]] * 31,
        "heatmap": heat.tolist(),
        "crop_box": [200.0, 100.0, 424.0, 324.0],
        "image_size": [640, 480],
        "source": "test",
    }


def _png(path):
    with Image.open(path) as im:
        return im.size


@pytest.mark.slow
def test_plotted_limits_are_the_robots(tmp_path, ur5, ur5_plan):
    info = plot_joints(ur5_plan, tmp_path / "joints.png")
    w, h = _png(info["path"])
    assert w == 1200 and h > 900
    lo, hi = ur5.angle_limits()
    assert info["joints"] == list(ur5.joint_names)
    for j, name in enumerate(ur5.joint_names):
        drawn = info["limits"][name]
        assert drawn["q_min"] == pytest.approx(lo[j]) and drawn["q_max"] == pytest.approx(hi[j])
        assert drawn["v_max"] == pytest.approx(ur5.v_max[j]) == -drawn["v_min"]
        assert drawn["a_max"] == pytest.approx(ur5.a_max[j]) == -drawn["a_min"]


@pytest.mark.slow
def test_limits_from_the_robot_when_the_plan_has_none(tmp_path):
    kinova = load_robot("kinova", geometry="none")
    plan = synthetic_plan(kinova)
    plan["limits"] = None
    info = plot_joints(plan, tmp_path / "j.png", robot=kinova)
    for j, name in enumerate(kinova.joint_names):
        drawn = info["limits"][name]
        assert drawn["v_max"] == pytest.approx(kinova.v_max[j])
        assert drawn["a_max"] == pytest.approx(kinova.a_max[j])
        # continuous joints have no position limit line
        assert ("q_min" in drawn) == bool(kinova.has_position_limit[j])


def test_waypoint_plot_marks_the_failure(tmp_path, ur5_plan):
    info = plot_waypoints(ur5_plan, tmp_path / "w.png")
    assert _png(info["path"]) == (900, 500)
    assert info["failed"] == 12
    d = ur5_plan["diagnostics"]
    assert info["position_error_mm"] == pytest.approx([1000 * x["position_error"] for x in d])
    assert info["manipulability"] == pytest.approx([x["manipulability"] for x in d])


def test_heatmap_plot_uses_the_region_functions(tmp_path, ur5_plan):
    plan = dict(ur5_plan, prediction=_heatmap_prediction(ur5_plan))
    heat = np.asarray(plan["prediction"]["heatmap"])
    img = np.full((480, 640, 3), 90, np.uint8)
    info = plot_heatmap(plan, tmp_path / "h.png", image=img)
    u0, v0, u1, v1 = region_box(heat)
    cu, cv = region_centre(heat)
    scale = 224 / 56  # crop side / heatmap side
    assert info["box"] == pytest.approx(
        (200 + u0 * scale, 100 + v0 * scale, 200 + (u1 + 1) * scale, 100 + (v1 + 1) * scale)
    )
    assert info["centre"] == pytest.approx(
        (200 + (cu + 0.5) * scale - 0.5, 100 + (cv + 0.5) * scale - 0.5)
    )
    assert info["centre"] == pytest.approx((321.5, 181.5))
    # No image: a neutral background of the prediction's image size.
    assert plot_heatmap(plan, tmp_path / "h2.png")["centre"] == pytest.approx((321.5, 181.5))
    assert plot_heatmap(ur5_plan, tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


def test_plan_without_trajectory_still_plots(tmp_path, ur5_plan):
    plan = dict(ur5_plan, trajectory=None)
    got = plot_plan(plan, tmp_path)
    assert got["joints"]["limits"] == {}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["joints.png", "waypoints.png"]


@pytest.mark.slow
def test_write_plan_outputs_writes_page_and_plots(tmp_path, ur5_plan, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)  # no display anywhere
    plan = dict(ur5_plan, prediction=_heatmap_prediction(ur5_plan))
    out = write_plan_outputs(plan, tmp_path / "demo")
    assert [p.name for p in out] == ["plan.html", "joints.png", "waypoints.png", "heatmap.png"]
    names = sorted(p.name for p in (tmp_path / "demo").iterdir())
    assert names == ["heatmap.png", "joints.png", "plan.html", "waypoints.png"]  # no temp files
    page = out[0].read_text()
    assert page.startswith("<!DOCTYPE html>") and "FAILED at waypoint 12" in page
    assert 0.8e6 < out[0].stat().st_size < 3.0e6
    assert all(p.stat().st_mode & 0o044 for p in out)  # readable by others, like open() gives
    only = write_plan_outputs(plan, tmp_path / "plots", html=False)
    assert [p.name for p in only] == ["joints.png", "waypoints.png", "heatmap.png"]
    with pytest.raises(PlanInputError):
        write_plan_outputs({"schema": "nope"}, tmp_path / "x")


@pytest.mark.slow
def test_outputs_of_a_real_plan(tmp_path):
    """The planner's own Plan (whatever it reached) goes through page and plots."""
    plan_mod = pytest.importorskip("retarget.plan.pipeline")
    templates = pytest.importorskip("predictor.templates")
    from retarget.place.scene import Scene

    plan = plan_mod.plan_interaction(
        load_robot("panda"),
        templates.template_prediction("pull open drawer"),
        Scene.standard(0.6),
        plan_mod.PlanOptions(),
    )
    out = write_plan_outputs(plan, tmp_path)
    assert [p.name for p in out][:3] == ["plan.html", "joints.png", "waypoints.png"]
    assert all(p.stat().st_size > 1000 for p in out)
