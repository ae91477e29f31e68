"""JPEG clips (as imported from EPIC frames, copied without re-encoding) decode through the
training DataLoader with worker processes exactly as in the main process."""

from __future__ import annotations

from pathlib import Path

import pytest

from predictor.datasets import Demonstrations, import_hotspots
from tests.predictor.datasets.test_hotspots import DEMOS, make_hotspots_layout


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global torch, DataLoader, IRMTDataset
    torch = pytest.importorskip("torch")
    from torch.utils.data import DataLoader

    from predictor.net.data import IRMTDataset


pytestmark = pytest.mark.torch


def test_jpeg_clips_load_with_workers(tmp_path: Path) -> None:
    root = make_hotspots_layout(tmp_path / "epic")
    data = tmp_path / "data"
    import_hotspots(root, data, demonstrations=Demonstrations(DEMOS), frames=3)
    assert sorted(p.suffix for p in (data / "clips" / "train-clip00000").iterdir()) == [".jpg"] * 3
    dataset = IRMTDataset(data, "train", image_size=32, frames=3, seed=0, cache=False)
    assert len(dataset) == 4
    batches = []
    for workers in (0, 2):
        loader = DataLoader(dataset, batch_size=2, num_workers=workers, shuffle=False)
        batches.append(list(loader))
    for a, b in zip(*batches, strict=True):
        assert a["frames"].shape == (2, 3, 3, 32, 32)
        for key in ("frames", "positive", "negative", "trajectory", "action", "object", "motion"):
            torch.testing.assert_close(a[key], b[key], rtol=0, atol=0)
    assert float(batches[0][0]["frames"].std()) > 0.1  # the random-noise JPEGs, decoded
