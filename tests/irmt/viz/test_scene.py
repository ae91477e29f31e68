"""The viewer's scene, animation and static page, built offline (no server, no browser)."""

from __future__ import annotations

import itertools
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from irmt.viz import PlanInputError, PlanRobotError
from irmt.viz.animation import animation_duration, plan_animation
from irmt.viz.camera import camera_view
from irmt.viz.compare import add_plans, lane_offsets, plan_caption
from irmt.viz.meshes import cluster_vertices
from irmt.viz.planio import load_plan_robot, plan_motion, read_plan
from irmt.viz.scene import add_plan, tube
from irmt.viz.static import RecordingWindow, plans_html, recording_visualizer
from irmt.viz.synthetic import synthetic_plan
from robots import erd_share, load_robot


@pytest.fixture(scope="module")
def panda_plan():
    return synthetic_plan(load_robot("panda", geometry="none"))


def _objects(vis) -> dict[str, dict]:
    """Recorded set_object commands by node path."""
    out = {}
    for cmd in vis.window.commands():
        d = umsgpack.unpackb(cmd)
        if d["type"] == "set_object":
            out[d["path"]] = d
    return out


# -- reading plans ---------------------------------------------------------------------------


def test_read_plan_rejects_bad_files(tmp_path, panda_plan):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(PlanInputError, match=r"bad\.json: not valid JSON \(line 1"):
        read_plan(bad)
    with pytest.raises(PlanInputError, match="cannot read the plan file"):
        read_plan(tmp_path / "missing.json")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema": "irmt.prediction/1"}))
    with pytest.raises(PlanInputError, match="schema is 'irmt.prediction/1'"):
        read_plan(other)
    broken = dict(panda_plan, trajectory={"t": [0.0, 1.0], "q": [[0.0] * 7]})
    with pytest.raises(PlanInputError, match="trajectory t has shape"):
        read_plan(broken)
    no_wp = {k: v for k, v in panda_plan.items() if k != "waypoints"}
    with pytest.raises(PlanInputError, match=r"missing key\(s\) \['waypoints'\]"):
        read_plan(no_wp)


def test_read_plan_accepts_objects_with_to_json(panda_plan):
    class FakePlan:
        def to_json(self):
            return panda_plan

    assert read_plan(FakePlan())["robot"] == "panda"


def test_unloadable_robot_names_the_robot(tmp_path, panda_plan):
    plan = dict(panda_plan, robot="nosuch", urdf=str(tmp_path / "nosuch.urdf"))
    with pytest.raises(PlanRobotError, match=r"robot 'nosuch'.*cannot be loaded: URDF not found"):
        load_plan_robot(read_plan(plan))


def _panda_copy(tmp_path: Path, *, visual: bool, collision: bool) -> Path:
    src = erd_share() / "panda_description" / "urdf" / "panda.urdf"
    text = src.read_text()
    if not visual:
        text = text.replace("meshes/visual/", "meshes/gone_visual/")
    if not collision:
        text = text.replace("meshes/collision/", "meshes/gone_collision/")
    out = tmp_path / "panda_broken.urdf"
    out.write_text(text)
    return out


@pytest.mark.parametrize(
    ("collision", "geometry", "warning"),
    [(True, "collision", "visual meshes missing"), (False, "shapes", "simple shapes")],
)
def test_missing_meshes_fall_back_with_a_warning(
    tmp_path, panda_plan, caplog, collision, geometry, warning
):
    urdf = _panda_copy(tmp_path, visual=False, collision=collision)
    plan = dict(
        panda_plan,
        robot="panda_broken",
        urdf=str(urdf),
        package_dirs=[str(erd_share().parents[1])],
    )
    vr = load_plan_robot(read_plan(plan))
    assert vr.geometry == geometry
    assert any(warning in w for w in vr.warnings)
    assert warning in caplog.text
    vis = recording_visualizer()
    scene = add_plan(vis, plan, view_robot=vr)
    robot_nodes = [p for p in _objects(vis) if "/robot/visuals/" in p]
    n_geoms = scene.visualizer.visual_model.ngeoms
    assert len(robot_nodes) == n_geoms > 0
    if geometry == "shapes":  # 7 joint spheres, 6 link cylinders (2 segments have length 0)
        assert n_geoms == 13


# -- the scene ---------------------------------------------------------------------------------


