"""The viewer's page in headless Chromium: the floor lies under the robot, side-by-side arms do
not overlap and are labelled with their result, and the drawer is open in the last frame. Plus
the page's pieces without a browser (fixture drawing and its animation)."""

from __future__ import annotations

import numpy as np
import pytest

from irmt.viz.compare import lane_label
from irmt.viz.fixture import fixture_frames, plan_fixture, task_values
from irmt.viz.planio import read_plan
from irmt.viz.scene import add_plan
from irmt.viz.static import recording_visualizer, write_html
from robots import load_robot
from tests.irmt.viz.test_browser import SIZE, Browser, _chromium, changed

TOTAL = SIZE[0] * SIZE[1]


def _planned(name: str, command: str = "pull open drawer", distance: float = 0.6) -> dict:
    from predictor.templates import template_prediction
    from retarget.plan.pipeline import Placement, plan_interaction

    plan = plan_interaction(load_robot(name), template_prediction(command), Placement(distance))
    return plan.to_json()


@pytest.fixture(scope="module")
def panda_plan():
    plan = _planned("panda")
    assert plan["success"] and plan.get("fixture"), plan.get("failure")
    return plan


# ------------------------------------------------------------------ without a browser


def test_drawer_follows_the_hand_and_stays_open(panda_plan):
    vis = recording_visualizer()
    scene = add_plan(vis, read_plan(panda_plan))
    fx = scene.fixture
    assert fx.kind == "drawer_cabinet" and fx.task_joint
    drawer = fx.task_body().name
    frames = scene.fixture_frames
    assert len(frames) == len(scene.motion.t)
    x = np.array([f[drawer][:3, 3] for f in frames])
    # the pull of the template is 25 cm towards the robot: the drawer comes out by as much
    pull = -np.asarray(panda_plan["prediction"]["trajectory"])[-1, 0]
    assert pull > 0.2
    travel = np.linalg.norm(x[-1] - x[0])
    assert travel == pytest.approx(pull, abs=0.01)
    assert np.linalg.norm(x[-1, :2]) < np.linalg.norm(x[0, :2])  # out towards the robot base
    # the tool stays on the handle while it pulls: grasp point and tool within 2 cm then
    values = task_values(fx, scene.executed)
    moving = np.flatnonzero(np.diff(values) > 1e-6)
    assert moving.size > 5
    for k in moving + 1:
        gap = np.linalg.norm(scene.executed[k] - fx.grasp_point({fx.task_joint: values[k]}))
        assert gap < 0.03


def test_given_joint_values_drive_the_fixture(panda_plan):
    """A physics replay passes recorded joint values: (times, values) resampled onto frames."""
    fx = plan_fixture(panda_plan)
    poses = [np.eye(4)] * 5  # the tool never comes near: derived values would stay closed
    t = np.linspace(0.0, 1.0, 5)
    frames = fixture_frames(fx, poses, times=t, fixture_q=(np.array([0.0, 1.0]), [0.0, 0.2]))
    drawer = fx.task_body().name
    x = np.array([f[drawer][:3, 3] for f in frames])
    np.testing.assert_allclose(np.linalg.norm(x - x[0], axis=1), 0.2 * t, atol=1e-9)
    with pytest.raises(ValueError, match="3 values for 5"):
        fixture_frames(fx, poses, fixture_q=np.zeros(3))


def test_lane_labels_name_robot_and_result():
    assert lane_label({"robot": "panda", "success": True}) == "panda: success"
    failed = {
        "robot": "ur5",
        "success": False,
        "failure": {"waypoint": 15, "reason": "joint_limit"},
    }
    assert lane_label(failed) == "ur5: joint_limit at 15"


# ------------------------------------------------------------------ in a browser


@pytest.fixture(scope="module")
def browser():
    exe = _chromium()
    if exe is None:
        pytest.skip("no Chromium: install Debian's package (apt-get install -y chromium)")
    b = Browser(exe)
    yield b
    b.close()


