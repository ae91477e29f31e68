"""The irmt.dataset/1 on-disk format: round trips, trajectory-only samples, errors, atomicity."""

from __future__ import annotations

import json

import numpy as np
import pytest

from predictor import dataset as ds
from predictor.dataset import (
    DatasetWriter,
    Sample,
    append_sample,
    create_dataset,
    fixation_map,
    load_clip,
    load_fixations,
    load_heatmap,
    load_info,
    load_negative,
    load_positive,
    load_samples,
    load_trajectory,
    verify_dataset,
)
from predictor.errors import (
    DatasetError,
    DatasetFormatError,
    DuplicateSampleError,
    MissingDataError,
)

VOCAB = {
    "actions": ["open", "close"],
    "objects": ["drawer", "bottle", "cupboard"],
    "motions": ["pull open", "push close", "revolute open"],
}


def _traj() -> np.ndarray:
    j = np.zeros((31, 3))
    j[:, 0] = -np.linspace(0.0, 0.3, 31)  # pull from far to near: -x, 0.3 m
    return j


def _img(v: int, h: int = 6, w: int = 5) -> np.ndarray:
    rng = np.random.default_rng(v)
    return rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)


def _sample(sid: str = "s1", **kw) -> Sample:
    base = dict(id=sid, split="train", action="open", object="drawer", motion="pull open")
    base.update(kw)
    return Sample(**base)


@pytest.fixture
def folder(tmp_path):
    root = tmp_path / "data"
    create_dataset(root, image_size=(6, 5), frames=3, name="t", **VOCAB)
    return root


def test_create_writes_header_and_empty_samples(folder):
    header = json.loads((folder / "dataset.json").read_text())
    assert header["schema"] == "irmt.dataset/1"
    assert header["image_size"] == [6, 5]
    assert header["frames"] == 3
    assert header["trajectory_points"] == 31
    assert header["vocab"]["objects"] == ["drawer", "bottle", "cupboard"]
    assert (folder / "samples.jsonl").read_text() == ""
    info = load_info(folder)
    assert info.image_size == (6, 5)
    assert info.motions == ("pull open", "push close", "revolute open")
    with pytest.raises(DatasetError, match="already exists"):
        create_dataset(folder, image_size=(6, 5), **VOCAB)
    assert create_dataset(folder, image_size=(9, 9), exist_ok=True, **VOCAB).image_size == (6, 5)


def test_full_sample_round_trip(folder):
    frames = np.stack([_img(i) for i in range(3)])
    hm = np.arange(30, dtype=np.float64).reshape(6, 5) / 29.0
    pts = np.array([[0, 0], [5, 4], [2, 3]])
    stored = append_sample(
        folder,
        _sample(negative_object="bottle", meta={"depth_m": 0.3}, source="test"),
        trajectory=_traj(),
        clip=frames,
        positive=_img(10),
        negative=_img(11),
        heatmap=hm,
        fixations=pts,
    )
    assert stored.trajectory == "trajectories/s1.npy"
    assert stored.clip == "clips/s1"
    assert stored.num_frames == 3
    assert stored.positive == "images/s1_pos.png"
    assert stored.negative == "images/s1_neg.png"
    assert stored.heatmap == "regions/s1_heatmap.npy"
    assert stored.fixations == "regions/s1_fixations.npy"

    (loaded,) = load_samples(folder)
    assert loaded == stored
    assert loaded.meta["depth_m"] == 0.3
    np.testing.assert_array_equal(load_trajectory(folder, loaded), _traj())
    np.testing.assert_array_equal(load_clip(folder, loaded), frames)
    np.testing.assert_array_equal(load_positive(folder, loaded), _img(10))
    np.testing.assert_array_equal(load_negative(folder, loaded), _img(11))
    np.testing.assert_allclose(load_heatmap(folder, loaded), hm, rtol=1e-7)  # float32 on disk
    np.testing.assert_array_equal(load_fixations(folder, loaded), pts)
    assert load_fixations(folder, loaded).dtype == np.int64
    assert verify_dataset(folder) == 1
    line = json.loads((folder / "samples.jsonl").read_text().splitlines()[0])
    assert list(line) == list(ds.SAMPLE_KEYS)


def test_trajectory_only_sample_and_split_filter(folder):
    append_sample(folder, _sample("a", split="train"), trajectory=_traj())
    append_sample(folder, _sample("b", split="test"), trajectory=2 * _traj())
    assert [s.id for s in load_samples(folder)] == ["a", "b"]
    (b,) = load_samples(folder, split="test")
    assert b.id == "b" and not b.has_images and b.clip is None and b.num_frames is None
    np.testing.assert_allclose(load_trajectory(folder, b)[-1], [-0.6, 0.0, 0.0])
    with pytest.raises(MissingDataError, match="'b' has no positive"):
        load_positive(folder, b)
    assert verify_dataset(folder) == 2