def test_scene_draws_every_part_once(panda_plan):
    vis = recording_visualizer()
    scene = add_plan(vis, panda_plan, root="plan")
    objs = _objects(vis)
    geoms = scene.visualizer.visual_model.ngeoms
    assert geoms == 11  # the Panda's visual meshes, each sent once
    assert len([p for p in objs if p.startswith("/meshcat/plan/robot/visuals/")]) == geoms
    assert not any("/collisions/" in p for p in objs)
    n = len(panda_plan["waypoints"])
    assert len([p for p in objs if "/waypoints/points/" in p]) == n == 17
    labels = sorted(int(p.rsplit("/", 1)[1]) for p in objs if "/waypoints/labels/" in p)
    assert labels == [0, 4, 8, 12, 16]
    for part in ("object/solid", "start", "waypoints/path", "executed"):
        assert f"/meshcat/plan/{part}" in objs
    # triads at pregrasp, grasp and a few more waypoints, each 3 axes
    triads = {p.split("/targets/")[1].split("/")[0] for p in objs if "/targets/" in p}
    assert triads == {"0", "1", "8", "16"}
    assert not any("/failure/" in p for p in objs)
    box = objs["/meshcat/plan/object/solid"]["object"]["geometries"][0]
    assert (box["width"], box["height"], box["depth"]) == (0.36, 0.45, 0.35)


def test_executed_path_is_the_forward_kinematics(panda_plan):
    vis = recording_visualizer()
    scene = add_plan(vis, panda_plan)
    robot = scene.robot
    t = np.asarray(panda_plan["trajectory"]["t"])
    assert scene.motion.duration == pytest.approx(t[-1])
    assert len(scene.executed) == len(scene.motion.t) == int(np.floor(t[-1] * 30)) + 2
    last = robot.tool_pose(robot.configuration(np.asarray(panda_plan["trajectory"]["q"][-1])))
    np.testing.assert_allclose(scene.executed[-1], last.translation, atol=1e-9)
    # The synthetic plan reaches every waypoint: the executed path ends on the last one.
    np.testing.assert_allclose(
        scene.executed[-1], panda_plan["waypoints"][-1]["position"], atol=1e-5
    )


def test_failing_waypoint_is_red_with_its_reason():
    plan = synthetic_plan(load_robot("ur5", geometry="none"), fail_at=12)
    vis = recording_visualizer()
    add_plan(vis, plan, root="p")
    objs = _objects(vis)
    marker = objs["/meshcat/p/failure/marker"]["object"]["materials"][0]
    assert marker["color"] == 0xDD1111
    label = objs["/meshcat/p/failure/label"]["object"]
    assert label["textures"][0]["text"] == "12: out_of_reach"
    unreached = objs["/meshcat/p/waypoints/points/13"]["object"]["materials"][0]
    assert unreached["color"] == 0x999999
    assert "FAILED at waypoint 12: out_of_reach" in plan_caption(plan)


def test_motion_resampling_keeps_timing(panda_plan):
    m = plan_motion(panda_plan, fps=20.0)
    traj = panda_plan["trajectory"]
    t, q = np.asarray(traj["t"]), np.asarray(traj["q"])
    assert m.t[0] == 0.0 and m.t[-1] == pytest.approx(t[-1])
    np.testing.assert_allclose(np.diff(m.t[:-1]), 0.05)
    np.testing.assert_allclose(m.angles[0], q[0], atol=1e-12)
    np.testing.assert_allclose(m.angles[-1], q[-1], atol=1e-12)
    # Hermite with the plan's velocities: between samples within a tiny error of the spline.
    mid = np.interp(1.0, t, q[:, 1])
    assert abs(np.interp(1.0, m.t, m.angles[:, 1]) - mid) < 1e-3
    assert plan_motion(dict(panda_plan, trajectory=None, q_waypoints=[])) is None


def test_animation_has_the_real_timing(panda_plan):
    vis = recording_visualizer()
    scene = add_plan(vis, panda_plan, fps=25.0)
    anim = plan_animation(scene)
    assert len(anim.clips) == 11  # one clip per geometry node
    assert animation_duration(anim) == pytest.approx(panda_plan["trajectory"]["t"][-1])
    clip = next(iter(anim.clips.values()))
    assert clip.fps == 25.0
    assert len(clip.tracks["position"].frames) == len(scene.motion.t)


