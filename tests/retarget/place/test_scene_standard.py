"""The built-in scene and the start point: region centre → pixel → depth → base frame."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from predictor.camera.intrinsics import Intrinsics
from predictor.errors import EmptyHeatmapError
from predictor.region import square_crop
from retarget.errors import NoDepthAtStartError, SceneError
from retarget.place.scene import STANDARD_HEIGHT, Scene, look_at
from retarget.place.start import locate_start, start_point


@pytest.mark.parametrize("distance,bearing", [(0.6, 0.0), (0.8, 0.0), (0.6, 0.6), (0.8, -0.9)])
def test_optical_axis_hits_the_object_point(distance, bearing):
    scene = Scene.standard(distance, bearing=bearing)
    expected = [distance * np.cos(bearing), distance * np.sin(bearing), STANDARD_HEIGHT]
    np.testing.assert_allclose(scene.object_point, expected, atol=1e-15)
    cam = scene.intrinsics
    z = scene.camera_pose.actInv(scene.object_point)[2]
    through_centre = scene.camera_pose.act(cam.deproject([cam.cx, cam.cy], z))
    np.testing.assert_allclose(through_centre, scene.object_point, atol=1e-12)
    # The rendered depth is exact at pixel centres: deprojected, they lie on the face plane.
    u, v = 330, 250
    p = scene.camera_pose.act(cam.deproject([u, v], scene.depth[v, u]))
    forward = np.array([np.cos(bearing), np.sin(bearing), 0.0])
    assert abs(p @ forward - distance) < 1e-12


@pytest.mark.parametrize("distance,bearing", [(0.6, 0.0), (0.8, 0.4), (0.7, -0.5)])
def test_start_point_of_a_centred_heatmap_is_the_object_point(distance, bearing):
    scene = Scene.standard(distance, bearing=bearing)
    heatmap = np.ones((48, 64))  # covers the whole image: its box centre is the image centre
    sp = locate_start(scene, heatmap)
    np.testing.assert_allclose(sp.pixel, [319.5, 239.5])
    # The image centre falls between four pixels; the median window reads ±0.5 px off: < 1 mm.
    assert np.linalg.norm(sp.position - scene.object_point) < 1e-3
    np.testing.assert_allclose(start_point(scene, heatmap), sp.position)


def test_start_point_through_the_square_crop():
    scene = Scene.standard(0.6)
    assert scene.object_box is not None
    crop = square_crop(scene.object_box, (640, 480))
    # A heatmap of the crop at 1/8 resolution marking the cell over the image pixel (400, 200).
    side = int(crop.width)
    hm = np.zeros((side // 8, side // 8))
    cell = np.floor(crop.to_map([400.0, 200.0], hm.shape) + 0.5).astype(int)
    hm[cell[1], cell[0]] = 1.0
    sp = locate_start(scene, hm, crop)
    assert np.abs(sp.pixel - [400.0, 200.0]).max() <= side / hm.shape[0] / 2
    # The found point lies on the object's front face (x = 0.6 m for bearing 0).
    assert abs(sp.position[0] - 0.6) < 1e-3
    # Same through the crop's (x1, y1, x2, y2) tuple, as Prediction.crop_box holds it.
    np.testing.assert_allclose(start_point(scene, hm, crop.xyxy), sp.position)


def test_standard_scene_contents():
    scene = Scene.standard()
    assert scene.depth.shape == (480, 640) and scene.image.shape == (480, 640, 3)
    assert scene.intrinsics == Intrinsics.standard()
    assert not scene.depth.flags.writeable
    # Camera 0.1 m behind and 0.7 m above the base, looking down at the object.
    np.testing.assert_allclose(scene.camera_pose.translation, [-0.1, 0.0, 0.7])
    valid = scene.depth[scene.depth > 0]
    assert valid.size > 0.99 * scene.depth.size
    assert 0.5 < float(np.median(valid)) < 2.0


def test_invalid_depth_at_the_centre_and_empty_heatmap():
    scene = Scene.standard(0.6)
    depth = np.array(scene.depth)
    depth[230:250, 310:330] = 0.0
    holed = Scene(scene.intrinsics, scene.camera_pose, depth=depth)
    with pytest.raises(
        NoDepthAtStartError, match=r"5×5 window around the region centre at pixel \(319.5, 239.5\)"
    ):
        start_point(holed, np.ones((4, 4)))
    with pytest.raises(EmptyHeatmapError):
        start_point(scene, np.zeros((4, 4)))
    no_depth = Scene(scene.intrinsics, scene.camera_pose)
    with pytest.raises(NoDepthAtStartError, match="no depth image"):
        start_point(no_depth, np.ones((4, 4)))
    # A region in the crop's padding, outside the image.
    with pytest.raises(NoDepthAtStartError, match="outside the 640×480 image"):
        start_point(scene, np.ones((4, 4)), (-100, -100, -20, -20))


def test_wrist_camera_needs_the_wrist_pose():
    base = Scene.standard(0.6)
    wrist = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.4, 0.05, 0.5]))
    mount = wrist.actInv(base.camera_pose)  # the camera in the wrist frame
    scene = Scene(base.intrinsics, mount, depth=base.depth, mount="wrist", wrist_frame="panda_hand")
    heatmap = np.ones((8, 8))
    with pytest.raises(Exception, match="pass wrist_pose="):
        start_point(scene, heatmap)
    expected = start_point(base, heatmap)
    np.testing.assert_allclose(start_point(scene, heatmap, wrist_pose=wrist), expected, atol=1e-12)
    names = []

    def pose_of(name: str) -> pin.SE3:
        names.append(name)
        return wrist

    np.testing.assert_allclose(
        start_point(scene, heatmap, wrist_pose=pose_of), expected, atol=1e-12
    )
    assert names == ["panda_hand"]


def test_look_at():
    pose = look_at([0.0, 0.0, 1.0], [1.0, 0.0, 1.0])
    # Looking along base +x with z up: image right is base −y, image down is base −z.
    np.testing.assert_allclose(pose.rotation, [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-15)


def test_standard_scene_beyond_1000_m(tmp_path, capsys):
    # before: irmt demo --distance 1e300 failed with "look_at: the optical axis is parallel to
    # `up`; pick another up" (and a numpy overflow warning), naming neither distance nor unit
    from irmt.cli import run

    with pytest.raises(SceneError, match="distance=1e\\+300 m, .*more than 1000 m"):
        Scene.standard(1e300)
    with pytest.raises(SceneError, match="height=-5000 m: more than 1000 m"):
        Scene.standard(0.6, height=-5000.0)
    out = tmp_path / "demo"
    assert run(["demo", "--out", str(out), "--distance", "1e300"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "distance=1e+300 m" in err and "parallel" not in err and not out.exists()
