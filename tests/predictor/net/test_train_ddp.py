"""Two CPU processes under DistributedDataParallel (gloo) end with identical weights."""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest

from tests.predictor.net.test_data import make_tiny_dataset


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global torch
    torch = pytest.importorskip("torch")


pytestmark = [pytest.mark.torch, pytest.mark.slow]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _worker(rank: int, world: int, port: int, data: str, out: str) -> None:
    # what torchrun sets for each process
    os.environ.update(
        MASTER_ADDR="127.0.0.1",
        MASTER_PORT=str(port),
        RANK=str(rank),
        LOCAL_RANK=str(rank),
        WORLD_SIZE=str(world),
    )
    import torch  # a spawned process: the module fixture that imports it does not run here

    torch.set_num_threads(1)
    from predictor.net.model import NetConfig
    from predictor.net.train import RunConfig, TrainConfig, train

    cfg = RunConfig(
        model=NetConfig.tiny(dropout=0.1),
        train=TrainConfig(epochs=2, batch_size=4, lr=1e-3, max_steps=3),
    )
    result = train(data, out, cfg, resume=False)
    torch.save(
        {"state": result.model.state_dict(), "steps": result.steps, "history": result.history},
        Path(out) / f"rank{rank}.pt",
    )


def test_two_processes_end_with_identical_weights(tmp_path: Path) -> None:
    import torch.multiprocessing as mp

    data = make_tiny_dataset(tmp_path / "data")  # 8 training items: 2 batches of 4 an epoch
    out = tmp_path / "run"
    out.mkdir()
    mp.spawn(_worker, args=(2, _free_port(), str(data), str(out)), nprocs=2, join=True)
    r0 = torch.load(out / "rank0.pt", weights_only=True)
    r1 = torch.load(out / "rank1.pt", weights_only=True)
    assert r0["steps"] == r1["steps"] == 3
    for row0, row1 in zip(r0["history"], r1["history"], strict=True):  # losses: rank mean
        assert {k: v for k, v in row0.items() if k != "time_s"} == {
            k: v for k, v in row1.items() if k != "time_s"
        }
    s0, s1 = r0["state"], r1["state"]
    assert s0.keys() == s1.keys()
    for key in s0:
        assert torch.equal(s0[key], s1[key]), key
    # rank 0 wrote the outputs, and its checkpoint holds the same weights
    ckpt = torch.load(out / "checkpoint.pt", weights_only=True)
    assert all(torch.equal(ckpt["model"][k], s0[k]) for k in s0)
    assert (out / "loss_log.csv").is_file() and (out / "loss_curves.png").is_file()
    # the weights moved (training happened) and differ from a fresh initialisation
    from predictor.net.model import IRMTNet, NetConfig

    torch.manual_seed(0)
    fresh = IRMTNet(NetConfig.tiny(num_actions=2, num_objects=3, num_motions=3)).state_dict()
    assert not torch.equal(fresh["fc_v.weight"], s0["fc_v.weight"])