def test_missing_file_names_sample_and_path(folder):
    s = append_sample(folder, _sample("m1"), trajectory=_traj(), positive=_img(1))
    (folder / "images" / "m1_pos.png").unlink()
    with pytest.raises(MissingDataError, match=r"sample 'm1': positive 'images/m1_pos.png'"):
        load_positive(folder, s)
    with pytest.raises(MissingDataError, match=r"'m1'.*'images/m1_pos.png'"):
        load_samples(folder, check_files=True)
    with pytest.raises(MissingDataError, match=r"m1_pos\.png"):
        verify_dataset(folder)


def test_bad_lines_report_file_and_line(folder):
    good = _sample("g").to_json()
    good["trajectory"] = "trajectories/g.npy"
    bad = dict(good, id="h", colour="red")
    (folder / "samples.jsonl").write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    with pytest.raises(DatasetFormatError, match=r"samples.jsonl:2: unknown keys \['colour'\]"):
        load_samples(folder)
    bad = dict(good, id="h", object="kettle")
    (folder / "samples.jsonl").write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    with pytest.raises(DatasetFormatError, match=r":2: sample 'h' has object 'kettle'"):
        load_samples(folder)
    (folder / "samples.jsonl").write_text(json.dumps(good) + "\n" + json.dumps(good) + "\n")
    with pytest.raises(DatasetFormatError, match="already used on line 1"):
        load_samples(folder)
    (folder / "samples.jsonl").write_text("{not json\n")
    with pytest.raises(DatasetFormatError, match=":1: not valid JSON"):
        load_samples(folder)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(id="bad id"), "not valid"),
        (dict(split="dev"), "split 'dev'"),
        (dict(trajectory="/abs/path.npy"), "must be relative"),
        (dict(trajectory="../x.npy"), "must be relative"),
        (dict(negative_object="drawer"), "equals object"),
        (dict(num_frames=0), "positive integer"),
    ],
)
def test_sample_field_validation(kwargs, message):
    with pytest.raises(DatasetFormatError, match=message):
        _sample(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(), "neither a trajectory nor a positive image"),
        (dict(trajectory="t.npy", negative="n.png"), "negative and negative_object"),
        (dict(trajectory="t.npy", heatmap="h.npy"), "needs the positive image"),
        (dict(trajectory="t.npy", clip="c"), "clip and num_frames"),
    ],
)
def test_sample_completeness_rules(kwargs, message):
    with pytest.raises(DatasetFormatError, match=message):
        _sample(**kwargs).check_complete()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (dict(trajectory=np.zeros((30, 3))), r"\(31, 3\)"),
        (dict(trajectory=_traj() + 0.1), "relative to its first point"),
        (dict(trajectory=np.full((31, 3), np.nan)), "NaN"),
        (dict(trajectory=_traj(), clip=[_img(0)] * 2), "clip has 2 frames"),
        (dict(positive=_img(0), heatmap=np.ones((5, 5))), r"\(6, 5\)"),
        (dict(positive=_img(0), heatmap=-np.ones((6, 5))), ">= 0"),
        (dict(positive=_img(0), fixations=np.array([[6, 0]])), "inside the positive image"),
        (dict(positive=np.zeros((6, 5))), r"\(H, W, 3\)"),
        (dict(positive=np.zeros((6, 5, 3))), "uint8"),
    ],
)
def test_append_rejects_bad_data_and_writes_nothing(folder, data, message):
    with pytest.raises(DatasetFormatError, match=message):
        append_sample(folder, _sample("x"), **data)
    assert (folder / "samples.jsonl").read_text() == ""
    assert sorted(p.name for p in folder.rglob("*") if p.is_file()) == [
        ".lock",
        "dataset.json",
        "samples.jsonl",
    ]


def test_duplicate_and_out_of_vocabulary(folder):
    append_sample(folder, _sample("d"), trajectory=_traj())
    with pytest.raises(DuplicateSampleError, match="'d' is already"):
        append_sample(folder, _sample("d"), trajectory=_traj())
    with pytest.raises(DatasetFormatError, match="motion 'pour'"):
        append_sample(folder, _sample("e", motion="pour"), trajectory=_traj())
    assert [s.id for s in load_samples(folder)] == ["d"]


