"""Recordings (PNG folder, .npz), hand boxes (CSV, JSON) and the hand-detector interface."""

from __future__ import annotations

import json

import numpy as np
import pytest

from predictor.camera.intrinsics import Intrinsics
from predictor.errors import (
    HandBoxesError,
    HandDetectorUnavailableError,
    IntrinsicsMismatchError,
    RecordingError,
)
from predictor.hands import (
    HandDetector,
    available_detectors,
    detect_hands,
    get_detector,
    register_detector,
)
from predictor.recordings import (
    HandBoxes,
    Recording,
    load_hand_boxes,
    load_recording,
    save_hand_boxes,
    save_recording,
)

CAM = Intrinsics(20.0, 21.0, 7.5, 5.5, 16, 12, "brown_conrady", (0.01, 0.0, 0.0, 0.0, 0.0))


def _rec(rng: np.random.Generator, color: bool = True) -> Recording:
    depth = rng.integers(0, 4000, size=(4, 12, 16), dtype=np.uint16)
    rgb = rng.integers(0, 255, size=(4, 12, 16, 3), dtype=np.uint8) if color else None
    pose = np.eye(4)
    pose[:3, 3] = [0.1, 0.0, 0.5]
    return Recording(
        depth=depth,
        depth_scale=0.000125,
        intrinsics=CAM,
        color=rgb,
        camera_pose=pose,
        timestamps=np.array([0.0, 0.03, 0.07, 0.1]),
    )


@pytest.mark.parametrize("form", ["folder", "rec.npz"])
def test_round_trip(tmp_path, form):
    rec = _rec(np.random.default_rng(0))
    path = save_recording(rec, tmp_path / form)
    back = load_recording(path)
    np.testing.assert_array_equal(back.depth, rec.depth)
    assert back.depth.dtype == np.uint16
    np.testing.assert_array_equal(back.color, rec.color)
    assert back.depth_scale == 0.000125
    assert back.intrinsics == CAM
    np.testing.assert_allclose(back.camera_pose, rec.camera_pose)
    np.testing.assert_allclose(back.timestamps, rec.timestamps)
    np.testing.assert_allclose(back.depth_metres(1), rec.depth[1] * 0.000125)


def test_folder_with_realsense_intrinsics_and_default_scale(tmp_path):
    from PIL import Image

    (tmp_path / "depth").mkdir()
    (tmp_path / "rgb").mkdir()
    for i in range(3):
        Image.fromarray(np.full((12, 16), 800 + i, np.uint16)).save(
            tmp_path / "depth" / f"{i:04d}.png"
        )
        Image.fromarray(np.zeros((12, 16, 3), np.uint8)).save(tmp_path / "rgb" / f"{i:04d}.png")
    intr = {
        "width": 16,
        "height": 12,
        "ppx": 7.5,
        "ppy": 5.5,
        "fx": 20,
        "fy": 20,
        "model": "None",
        "coeffs": [0] * 5,
    }
    (tmp_path / "intrinsics.json").write_text(json.dumps(intr))
    rec = load_recording(tmp_path)
    assert rec.n_frames == 3 and rec.color.shape == (3, 12, 16, 3)
    assert rec.depth_scale == 0.001 and rec.camera_pose is None
    assert rec.depth_metres(2)[0, 0] == pytest.approx(0.802)
    np.testing.assert_array_equal(rec.times, [0.0, 1.0, 2.0])


def test_bad_recordings(tmp_path):
    with pytest.raises(RecordingError, match="does not exist"):
        load_recording(tmp_path / "nope")
    with pytest.raises(RecordingError, match="no depth"):
        load_recording(tmp_path)
    rec = _rec(np.random.default_rng(1))
    folder = save_recording(rec, tmp_path / "r")
    (folder / "intrinsics.json").unlink()
    with pytest.raises(RecordingError, match="no intrinsics.json"):
        load_recording(folder)
    assert load_recording(folder, CAM).n_frames == 4  # given by the caller instead
    (folder / "color" / "000003.png").unlink()
    with pytest.raises(RecordingError, match="3 colour frames .* 4 depth frames"):
        load_recording(folder, CAM)
    with pytest.raises(
        IntrinsicsMismatchError, match="16×12 px but the intrinsics are for 640×480"
    ):
        Recording(depth=rec.depth, depth_scale=0.001, intrinsics=Intrinsics.standard())
    with pytest.raises(RecordingError, match="not a rigid transform"):
        Recording(depth=rec.depth, depth_scale=0.001, intrinsics=CAM, camera_pose=2 * np.eye(4))
    with pytest.raises(RecordingError, match="timestamps"):
        Recording(depth=rec.depth, depth_scale=0.001, intrinsics=CAM, timestamps=[0, 1, 1, 2])


