"""Training: the loss falls, checkpoints resume exactly and reload to identical outputs,
config files record every setting."""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import pytest

from tests.predictor.net.test_data import make_tiny_dataset


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global \
        torch, \
        ConfigError, \
        NetConfig, \
        NetError, \
        LOG_COLUMNS, \
        RunConfig, \
        TrainConfig, \
        load_checkpoint, \
        load_config, \
        load_model, \
        train
    torch = pytest.importorskip("torch")
    from predictor.net.model import ConfigError, NetConfig, NetError
    from predictor.net.train import (
        LOG_COLUMNS,
        RunConfig,
        TrainConfig,
        load_checkpoint,
        load_config,
        load_model,
        train,
    )


pytestmark = pytest.mark.torch


def _config(**train: object) -> RunConfig:
    settings = {"epochs": 1, "batch_size": 4, "lr": 1e-3, "threads": 2}
    settings.update(train)
    return RunConfig(model=NetConfig.tiny(), train=TrainConfig(**settings))


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # 4 training items (5 train samples, one trajectory-only), 1 test item
    return make_tiny_dataset(tmp_path_factory.mktemp("net") / "data", n=6, test=1)


def test_loss_falls_on_a_fixed_batch(tmp_path: Path) -> None:
    from predictor.synthetic import generate_dataset

    # a tiny seeded synthetic set; its 4 samples are one batch, so every step sees the same data
    data = tmp_path / "synthetic"
    generate_dataset(data, 4, seed=0, image_size=(64, 64), frames=4, test_fraction=0.0)
    result = train(data, tmp_path / "run", _config(epochs=5, batch_size=4), resume=False)
    totals = [row["total"] for row in result.history]
    assert result.steps == 5 and result.stopped_by == "epochs"
    assert totals[-1] < 0.8 * totals[0]
    for key in ("action", "object", "trajectory"):
        assert result.history[-1][key] < result.history[0][key], key
    # outputs: config, checkpoint, loss log (one row a step) and its curves
    out = tmp_path / "run"
    rows = list(csv.DictReader((out / "loss_log.csv").open()))
    assert len(rows) == 5 and tuple(rows[0]) == LOG_COLUMNS
    assert float(rows[-1]["total"]) == pytest.approx(totals[-1])
    assert (out / "loss_curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    recorded = json.loads((out / "config.json").read_text())
    assert recorded["model"]["num_objects"] == 20 and recorded["model"]["num_motions"] == 26
    assert recorded["train"]["batch_size"] == 4 and recorded["loss"]["trajectory"] == 10.0
    assert load_config(out / "config.json") == result.config


def test_resume_ends_with_the_same_weights(data: Path, tmp_path: Path) -> None:
    cfg = _config(epochs=2, batch_size=1, max_steps=6)  # 4 batches an epoch
    whole = train(data, tmp_path / "a", cfg)
    first = train(data, tmp_path / "b", replace(cfg, train=replace(cfg.train, max_steps=3)))
    assert first.stopped_by == "max_steps" and first.steps == 3  # stopped inside epoch 0
    ckpt = load_checkpoint(tmp_path / "b" / "checkpoint.pt")
    assert (ckpt.epoch, ckpt.batch_in_epoch, ckpt.step) == (0, 3, 3)
    rest = train(data, tmp_path / "b", cfg)
    assert rest.steps == whole.steps == 6
    a, b = whole.model.state_dict(), rest.model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert [r["total"] for r in rest.history] == [r["total"] for r in whole.history]
    with pytest.raises(ConfigError, match="other \\[model\\] settings"):
        train(data, tmp_path / "b", replace(cfg, model=NetConfig.tiny(transformer_layers=2)))


def test_checkpoint_reload_gives_identical_outputs(data: Path, tmp_path: Path) -> None:
    result = train(data, tmp_path / "run", _config(max_steps=1))
    model, labels, config = load_model(result.checkpoint)
    assert labels == result.vocab and config == result.config
    g = torch.Generator().manual_seed(0)
    frames = torch.rand(2, 4, 3, 64, 64, generator=g)
    images = torch.rand(2, 3, 64, 64, generator=g)
    motion = torch.tensor([0, 2])
    with torch.no_grad():
        want = result.model(frames, images, motion, images.flip(0))
        got = model(frames, images, motion, images.flip(0))
    for key in ("y_v", "h_v", "o_p", "h_p", "y_o", "h_n", "trajectory"):
        assert torch.equal(getattr(want, key), getattr(got, key)), key


def test_config_files_toml_and_json(tmp_path: Path) -> None:
    toml = tmp_path / "c.toml"
    toml.write_text(
        '[model]\nbackbone = "resnet18"\nimage_size = 64\nframes = 4\ntransformer_heads = 4\n'
        "trajectory_hidden = [32, 16]\n[loss]\ntrajectory = 5.0\n[train]\nlr = 0.001\n"
        "betas = [0.8, 0.9]\n"
    )
    cfg = load_config(toml)
    assert cfg.model.backbone == "resnet18" and cfg.model.trajectory_hidden == (32, 16)
    assert cfg.loss.trajectory == 5.0 and cfg.loss.margin_value == 2.0
    assert cfg.train.lr == 1e-3 and cfg.train.batch_size == 64 and cfg.train.betas == (0.8, 0.9)
    js = tmp_path / "c.json"
    js.write_text(json.dumps(cfg.to_dict()))
    assert load_config(js) == cfg
    defaults = load_config(None)
    assert (defaults.train.lr, defaults.train.batch_size) == (1e-4, 64)
    assert (defaults.loss.action, defaults.loss.margin, defaults.loss.object) == (1, 1, 1)
    assert (defaults.loss.trajectory, defaults.loss.margin_value) == (10, 2)
    bad = tmp_path / "bad.toml"
    bad.write_text("[train]\nlearning_rate = 0.1\n")
    with pytest.raises(ConfigError, match="learning_rate"):
        load_config(bad)
    with pytest.raises(ConfigError, match=".toml or .json"):
        load_config(tmp_path / "c.yaml")
    with pytest.raises(NetError, match="not found"):
        load_checkpoint(tmp_path / "none.pt")


@pytest.mark.parametrize(
    "text, needle",
    [
        ('[train]\nseed = "abc"\n', "train.seed = 'abc': expected a whole number"),
        ('[train]\nepochs = "3"\n', "train.epochs = '3': expected a whole number"),
        ("[train]\nepochs = 2.5\n", "train.epochs = 2.5: expected a whole number"),
        ('[train]\ncache = "no"\n', "train.cache = 'no': expected true or false"),
        ("[train]\nbetas = 5\n", "train.betas = 5: expected a list of 2 finite numbers"),
        ("[train]\nbetas = [0.9, 1.5]\n", "train.betas = [0.9, 1.5] must be two values"),
        ("[train]\nmax_minutes = nan\n", "train.max_minutes = nan: expected a finite number"),
        ("[train]\ngrad_clip = -1.0\n", "train.grad_clip = -1.0 must be >= 0"),
        ("[train]\ndevice = 5\n", "train.device = 5: expected text"),
        ('[model]\nimage_size = "64"\n', "model.image_size = '64': expected a whole number"),
        ("[model]\ntrajectory_hidden = 5\n", "model.trajectory_hidden = 5: expected a list"),
        ("[model]\ndropout = 1.5\n", "model.dropout = 1.5 must be within [0, 1)"),
        ("[loss]\naction = -1.0\n", "loss.action = -1.0 must be >= 0"),
        ('[loss]\nmargin_value = "x"\n', "loss.margin_value = 'x': expected a number"),
    ],
)
def test_config_values_of_the_wrong_type_or_range(tmp_path: Path, text: str, needle: str) -> None:
    """Each is a ConfigError naming the setting: no TypeError / AttributeError of a comparison,
    and no value let through (seed 'abc' failing in the loop, cache 'no' read as true, a
    negative loss weight)."""
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert needle in str(err.value)