def test_static_page_sends_meshes_once_and_stays_small(panda_plan):
    page, scenes = plans_html(panda_plan)
    size = len(page.encode())
    assert 1.0e6 < size < 3.5e6  # measured 2.57 MB: viewer JS 0.85 MB, meshes, animation
    cmds = re.findall(r'^"([A-Za-z0-9+/=]+)"', page, flags=re.M)
    kinds = [umsgpack.unpackb(__import__("base64").b64decode(c))["type"] for c in cmds]
    assert kinds.count("set_animation") == 1
    mesh_objects = [
        c for c in cmds if b"/robot/visuals/" in __import__("base64").b64decode(c)[:400]
    ]
    assert len(mesh_objects) >= 11
    # A longer trajectory grows only the animation (a few bytes per frame), not the meshes.
    slow = json.loads(json.dumps(panda_plan))
    slow["trajectory"]["t"] = [3 * x for x in slow["trajectory"]["t"]]
    slow["trajectory"]["qd"] = [[v / 3 for v in row] for row in slow["trajectory"]["qd"]]
    bigger, _ = plans_html(slow)
    per_frame = (len(bigger) - len(page)) / (2 * len(scenes[0].motion.t))
    assert per_frame < 11 * 200  # bytes per extra frame for 11 nodes


def test_compare_lanes_do_not_overlap():
    plans = [synthetic_plan(load_robot(n, geometry="none")) for n in ("panda", "ur5", "xarm7")]
    vis = recording_visualizer()
    scenes, target = add_plans(vis, plans)
    assert [s.root for s in scenes] == ["plans/0_panda", "plans/1_ur5", "plans/2_xarm7"]
    spans = sorted((s.world_bounds[0, 1], s.world_bounds[1, 1]) for s in scenes)
    for (_, hi0), (lo1, _) in itertools.pairwise(spans):
        assert hi0 < lo1  # separate lanes along y
    np.testing.assert_allclose(lane_offsets([1.0, 1.0], margin=0.0)[:, 1], [0.5, -0.5])
    lo = np.min([s.world_bounds[0] for s in scenes], axis=0)
    hi = np.max([s.world_bounds[1] for s in scenes], axis=0)
    np.testing.assert_allclose(target, (lo + hi) / 2)


def test_camera_sees_the_whole_box():
    bounds = np.array([[-0.2, -0.3, 0.0], [0.8, 0.3, 0.9]])
    pos, target = camera_view(bounds)
    corners = np.array(
        [[x, y, z] for x in bounds[:, 0] for y in bounds[:, 1] for z in bounds[:, 2]]
    )
    # the box, not its bounding sphere, fills the view (meshcat's 75° vertical
    # field; a 4:3 page or wider): every corner within the frustum, one near its edge
    forward = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(forward, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = corners - pos
    depth = v @ forward
    tv = np.tan(np.radians(37.5))
    vert, horiz = np.abs(v @ up) / depth, np.abs(v @ right) / depth
    assert np.all(depth > 0) and vert.max() <= tv and horiz.max() <= tv * 4 / 3
    assert max(vert.max() / tv, horiz.max() / (tv * 4 / 3)) > 0.85  # framed tightly
    assert pos[2] > target[2] and pos[1] < target[1]  # above, on the robot's right side


def test_geometry_helpers():
    rng = np.random.default_rng(0)
    v = rng.random((500, 3)) * 0.01  # a 1 cm cloud collapses on a 2 cm grid
    f = rng.integers(0, 500, (800, 3))
    c = np.ones((500, 3))
    v2, f2, c2 = cluster_vertices(v, f, c, 0.002)
    assert len(v2) < len(v) and f2.max() < len(v2) and c2.shape == v2.shape
    v3, f3, _ = cluster_vertices(v, f, c, 0.0)
    assert len(v3) == 500 and len(f3) == 800
    t = tube(np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0]]), 0.01, sides=6)
    assert t.vertices.shape == (18, 3) and t.faces.shape == (24, 3)
    np.testing.assert_allclose(np.linalg.norm(t.vertices[:6] - [0, 0, 0], axis=1), 0.01, rtol=1e-6)
    assert tube(np.zeros((3, 3)), 0.01) is None


def test_recording_window_follows_the_server_tree():
    w = RecordingWindow()
    vis = __import__("meshcat").Visualizer(window=w)
    g = __import__("meshcat.geometry", fromlist=["Box"])
    vis["a/b"].set_object(g.Box([1, 1, 1]))
    vis["a/b"].set_property("visible", False)
    vis["a/b"].set_object(g.Box([1, 2, 1]))  # replaces the object, clears properties
    vis["a/c"].set_object(g.Sphere(1))
    vis["a/c"].delete()
    kinds = [umsgpack.unpackb(c)["type"] for c in w.commands()]
    assert kinds == ["set_object"]
    assert shutil is not None