def test_hand_boxes_csv_and_json(tmp_path):
    (tmp_path / "b.csv").write_text(
        "frame,x1,y1,x2,y2,score\n0,1,2,5,6,0.9\n0,0,0,2,2,0.95\n2,3,3,8,9,\n"
    )
    boxes = load_hand_boxes(tmp_path / "b.csv")
    assert len(boxes) == 3
    np.testing.assert_array_equal(boxes.scores, [0.9, 0.95, 1.0])
    best = boxes.best_per_frame(4)
    np.testing.assert_array_equal(best[0], [0, 0, 2, 2])  # the higher score of frame 0
    assert np.isnan(best[1]).all() and np.isnan(best[3]).all()
    np.testing.assert_array_equal(boxes.best_per_frame(4, min_score=0.92)[2], [3, 3, 8, 9])
    for name in ("c.json", "c.csv"):
        back = load_hand_boxes(save_hand_boxes(boxes, tmp_path / name))
        np.testing.assert_array_equal(back.boxes, boxes.boxes)
        np.testing.assert_array_equal(back.frames, boxes.frames)
    (tmp_path / "d.json").write_text(json.dumps({"boxes": [[1, 0, 0, 4, 4]]}))
    assert load_hand_boxes(tmp_path / "d.json").scores.tolist() == [1.0]


def test_bad_hand_boxes(tmp_path):
    (tmp_path / "a.csv").write_text("frame,x,y\n0,1,2\n")
    with pytest.raises(HandBoxesError, match="lacks"):
        load_hand_boxes(tmp_path / "a.csv")
    (tmp_path / "b.json").write_text(json.dumps([{"frame": 0, "x1": 5, "y1": 0, "x2": 2, "y2": 4}]))
    with pytest.raises(HandBoxesError, match="x2 > x1"):
        load_hand_boxes(tmp_path / "b.json")
    with pytest.raises(HandBoxesError, match="frame"):
        HandBoxes.from_rows([[-1, 0, 0, 1, 1]])
    with pytest.raises(HandBoxesError, match="frame\\(s\\) \\[7\\]"):
        HandBoxes.from_rows([[7, 0, 0, 1, 1]]).best_per_frame(5)
    (tmp_path / "a.txt").write_text("0 1 2 3 4")
    with pytest.raises(HandBoxesError, match=".csv or .json"):
        load_hand_boxes(tmp_path / "a.txt")
    with pytest.raises(HandBoxesError, match="cannot read"):
        load_hand_boxes(tmp_path / "missing.csv")


def test_no_detector_ships_and_the_message_says_what_to_do():
    assert available_detectors() == ()
    with pytest.raises(HandDetectorUnavailableError, match="--boxes FILE"):
        get_detector()


def test_a_registered_detector(monkeypatch):
    from predictor import hands

    monkeypatch.setattr(hands, "_REGISTRY", {})

    class Brightest:
        name = "brightest"

        def detect(self, rgb):
            v, u = np.unravel_index(int(np.argmax(rgb[..., 0])), rgb.shape[:2])
            return [(u - 1.0, v - 1.0, u + 2.0, v + 2.0, 0.8)]

    register_detector("brightest", Brightest)
    det = get_detector()
    assert isinstance(det, HandDetector)
    rec = _rec(np.random.default_rng(2))
    boxes = detect_hands(rec, det)
    assert len(boxes) == 4
    v, u = np.unravel_index(int(np.argmax(rec.color[3][..., 0])), (12, 16))
    np.testing.assert_array_equal(boxes.boxes[3], [u - 1, v - 1, u + 2, v + 2])
    with pytest.raises(RecordingError, match="no colour frames"):
        detect_hands(_rec(np.random.default_rng(3), color=False), det)
    with pytest.raises(HandDetectorUnavailableError, match="no hand detector 'x'"):
        get_detector("x")