def test_failure_midway_leaves_nothing_half_written(folder, monkeypatch):
    append_sample(folder, _sample("ok"), trajectory=_traj())
    before = (folder / "samples.jsonl").read_bytes()
    real = ds.writing._save_npy

    def failing(path, arr):
        if "heatmap" in path.name:
            raise OSError("disk full (simulated)")
        real(path, arr)

    monkeypatch.setattr(ds.writing, "_save_npy", failing)
    with pytest.raises(OSError, match="simulated"):
        append_sample(
            folder,
            _sample("f", negative_object="bottle"),
            trajectory=_traj(),
            clip=[_img(i) for i in range(3)],
            positive=_img(1),
            negative=_img(2),
            heatmap=np.ones((6, 5)),
        )
    assert (folder / "samples.jsonl").read_bytes() == before
    leftovers = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
    assert leftovers == [".lock", "dataset.json", "samples.jsonl", "trajectories/ok.npy"]
    monkeypatch.setattr(ds.writing, "_save_npy", real)
    # the id is free again after the failed attempt
    append_sample(folder, _sample("f"), trajectory=_traj())
    assert [s.id for s in load_samples(folder)] == ["ok", "f"]


def test_writer_commits_in_groups_and_rolls_back(folder):
    with DatasetWriter(folder, commit_every=2) as w:
        for i in range(5):
            w.add(_sample(f"w{i}"), trajectory=_traj())
            if i == 1:
                assert len(load_samples(folder)) == 2  # first group committed
    assert [s.id for s in load_samples(folder)] == [f"w{i}" for i in range(5)]

    with pytest.raises(RuntimeError, match="stop"), DatasetWriter(folder, commit_every=2) as w:
        for i in range(5, 8):
            w.add(_sample(f"w{i}"), trajectory=_traj())
        raise RuntimeError("stop")
    # w5, w6 committed as a group; w7 rolled back with its file
    assert [s.id for s in load_samples(folder)][-2:] == ["w5", "w6"]
    assert not (folder / "trajectories" / "w7.npy").exists()
    assert not list(folder.rglob(".tmp-*"))


def test_writer_references_existing_files(folder):
    traj_path = folder / "trajectories"
    traj_path.mkdir()
    np.save(traj_path / "shared.npy", _traj())
    s = append_sample(folder, _sample("r1", trajectory="trajectories/shared.npy"))
    assert s.trajectory == "trajectories/shared.npy"
    with pytest.raises(MissingDataError, match="given without data"):
        append_sample(folder, _sample("r2", trajectory="trajectories/absent.npy"))


def test_fixation_map():
    m = fixation_map(np.array([[0, 1], [2, 0]]), (3, 2))
    np.testing.assert_array_equal(m, [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(DatasetFormatError, match="inside"):
        fixation_map(np.array([[3, 0]]), (3, 2))


def test_not_a_dataset(tmp_path):
    with pytest.raises(MissingDataError, match="not a data set"):
        load_samples(tmp_path)


def test_default_vocabulary_is_table_i(tmp_path):
    from predictor.vocabulary import ACTIONS, DATA_OBJECTS, MOTIONS, OBJECTS

    info = create_dataset(tmp_path / "t1", image_size=(4, 4))
    # Table I's actions and motions; the data's 31 objects, Table I's 20 first
    assert (info.actions, info.objects, info.motions) == (ACTIONS, DATA_OBJECTS, MOTIONS)
    assert len(info.objects) == 31 and info.objects[:20] == OBJECTS
    assert len(info.motions) == 26 and info.frames == 16
    assert load_info(tmp_path / "t1") == info


def test_a_path_of_another_sample_is_not_overwritten(folder):
    append_sample(folder, _sample("p1"), trajectory=_traj())
    with pytest.raises(DatasetError, match="already belongs to another sample"):
        append_sample(
            folder, _sample("p2", trajectory="trajectories/p1.npy"), trajectory=2 * _traj()
        )
    np.testing.assert_array_equal(load_trajectory(folder, load_samples(folder)[0]), _traj())
    # referencing it without data (shared file) stays allowed
    append_sample(folder, _sample("p3", trajectory="trajectories/p1.npy"))


def test_failed_add_keeps_earlier_queued_samples(folder, monkeypatch):
    real = ds.writing._save_npy
    with DatasetWriter(folder, commit_every=100) as w:
        w.add(_sample("q1"), trajectory=_traj())

        def failing(path, arr):
            raise OSError("simulated")

        monkeypatch.setattr(ds.writing, "_save_npy", failing)
        with pytest.raises(OSError):
            w.add(_sample("q2"), trajectory=_traj())
        monkeypatch.setattr(ds.writing, "_save_npy", real)
        w.add(_sample("q3"), trajectory=_traj())
    assert [s.id for s in load_samples(folder)] == ["q1", "q3"]
    assert verify_dataset(folder) == 2
