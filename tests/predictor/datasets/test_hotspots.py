"""The interaction-hotspots EPIC importer on a hand-made layout (a few JPEGs, a tiny
annotations.json built here; no real data), its Gaussian heatmap rule against a hand-computed
case (and OpenCV when installed), the trajectory attachment and the bad-input reports."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from predictor import dataset as ds
from predictor.datasets import (
    AnnotationFormatError,
    Demonstrations,
    MissingFramesError,
    hotspots_heatmap,
    import_hotspots,
    load_demonstrations,
    opencv_gaussian_kernel,
    read_annotations,
)
from predictor.errors import DatasetError
from predictor.vocabulary import DATA_OBJECTS, EXTRA_OBJECTS, OBJECTS, motion_for

VERBS = ["take", "put", "open", "close", "wash"]
NOUNS = ["drawer", "fridge", "plate", "cup", "onion"]


def _jpeg(path: Path, rng: np.random.Generator, size: tuple[int, int]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arr = rng.integers(0, 256, size=(size[1], size[0], 3), dtype=np.uint8)
    Image.fromarray(arr).save(path, format="JPEG", quality=80)


def make_hotspots_layout(root: Path, *, missing_frame: bool = True) -> Path:
    """A tiny EPIC interaction-hotspots layout: 6 clips (one with a missing frame, one whose
    (verb, noun) has no motion), inactive images of 4 nouns, 3 region images."""
    rng = np.random.default_rng(7)
    frames = root / "frames_rgb_flow/rgb/train"
    dets = root / "object_detection_images/train"
    clips = [
        # v_id, start, stop, verb, noun
        ("P01_01", 10, 50, 2, 0),  # open drawer -> pull open (5 frames)
        ("P01_01", 100, 130, 3, 0),  # close drawer -> push close
        ("P02_03", 20, 60, 2, 1),  # open fridge -> revolute open
        ("P02_03", 200, 240, 0, 2),  # take plate -> take
        ("P02_03", 300, 330, 2, 4),  # open onion -> no motion
        ("P01_01", 400, 440, 4, 3),  # wash cup -> wash (one frame removed below)
    ]
    for v_id, start, stop, _, _ in clips:
        for f in range(start, stop + 1, 10):
            _jpeg(frames / v_id.split("_")[0] / v_id / f"frame_{f:010d}.jpg", rng, (40, 24))
    if missing_frame:
        (frames / "P01" / "P01_01" / f"frame_{420:010d}.jpg").unlink()
    inactive = {
        "drawer": [{"v_id": "P01_01", "f_id": 5, "box": [4, 2, 30, 20]}],
        "fridge": [{"v_id": "P02_03", "f_id": 7, "box": [0, 0, 20, 24]}],
        "plate": [
            {"v_id": "P02_03", "f_id": 9, "box": [10, 4, 36, 22]},
            {"v_id": "P01_01", "f_id": 11, "box": [1, 1, 15, 15]},
        ],
        "cup": [{"v_id": "P01_01", "f_id": 13, "box": [5, 5, 25, 20]}],
    }
    for items in inactive.values():
        for e in items:
            v_id = e["v_id"]
            _jpeg(dets / v_id.split("_")[0] / v_id / f"{e['f_id']:010d}.jpg", rng, (40, 24))
    images = root / "images"
    for name in ("P01_01_5_4_2_30_20", "img_b", "img_c"):
        _jpeg(images / f"{name}.jpg", rng, (30, 20))
    annotations = {
        "verbs": VERBS,
        "nouns": NOUNS,
        "train_clips": [
            {"v_id": v, "start": a, "stop": b, "verb": vb, "noun": n} for v, a, b, vb, n in clips
        ],
        "test_clips": [{"v_id": "P02_03", "start": 20, "stop": 60, "verb": 2, "noun": 1}],
        "inactive_images": inactive,
        "train_images": [
            {"image": ["img_b"], "verb": 0, "noun": 2, "points": [[3, 4]], "shape": [30, 20]}
        ],
        "test_images": [
            # noun found from the name (v_id, f_id, box of the drawer's inactive image)
            {
                "image": ["P01_01_5_4_2_30_20"],
                "verb": 2,
                "points": [[10, 5], [11, 5]],
                "shape": [30, 20],
            },
            {"image": ["img_c"], "verb": 3, "noun": 0, "points": [[29, 19]], "shape": [30, 20]},
        ],
    }
    (root / "annotations.json").write_text(json.dumps(annotations))
    return root


def _demo(motion: str, end: tuple[float, float, float]) -> np.ndarray:
    s = np.linspace(0.0, 1.0, 31)[:, None]
    return s * np.asarray(end)[None, :]


DEMOS = {
    "pull open": [_demo("pull open", (-0.3, 0, 0))],
    "push close": [_demo("push close", (0.3, 0, 0))],
    "revolute open": [_demo("revolute open", (-0.2, 0.2, 0)), _demo("x", (-0.1, 0.3, 0))],
    "take": [_demo("take", (-0.2, 0, 0.1))],
}


# -- the Gaussian rule -------------------------------------------------------------------------


def test_opencv_kernel_rule() -> None:
    np.testing.assert_allclose(opencv_gaussian_kernel(3), [0.25, 0.5, 0.25])
    k9 = opencv_gaussian_kernel(9)
    sigma = 0.3 * (4 - 1) + 0.8  # 1.7
    x = np.arange(-4, 5)
    np.testing.assert_allclose(
        k9, np.exp(-(x**2) / (2 * sigma**2)) / np.exp(-(x**2) / (2 * sigma**2)).sum()
    )
    assert k9.sum() == pytest.approx(1.0)


def test_heatmap_rule_hand_made_case() -> None:
    # shape (9, 9): k = int(sqrt(81) / 3) = 3 -> OpenCV's fixed [1/4, 1/2, 1/4] kernel.
    # A point at x=4, y=2 and one at the corner x=0, y=0 (border reflect-101).
    heat = hotspots_heatmap([[4, 2], [0, 0]], (9, 9))
    assert heat.shape == (9, 9) and heat.dtype == np.float32
    # before normalising: the inner point spreads 1 as the outer product of [.25 .5 .25];
    # the corner one keeps 0.5 x 0.5 at (0, 0), 0.5 x 0.25 at (0, 1) and (1, 0), so its mass is
    # (0.5 + 0.25)^2 = 0.5625; the total is 1.5625.
    total = 1.5625
    assert heat[2, 4] == pytest.approx(0.25 / total)  # transposed: row y = 2, col x = 4
    assert heat[1, 4] == pytest.approx(0.125 / total)
    assert heat[1, 3] == pytest.approx(0.0625 / total)
    assert heat[0, 0] == pytest.approx(0.25 / total)
    assert heat[0, 1] == pytest.approx(0.125 / total)
    assert heat[1, 1] == pytest.approx(0.0625 / total)
    assert heat.sum() == pytest.approx(1.0, abs=1e-6)
    # not transposed: the mass sits at [x, y]
    assert hotspots_heatmap([[4, 2]], (9, 9), transpose=False)[4, 2] == pytest.approx(0.25)
    # a point outside the map is clamped in, as the repository does
    assert hotspots_heatmap([[50, -3]], (9, 9))[0, 8] == pytest.approx(0.25 / 0.5625)


def test_heatmap_rule_matches_opencv() -> None:
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng(3)
    for shape in ((60, 40), (123, 77), (17, 200)):
        pts = rng.uniform(0, 1, size=(6, 2)) * np.array(shape)
        ref = np.zeros(shape, dtype=np.float32)
        for x, y in pts:
            ref[int(x), int(y)] += 1.0
        k = int(np.sqrt(shape[0] * shape[1]) / 3.0)
        k += k % 2 == 0
        ref = cv2.GaussianBlur(ref, (k, k), 0)
        ref = (ref / ref.sum()).T
        np.testing.assert_allclose(hotspots_heatmap(pts, shape), ref, atol=1e-6)


# -- vocabulary ----------------------------------------------------------------------------------


def test_vocabulary_grows_to_31_objects() -> None:
    assert len(DATA_OBJECTS) == 31 and DATA_OBJECTS[:20] == OBJECTS
    assert not set(EXTRA_OBJECTS) & set(OBJECTS)
    assert motion_for("open", "drawer") == "pull open"
    assert motion_for("open", "fridge") == "revolute open"
    assert motion_for("take", "fork") == "take"  # one motion for the action
    assert motion_for("open", "onion") is None
    assert motion_for("juggle", "cup") is None
    from predictor.command import Command

    assert Command.parse("wash the sponge") == Command("wash", "sponge", "wash")


# -- the importer ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def layout(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_hotspots_layout(tmp_path_factory.mktemp("epic"))


def test_import_reports_and_stores(layout: Path, tmp_path: Path) -> None:
    out = tmp_path / "data"
    report = import_hotspots(layout, out, demonstrations=Demonstrations(DEMOS), frames=4, seed=1)
    counts = report.counts()
    assert report.imported == {
        "train_clips": 4,
        "test_clips": 1,
        "train_images": 1,
        "test_images": 2,
    }
    assert counts["no_motion"] == 1 and report.no_motion[0] == {
        "entry": "train_clips[4]",
        "verb": "open",
        "noun": "onion",
    }
    assert counts["missing_frames"] == 1
    assert report.missing_frames[0]["frames"] == [
        "frames_rgb_flow/rgb/train/P01/P01_01/frame_0000000420.jpg"
    ]
    # every imported sample's motion has a demonstration (wash cup lost a frame: not imported)
    assert report.no_demonstration == {}
    assert sum(report.with_trajectory.values()) == 8
    saved = json.loads((out / "import_report.json").read_text())
    assert saved["counts"] == counts
    assert ds.verify_dataset(out) == 8
    info = ds.load_info(out)
    assert info.objects == tuple(NOUNS) and info.frames == 4
    samples = {s.id: s for s in ds.load_samples(out)}
    clip0 = samples["train-clip00000"]
    assert (clip0.action, clip0.object, clip0.motion) == ("open", "drawer", "pull open")
    # frames 10, 20, ..., 50 sampled at linspace(0, 4, 4).round() = 0, 1, 3, 4
    assert clip0.meta["frame_ids"] == [10, 20, 40, 50]
    frames = ds.load_clip(out, clip0)
    assert frames.shape == (4, 24, 40, 3)
    # frames are the JPEG files byte for byte
    src = layout / "frames_rgb_flow/rgb/train/P01/P01_01/frame_0000000010.jpg"
    first = sorted((out / clip0.clip).iterdir())[0]
    assert first.read_bytes() == src.read_bytes()
    # the positive image is the drawer's box crop (26 x 18 px), the negative another noun
    assert ds.load_positive(out, clip0).shape == (18, 26, 3)
    assert clip0.negative_object in {"fridge", "plate", "cup"}
    np.testing.assert_allclose(ds.load_trajectory(out, clip0), DEMOS["pull open"][0])
    # region image: heatmap by the rule, fixations from the points
    img = samples["test-img00000"]
    assert img.object == "drawer" and img.motion == "pull open"
    heat = ds.load_heatmap(out, img)
    np.testing.assert_allclose(heat, hotspots_heatmap([[10, 5], [11, 5]], (30, 20)), atol=1e-7)
    np.testing.assert_array_equal(ds.load_fixations(out, img), [[5, 10], [5, 11]])


def test_import_is_deterministic(layout: Path, tmp_path: Path) -> None:
    a = import_hotspots(layout, tmp_path / "a", demonstrations=Demonstrations(DEMOS), seed=3)
    b = import_hotspots(layout, tmp_path / "b", demonstrations=Demonstrations(DEMOS), seed=3)
    assert a.counts() == b.counts()
    la = (tmp_path / "a" / "samples.jsonl").read_text()
    lb = (tmp_path / "b" / "samples.jsonl").read_text()
    assert la == lb


def test_strict_stops_at_missing_frames(layout: Path, tmp_path: Path) -> None:
    out = tmp_path / "strict"
    with pytest.raises(DatasetError, match=r"train_clips\[4\]: \(open, onion\) has no"):
        import_hotspots(layout, out, strict=True, demonstrations=Demonstrations(DEMOS))
    # without the no-motion clip in the way, strict names the missing frame
    ann = json.loads((layout / "annotations.json").read_text())
    ann["train_clips"] = [c for c in ann["train_clips"] if c["noun"] != 4]
    other = tmp_path / "ann.json"
    other.write_text(json.dumps(ann))
    with pytest.raises(MissingFramesError, match="frame_0000000420.jpg"):
        import_hotspots(layout, tmp_path / "strict2", annotations=other, strict=True)


def test_other_layout_names_key_and_entry(tmp_path: Path) -> None:
    bad = {"verbs": [], "nouns": []}
    (tmp_path / "annotations.json").write_text(json.dumps(bad))
    with pytest.raises(AnnotationFormatError, match="missing key 'train_clips'"):
        read_annotations(tmp_path)
    full = {
        "verbs": ["open"],
        "nouns": ["drawer"],
        "train_clips": [
            {"v_id": "P01_01", "start": 1, "stop": 5, "verb": 0, "noun": 0},
            {"v_id": "P01_01", "start": 1, "verb": 0, "noun": 0},
        ],
        "test_clips": [],
        "inactive_images": {},
        "train_images": [],
        "test_images": [],
    }
    (tmp_path / "annotations.json").write_text(json.dumps(full))
    with pytest.raises(AnnotationFormatError, match=r"train_clips\[1\] lacks 'stop'"):
        read_annotations(tmp_path)


def test_demonstrations_from_json_and_csv(tmp_path: Path) -> None:
    j = tmp_path / "d.json"
    j.write_text(json.dumps({"take": [DEMOS["take"][0].tolist()]}))
    assert load_demonstrations(j).count() == 1
    rows = ["demo,motion,point,x,y,z"]
    for p, (x, y, z) in enumerate(DEMOS["pull open"][0]):
        rows.append(f"d1,pull open,{p},{x},{y},{z}")
    c = tmp_path / "d.csv"
    c.write_text("\n".join(rows) + "\n")
    demos = load_demonstrations(c)
    np.testing.assert_allclose(demos.by_motion["pull open"][0], DEMOS["pull open"][0])
    shifted = DEMOS["take"][0] + 0.1
    j.write_text(json.dumps({"take": [shifted.tolist()]}))
    with pytest.raises(ds.DatasetFormatError, match="not at the origin"):
        load_demonstrations(j)


@pytest.mark.parametrize(
    "where,field,value,match",
    [
        ("inactive", "box", ["a", 2, 3, 4], "box"),
        ("inactive", "box", [float("nan"), 2, 3, 4], "box"),
        ("inactive", "f_id", "x", "f_id"),
        ("image", "points", [[1]], "points"),
        ("image", "points", "x", "points"),
        ("image", "shape", [100000, 100000], "shape"),
        ("image", "shape", [30], "shape"),
        ("image", "image", [], "image"),
        ("image", "image", "../../annotations.json", "image"),
        ("clip", "v_id", "../../../etc", "v_id"),
        ("clip", "stop", 10**12, "more than 100000"),
        ("clip", "stop", 5, "0 <= start <= stop"),
    ],
)
def test_broken_entry_fields_name_the_entry(tmp_path, where, field, value, match) -> None:
    """Entries whose fields have the right keys but wrong values (a 74.5 GiB heatmap, 10^11
    clip frames, '..' in v_id / image reaching outside ROOT): an AnnotationFormatError naming
    the file, the entry and the field, and no OUT (no ValueError / IndexError / MemoryError)."""
    root = make_hotspots_layout(tmp_path / "epic")
    ann = json.loads((root / "annotations.json").read_text())
    entry = {
        "inactive": ann["inactive_images"]["drawer"][0],
        "image": ann["train_images"][0],
        "clip": ann["train_clips"][0],
    }[where]
    entry[field] = value
    (root / "annotations.json").write_text(json.dumps(ann))
    with pytest.raises(AnnotationFormatError, match=match) as err:
        import_hotspots(root, tmp_path / "out")
    assert "annotations.json" in str(err.value)
    assert not (tmp_path / "out").exists()


def test_an_unreadable_clip_frame_is_reported_not_stored(tmp_path) -> None:
    """A zero-byte clip frame is not copied into the data set: the clip is reported under
    'unreadable' naming the frame, and the data set verifies."""
    root = make_hotspots_layout(tmp_path / "epic")
    (root / "frames_rgb_flow/rgb/train/P01/P01_01/frame_0000000010.jpg").write_bytes(b"")
    out = tmp_path / "out"
    report = import_hotspots(root, out, demonstrations=Demonstrations(DEMOS), frames=4)
    bad = [u for u in report.unreadable if u["entry"] == "train_clips[0]"]
    assert bad and "frame_0000000010.jpg" in bad[0]["reason"]
    assert ds.verify_dataset(out) == report.total