@pytest.mark.parametrize(
    "pose",
    ['"x"', '{"matrix": "abc"}', '{"matrix": [[1, 0, 0, 0], [0, 1, 0]]}', "null"],
)
def test_a_camera_pose_that_is_not_numbers_names_the_file(tmp_path, pose):
    """camera_pose.json holding text or ragged lists: a RecordingError naming the file (not a
    bare ValueError from numpy: exit code 3)."""
    folder = save_recording(_rec(np.random.default_rng(1)), tmp_path / "r")
    (folder / "camera_pose.json").write_text(pose)
    with pytest.raises(RecordingError, match=r"camera_pose\.json"):
        load_recording(folder)


def test_a_depth_scale_or_timestamps_that_are_not_numbers_name_the_file(tmp_path):
    """depth_scale "abc" in intrinsics.json, an .npz depth_scale of 2 values or of text, .npz
    timestamps of text: a RecordingError naming the file (not ValueError / TypeError: exit 3)."""
    rec = _rec(np.random.default_rng(1))
    folder = save_recording(rec, tmp_path / "r")
    data = json.loads((folder / "intrinsics.json").read_text())
    (folder / "intrinsics.json").write_text(json.dumps(dict(data, depth_scale="abc")))
    with pytest.raises(RecordingError, match=r"intrinsics\.json: depth_scale 'abc'"):
        load_recording(folder)
    npz = save_recording(rec, tmp_path / "r.npz")
    arrays = dict(np.load(npz))
    for key, value in (
        ("depth_scale", np.array([0.001, 0.002])),
        ("depth_scale", np.array("abc")),
        ("timestamps", np.array(["a"] * 4)),
    ):
        bad = tmp_path / "bad.npz"
        np.savez(bad, **dict(arrays, **{key: value}))
        with pytest.raises(RecordingError, match=rf"bad\.npz.*{key}"):
            load_recording(bad)


def _png_header_only(path, width, height):
    """A 16-bit grey PNG that declares width × height px but holds (almost) no data."""
    import struct
    import zlib

    def chunk(tag, data):
        crc = zlib.crc32(tag + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    body = chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 10)) + chunk(b"IEND", b"")
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + body)


def test_truncated_or_huge_recordings_are_refused_before_decoding(tmp_path):
    """A truncated .npz or a text file named .npz, an .npz declaring a 10¹³-value depth array,
    a depth PNG declaring 100000×100000 px: each a RecordingError naming the file, raised
    before anything big is allocated (no BadZipFile, MemoryError or DecompressionBombError)."""
    import io
    import zipfile

    rec = _rec(np.random.default_rng(1))
    npz = save_recording(rec, tmp_path / "r.npz")
    (tmp_path / "half.npz").write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])
    (tmp_path / "text.npz").write_text("hello")
    for name in ("half.npz", "text.npz"):
        with pytest.raises(RecordingError, match=rf"{name}.*not an \.npz"):
            load_recording(tmp_path / name)
    buf = io.BytesIO()
    header = {"descr": "<u2", "fortran_order": False, "shape": (100000, 10000, 10000)}
    np.lib.format.write_array_header_1_0(buf, header)
    with zipfile.ZipFile(tmp_path / "huge.npz", "w") as z:
        z.writestr("depth.npy", buf.getvalue())
    with pytest.raises(RecordingError, match=r"huge\.npz.* GiB of raw frames"):
        load_recording(tmp_path / "huge.npz", CAM)
    folder = save_recording(rec, tmp_path / "r")
    _png_header_only(folder / "depth" / "000002.png", 100000, 100000)
    with pytest.raises(RecordingError, match=r"000002\.png.*(pixels|px)"):
        load_recording(folder)
