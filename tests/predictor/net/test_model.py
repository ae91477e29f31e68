"""IRMT-Net shapes (Section V), configuration checks and local backbone weights."""

from __future__ import annotations

import logging

import pytest

from predictor.errors import PredictionError


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global torch, torchvision, total_loss, ConfigError, IRMTNet, NetConfig, l2_pool
    torch = pytest.importorskip("torch")
    torchvision = pytest.importorskip("torchvision")
    from predictor.net.losses import total_loss
    from predictor.net.model import ConfigError, IRMTNet, NetConfig, l2_pool


pytestmark = pytest.mark.torch


def _batch(cfg: NetConfig, b: int, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    s = cfg.image_size
    return {
        "frames": torch.rand(b, cfg.frames, 3, s, s, generator=g),
        "positive": torch.rand(b, 3, s, s, generator=g),
        "negative": torch.rand(b, 3, s, s, generator=g),
        "motion": torch.arange(b) % cfg.num_motions,
        "action": torch.arange(b) % cfg.num_actions,
        "object": torch.arange(b) % cfg.num_objects,
        "trajectory": torch.rand(b, cfg.points, 3, generator=g) * 0.1,
    }


def _forward_backward(cfg: NetConfig, b: int) -> None:
    torch.manual_seed(0)
    model = IRMTNet(cfg)
    x = _batch(cfg, b)
    out = model(x["frames"], x["positive"], x["motion"], x["negative"])
    n, d = cfg.grid, cfg.feature_dim
    assert out.y_v.shape == (b, cfg.num_actions)
    assert out.h_v.shape == (b, d)
    assert out.o_p.shape == (b, d, n, n)
    assert out.h_p.shape == (b, d)
    assert out.h_n.shape == (b, d)
    assert out.y_o.shape == (b, cfg.num_objects)
    assert out.trajectory.shape == (b, cfg.points, 3)
    losses = total_loss(out, x["action"], x["object"], x["trajectory"])
    losses.total.backward()
    assert torch.isfinite(losses.total)
    for name, p in model.named_parameters():
        assert p.grad is not None, name
    # the video branch's intermediate shapes: b_t (n, n, d), l_t (1, d), Q (T, d)
    with torch.no_grad():
        b_t = model.features(x["frames"][0])
        assert b_t.shape == (cfg.frames, d, n, n)
        assert l2_pool(b_t).shape == (cfg.frames, d)
        assert model.fc_e.weight.shape == (1, cfg.frames)  # W_e, 1 x T (eq. 1)


def test_tiny_forward_backward_shapes() -> None:
    cfg = NetConfig.tiny()
    assert (cfg.grid, cfg.feature_dim) == (4, 256)
    _forward_backward(cfg, 3)


@pytest.mark.slow
def test_paper_configuration_forward_backward_batch_of_two() -> None:
    cfg = NetConfig()  # ResNet-50 stage 3, 448 px, T = 16, d = 1024, M = 31
    assert (cfg.backbone, cfg.stage, cfg.image_size, cfg.frames) == ("resnet50", 3, 448, 16)
    assert (cfg.grid, cfg.feature_dim, cfg.points) == (28, 1024, 31)
    _forward_backward(cfg, 2)


def test_without_negative_images() -> None:
    cfg = NetConfig.tiny()
    torch.manual_seed(0)
    model = IRMTNet(cfg)
    x = _batch(cfg, 2)
    out = model(x["frames"], x["positive"], x["motion"])
    assert out.h_n is None
    assert total_loss(out, x["action"], x["object"], x["trajectory"]).margin.item() == 0.0


def test_l2_pool_value() -> None:
    x = torch.tensor([[[[3.0, 4.0], [0.0, 0.0]]]])  # sqrt((9 + 16) / 4) = 2.5
    assert l2_pool(x).item() == pytest.approx(2.5, abs=1e-5)


def test_config_errors_name_the_setting() -> None:
    with pytest.raises(ConfigError, match="model.backbone"):
        NetConfig(backbone="vgg")
    with pytest.raises(ConfigError, match="model.image_size"):
        NetConfig.tiny(image_size=70)
    with pytest.raises(ConfigError, match="transformer_heads"):
        NetConfig.tiny(transformer_heads=7)
    with pytest.raises(ConfigError, match="unknown"):
        NetConfig.from_dict({"backbone": "resnet18", "colour": "red"})
    assert issubclass(ConfigError, PredictionError)
    cfg = NetConfig.tiny()
    assert NetConfig.from_dict(cfg.to_dict()) == cfg


def test_wrong_input_shape_is_reported() -> None:
    model = IRMTNet(NetConfig.tiny())
    with pytest.raises(ConfigError, match=r"\(N, 3, 64, 64\)"):
        model.static(torch.zeros(1, 3, 32, 32))
    with pytest.raises(ConfigError, match="frames have shape"):
        model.video(torch.zeros(1, 3, 3, 64, 64))


def test_backbone_weights_from_local_file(tmp_path, caplog) -> None:
    torch.manual_seed(1)
    reference = torchvision.models.resnet18(weights=None)
    path = tmp_path / "resnet18.pth"
    torch.save(reference.state_dict(), path)
    with caplog.at_level(logging.WARNING, logger="predictor.net.model"):
        model = IRMTNet(NetConfig.tiny(backbone_weights=str(path)))
    assert "random weights" not in caplog.text
    assert torch.equal(model.backbone.body[0].weight, reference.conv1.weight)
    assert torch.equal(model.backbone.body[6][1].conv2.weight, reference.layer3[1].conv2.weight)
    with caplog.at_level(logging.WARNING, logger="predictor.net.model"):
        IRMTNet(NetConfig.tiny())
    assert "random weights" in caplog.text
    with pytest.raises(ConfigError, match="not a file"):
        IRMTNet(NetConfig.tiny(backbone_weights=str(tmp_path / "missing.pth")))
    torch.save(torchvision.models.resnet50(weights=None).state_dict(), tmp_path / "r50.pth")
    with pytest.raises(ConfigError, match="does not fit") as info:
        IRMTNet(NetConfig.tiny(backbone_weights=str(tmp_path / "r50.pth")))
    # the mismatched layers are named, with both shapes
    assert "layer1.0.conv1.weight (64, 64, 1, 1) vs (64, 64, 3, 3)" in str(info.value)
