"""The torch Dataset over an irmt.dataset/1 folder; ``make_tiny_dataset`` serves the other
tests of the network and of ``irmt train`` / ``evaluate`` / ``predict``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from predictor import dataset as ds


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global torch, IRMTDataset, Labels, frame_indices, NetError
    torch = pytest.importorskip("torch")
    from predictor.net.data import IRMTDataset, Labels, frame_indices
    from predictor.net.model import NetError


pytestmark = pytest.mark.torch

ACTIONS = ("open", "close")
OBJECTS = ("drawer", "cupboard", "bottle")
MOTIONS = ("pull open", "push close", "revolute open")


def make_tiny_dataset(
    folder: Path, n: int = 12, size: int = 32, frames: int = 6, seed: int = 0, test: int = 3
) -> Path:
    """A small data set whose labels, trajectories and regions follow the image.

    Object o is a coloured square (red, green, blue) with a bright "handle" whose place depends
    on the object; the trajectory is a straight pull of a length set by the motion; the clip
    shows random frames. The last ``test`` samples form the test split. The first sample has no
    negative image (a substitute is drawn), the second has a trajectory only.
    """
    rng = np.random.default_rng(seed)
    ds.create_dataset(
        folder,
        image_size=(size, size),
        frames=frames,
        actions=ACTIONS,
        objects=OBJECTS,
        motions=MOTIONS,
    )
    handles = [(size // 4, size // 4), (size // 2, 3 * size // 4), (3 * size // 4, size // 2)]
    with ds.DatasetWriter(folder) as w:
        for i in range(n):
            o, a, m = i % 3, i % 2, i % 3
            img = np.full((size, size, 3), 30, np.uint8)
            img[4:-4, 4:-4, o] = 200
            r, c = handles[o]
            img[r - 2 : r + 2, c - 2 : c + 2] = 255
            neg = np.full((size, size, 3), 30, np.uint8)
            neg[4:-4, 4:-4, (o + 1) % 3] = 200
            clip = rng.integers(0, 255, (frames, size, size, 3), dtype=np.uint8)
            traj = np.zeros((31, 3))
            traj[:, 0] = np.linspace(0.0, -0.1 * (m + 1), 31)
            traj[:, 2] = np.linspace(0.0, 0.02 * o, 31)
            heat = np.zeros((size, size))
            heat[r - 2 : r + 2, c - 2 : c + 2] = 1.0
            split = "test" if i >= n - test else "train"
            labels = {"action": ACTIONS[a], "object": OBJECTS[o], "motion": MOTIONS[m]}
            if i == 1:  # a trajectory-only sample (as demonstration extraction writes)
                w.add(ds.Sample(id=f"s{i:03d}", split=split, **labels), trajectory=traj)
                continue
            extra = {}
            if i != 0:  # sample 0 lacks a negative image
                extra = {"negative": neg}
                labels["negative_object"] = OBJECTS[(o + 1) % 3]
            w.add(
                ds.Sample(id=f"s{i:03d}", split=split, source="test", **labels),
                trajectory=traj,
                clip=clip,
                positive=img,
                heatmap=heat,
                fixations=np.array([[r, c]]),
                **extra,
            )
    return folder


def test_items_shapes_and_labels(tmp_path: Path) -> None:
    root = make_tiny_dataset(tmp_path / "d")
    data = IRMTDataset(root, "train", image_size=64, frames=4, seed=0)
    assert len(data) == 8  # 9 train samples, one is trajectory-only
    item = data[0]
    assert item["frames"].shape == (4, 3, 64, 64)
    assert item["positive"].shape == item["negative"].shape == (3, 64, 64)
    assert item["trajectory"].shape == (31, 3) and item["trajectory"].dtype == torch.float32
    assert 0.0 <= float(item["frames"].min()) and float(item["frames"].max()) <= 1.0
    assert data.labels(0) == (0, 0, 0)
    assert data.vocab == Labels(ACTIONS, OBJECTS, MOTIONS)
    # the substitute negative of sample 0 shows another object, and is deterministic
    again = IRMTDataset(root, "train", image_size=64, frames=4, seed=0, cache=False)[0]
    assert torch.equal(again["negative"], item["negative"])
    assert not torch.equal(item["negative"], item["positive"])
    assert torch.equal(data[0]["positive"], again["positive"])  # cached == uncached


def test_frame_indices_keep_first_and_last() -> None:
    assert frame_indices(6, 4).tolist() == [0, 2, 3, 5]
    assert frame_indices(16, 16).tolist() == list(range(16))
    assert frame_indices(2, 4).tolist() == [0, 0, 1, 1]


def test_empty_split_is_an_error(tmp_path: Path) -> None:
    root = make_tiny_dataset(tmp_path / "d")
    with pytest.raises(NetError, match="no sample"):
        IRMTDataset(root, "val", image_size=64, frames=4)


def test_labels_index_names_vocabulary() -> None:
    labels = Labels(ACTIONS, OBJECTS, MOTIONS)
    assert labels.index("motions", "push close") == 1
    with pytest.raises(NetError, match="not in the model's vocabulary"):
        labels.index("objects", "kettle")
    assert Labels.from_dict(labels.to_dict()) == labels
