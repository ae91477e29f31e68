"""The options that fit the paper's configuration on one GPU (frozen / partly frozen backbone,
the Hotspots dilated layout, mixed precision, gradient accumulation, channels-last) and the
Table III / VI model switches (LSTM head, no video branch). Small ResNet-18 networks on CPU."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global \
        torch, \
        torchvision, \
        total_loss, \
        ConfigError, \
        IRMTNet, \
        NetConfig, \
        RunConfig, \
        TrainConfig, \
        _Dist, \
        _step
    torch = pytest.importorskip("torch")
    torchvision = pytest.importorskip("torchvision")
    from predictor.net.losses import total_loss
    from predictor.net.model import ConfigError, IRMTNet, NetConfig
    from predictor.net.train import RunConfig, TrainConfig, _Dist, _step


pytestmark = [pytest.mark.torch, pytest.mark.slow]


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


def _model(cfg: NetConfig, seed: int = 0) -> IRMTNet:
    torch.manual_seed(seed)
    return IRMTNet(cfg)


def test_dilated_layout_keeps_resnet_weights_and_stride_8() -> None:
    cfg = NetConfig.tiny(stage=4, dilated=True, transformer_heads=4)
    assert cfg.stride == 8 and cfg.grid == 8 and cfg.feature_dim == 512
    model = _model(cfg)
    feats = model.features(torch.rand(1, 3, 64, 64))
    assert feats.shape == (1, 512, 8, 8)
    # the parameter names and shapes are torchvision's: a ResNet state dict loads as is
    ref = torchvision.models.resnet18(weights=None).state_dict()
    body = model.backbone.body.state_dict()
    assert len(body) == len([k for k in ref if not k.startswith("fc.")])
    names = ["conv1", "bn1", None, None, "layer1", "layer2", "layer3", "layer4"]
    for key, value in body.items():
        idx, rest = key.split(".", 1)
        full = f"{names[int(idx)]}.{rest}"
        assert ref[full].shape == value.shape, key
    # the Hotspots dr50_n28 rule: first block of stage 3 (4) dilated 2 (4), the others not
    l3, l4 = model.backbone.body[6], model.backbone.body[7]
    assert l3[0].conv1.dilation == (2, 2) and l3[0].conv1.stride == (1, 1)
    assert l4[0].conv1.dilation == (4, 4) and l3[1].conv1.dilation == (1, 1)
    paper = NetConfig.hotspots_224()
    assert (paper.grid, paper.feature_dim, paper.image_size) == (28, 2048, 224)


def test_frozen_backbone_gets_no_gradient_and_keeps_statistics() -> None:
    cfg = NetConfig.tiny(freeze_backbone=True)
    model = _model(cfg).train()
    before = {k: v.clone() for k, v in model.backbone.state_dict().items()}
    x = _batch(cfg, 2)
    out = model(x["frames"], x["positive"], x["motion"], x["negative"])
    total_loss(out, x["action"], x["object"], x["trajectory"]).total.backward()
    assert all(p.grad is None for p in model.backbone.parameters())
    assert model.fc_o.weight.grad is not None and model.projection[0].weight.grad is not None
    after = model.backbone.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)  # BN running stats too
    assert model.parameter_count() < sum(p.numel() for p in model.parameters())


def test_train_from_stage_freezes_the_stem_and_earlier_stages() -> None:
    cfg = NetConfig.tiny(train_from_stage=3)
    assert cfg.frozen_modules == 6
    model = _model(cfg).train()
    x = _batch(cfg, 2)
    out = model(x["frames"], x["positive"], x["motion"], x["negative"])
    total_loss(out, x["action"], x["object"], x["trajectory"]).total.backward()
    body = model.backbone.body
    assert body[0].weight.grad is None and body[5][0].conv1.weight.grad is None  # stem, layer2
    assert body[6][0].conv1.weight.grad is not None  # layer3 trains
    assert not body[1].training and body[6].training
    with pytest.raises(ConfigError, match="train_from_stage"):
        NetConfig.tiny(train_from_stage=4)


def _grads(model: IRMTNet) -> dict[str, torch.Tensor]:
    return {n: p.grad.clone() for n, p in model.named_parameters() if p.grad is not None}


def test_accumulation_gives_the_full_batch_gradient() -> None:
    # frozen BatchNorm (eval statistics) and no dropout: micro-batches sum to the full batch
    cfg = NetConfig.tiny(freeze_backbone=True)
    x = _batch(cfg, 4, seed=3)
    grads = []
    items = []
    for parts in (1, 2, 4):
        model = _model(cfg, seed=1).train()
        config = RunConfig(model=cfg, train=TrainConfig(accumulate=parts, batch_size=4))
        scaler = torch.amp.GradScaler("cpu", enabled=False)
        items.append(_step(model, x, config, torch.device("cpu"), scaler, _Dist()))
        grads.append(_grads(model))
    for g in grads[1:]:
        assert g.keys() == grads[0].keys()
        for k in g:
            torch.testing.assert_close(g[k], grads[0][k], rtol=1e-4, atol=1e-6)
    assert items[1]["total"] == pytest.approx(items[0]["total"], rel=1e-5)


def test_bf16_autocast_step_is_close_to_fp32() -> None:
    cfg = NetConfig.tiny(freeze_backbone=True)
    x = _batch(cfg, 2, seed=5)
    totals = {}
    for precision in ("fp32", "bf16"):
        model = _model(cfg, seed=2).train()
        config = RunConfig(model=cfg, train=TrainConfig(precision=precision, batch_size=2))
        scaler = torch.amp.GradScaler("cpu", enabled=False)
        totals[precision] = _step(model, x, config, torch.device("cpu"), scaler, _Dist())["total"]
        assert all(torch.isfinite(g).all() for g in _grads(model).values())
    assert totals["bf16"] == pytest.approx(totals["fp32"], rel=0.05)
    with pytest.raises(ConfigError, match="precision"):
        TrainConfig(precision="fp8")


def test_channels_last_gives_the_same_features() -> None:
    cfg = NetConfig.tiny()
    model = _model(cfg).eval()
    x = torch.rand(2, 3, 64, 64, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        ref = model.features(x)
        model.to(memory_format=torch.channels_last)
        model.backbone.channels_last = True
        got = model.features(x)
    torch.testing.assert_close(got, ref, rtol=1e-4, atol=1e-5)


def test_no_video_branch_and_lstm_head() -> None:
    cfg = NetConfig.tiny(video_branch=False, trajectory_head="lstm")
    model = _model(cfg).train()
    assert not hasattr(model, "encoder") and hasattr(model, "lstm")
    x = _batch(cfg, 3)
    out = model(None, x["positive"], x["motion"], x["negative"])
    assert out.h_v is None and out.h_n is None  # no anchor: no margin term
    assert out.y_v.shape == (3, cfg.num_actions)
    assert out.trajectory.shape == (3, 31, 3)
    assert torch.count_nonzero(out.trajectory[:, 0]) == 0
    losses = total_loss(out, x["action"], x["object"], x["trajectory"])
    assert losses.margin.item() == 0.0
    losses.total.backward()
    assert model.lstm.weight_ih_l0.grad is not None and model.fc_v.weight.grad is not None
    with pytest.raises(ConfigError, match="no video branch"):
        model.video(x["frames"])
    with pytest.raises(ConfigError, match="trajectory_head"):
        NetConfig.tiny(trajectory_head="gru")