@pytest.mark.slow
@pytest.mark.browser
def test_plan_page_floor_under_robot_and_drawer_open_at_the_end(browser, panda_plan, tmp_path):
    page = write_html(tmp_path / "plan.html", panda_plan)
    root = "meshcat/plans/0_panda"
    end = panda_plan["trajectory"]["t"][-1]
    full = browser.shot(page, "t=0&ui=0", tmp_path / "full.png")
    no_robot = browser.shot(page, f"t=0&ui=0&hide={root}/robot", tmp_path / "no_robot.png")
    bare = browser.shot(page, "t=0&ui=0&hide=meshcat/plans", tmp_path / "bare.png")
    sky = browser.shot(page, "t=0&ui=0&hide=meshcat/plans,meshcat/floor", tmp_path / "sky.png")
    robot = changed(full, no_robot)
    floor = changed(bare, sky)
    assert robot.sum() > 0.01 * TOTAL and floor.sum() > 0.3 * TOTAL
    # The floor fills the bottom of the view (seen from above): most of the lowest rows.
    assert floor[-SIZE[1] // 10 :].mean() > 0.6
    # Under the robot, in every column it covers, lies floor (not sky): the grid's pixels
    # lie under the robot's.
    cols = np.flatnonzero(robot.any(axis=0))
    under = [floor[np.flatnonzero(robot[:, c]).max() + 1 :, c].mean() > 0.5 for c in cols]
    assert np.mean(under) > 0.95
    # The drawer: drawn closed at the start, out towards the robot (left of the view) at the end.
    drawer = f"{root}/fixture/{plan_fixture(panda_plan).task_body().name}"
    no_drawer = browser.shot(page, f"t=0&ui=0&hide={drawer}", tmp_path / "nd0.png")
    at_end = browser.shot(page, f"t={end:.3f}&ui=0", tmp_path / "end.png")
    no_drawer_end = browser.shot(page, f"t={end:.3f}&ui=0&hide={drawer}", tmp_path / "nd1.png")
    d0, d1 = changed(full, no_drawer), changed(at_end, no_drawer_end)
    assert d0.sum() > 0.0005 * TOTAL and d1.sum() > d0.sum() * 1.5  # its sides show when out
    base_col = np.flatnonzero(robot.any(axis=0)).mean()
    c0, c1 = np.flatnonzero(d0.any(axis=0)).mean(), np.flatnonzero(d1.any(axis=0)).mean()
    assert abs(c1 - base_col) < abs(c0 - base_col) - 10  # [px] nearer the robot


@pytest.mark.slow
@pytest.mark.browser
def test_side_by_side_arms_do_not_overlap(browser, panda_plan, tmp_path):
    plans = [panda_plan, _planned("ur5")]
    page = write_html(tmp_path / "two.html", plans)
    full = browser.shot(page, "t=0&ui=0", tmp_path / "two.png")
    masks = []
    for root in ("0_panda", "1_ur5"):
        without = browser.shot(
            page, f"t=0&ui=0&hide=meshcat/plans/{root}/robot", tmp_path / f"no_{root}.png"
        )
        masks.append(changed(full, without))
    a, b = masks
    assert a.sum() > 0.003 * TOTAL and b.sum() > 0.003 * TOTAL
    # hiding one arm never uncovers the other: no pixel is both arms'
    assert (a & b).sum() < 0.01 * min(a.sum(), b.sum())
    # and their boxes on the screen are apart
    ra, rb = np.flatnonzero(a.any(axis=1)), np.flatnonzero(b.any(axis=1))
    ca, cb = np.flatnonzero(a.any(axis=0)), np.flatnonzero(b.any(axis=0))
    apart_rows = ra.max() < rb.min() or rb.max() < ra.min()
    apart_cols = ca.max() < cb.min() or cb.max() < ca.min()
    assert apart_rows or apart_cols


@pytest.mark.slow
def test_door_swings_and_cup_rides_with_the_hand():
    door = add_plan(recording_visualizer(), read_plan(_planned("panda", "revolute open cupboard")))
    assert door.fixture.kind == "door_cupboard"
    values = task_values(door.fixture, door.executed)
    assert values[0] == 0.0 and values[-1] == pytest.approx(np.pi / 2, abs=0.05)  # 90° open
    assert np.all(np.diff(values) >= -0.01)  # it opens (the hand's own jitter at the grasp)
    hinge = door.fixture.task_body().name
    r0, r1 = door.fixture_frames[0][hinge][:3, :3], door.fixture_frames[-1][hinge][:3, :3]
    turned = np.degrees(np.arccos(np.clip((np.trace(r0.T @ r1) - 1) / 2, -1, 1)))
    assert turned == pytest.approx(np.degrees(values[-1]), abs=0.5)
    cup = add_plan(recording_visualizer(), read_plan(_planned("panda", "take cup")))
    assert cup.fixture.kind == "cup"
    (body,) = cup.fixture_frames[0]
    z = np.array([f[body][2, 3] for f in cup.fixture_frames])
    lift = np.asarray(cup.plan["prediction"]["trajectory"])[:, 2].max()
    assert z[-1] - z[0] == pytest.approx(lift, abs=0.01)  # lifted with the hand
