"""Eq. 4 (the interaction region) against a direct autograd computation."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global \
        torch, \
        VARIANTS, \
        gradient_heatmap, \
        heatmap_from_features, \
        resize_heatmap, \
        IRMTNet, \
        NetConfig, \
        NetError
    torch = pytest.importorskip("torch")
    from predictor.net.heatmap import (
        VARIANTS,
        gradient_heatmap,
        heatmap_from_features,
        resize_heatmap,
    )
    from predictor.net.model import IRMTNet, NetConfig, NetError


pytestmark = pytest.mark.torch


@pytest.fixture(scope="module")
def model() -> IRMTNet:
    torch.manual_seed(3)
    m = IRMTNet(NetConfig.tiny(image_size=96))  # n = 6
    return m.eval()


def _direct(model: IRMTNet, o_p: torch.Tensor, action, obj, with_object: bool) -> torch.Tensor:
    """Eq. 4 sample by sample: separate gradients of y_v and y_o, summed, ⊙ o_p, ReLU, Σ_k."""
    maps = []
    for b in range(o_p.shape[0]):
        o = o_p[b : b + 1].clone().requires_grad_(True)
        out = model.static_from_features(o)
        (g_v,) = torch.autograd.grad(out.y_v[0, action[b]], o, retain_graph=True)
        g = g_v
        if with_object:
            (g_o,) = torch.autograd.grad(out.y_o[0, obj[b]], o)
            g = g_v + g_o
        h = torch.zeros(o.shape[-2:])
        for k in range(o.shape[1]):  # the sum over channels k of eq. 4, written out
            h += torch.relu(g[0, k] * o[0, k].detach())
        maps.append(h)
    return torch.stack(maps)


def test_eq4_matches_direct_autograd(model: IRMTNet) -> None:
    g = torch.Generator().manual_seed(0)
    images = torch.rand(3, 3, 96, 96, generator=g)
    action, obj = torch.tensor([0, 5, 11]), torch.tensor([2, 7, 30])
    with torch.no_grad():
        o_p = model.features(images)
    for variant in VARIANTS:
        got = heatmap_from_features(model, o_p, action, obj, variant)
        want = _direct(model, o_p, action, obj, with_object=variant == "v+c")
        assert got.shape == (3, 6, 6)
        assert torch.allclose(got, want, rtol=1e-5, atol=1e-7), variant
        assert got.min() >= 0 and got.sum() > 0
    v = heatmap_from_features(model, o_p, action, obj, "v")
    vc = heatmap_from_features(model, o_p, action, obj, "v+c")
    assert not torch.allclose(v, vc)  # the object gradient changes the map


def test_eq4_differs_from_gradcam_order(model: IRMTNet) -> None:
    """Eq. 4 applies ReLU per channel before the sum (not Grad-CAM's ReLU of the sum)."""
    g = torch.Generator().manual_seed(1)
    images = torch.rand(1, 3, 96, 96, generator=g)
    action, obj = torch.tensor([1]), torch.tensor([1])
    with torch.no_grad():
        o_p = model.features(images)
    got = heatmap_from_features(model, o_p, action, obj, "v+c")
    o = o_p.clone().requires_grad_(True)
    out = model.static_from_features(o)
    (grad,) = torch.autograd.grad(out.y_v[0, 1] + out.y_o[0, 1], o)
    relu_of_sum = torch.relu((grad * o_p).sum(1))
    assert torch.all(got >= relu_of_sum - 1e-7)
    assert not torch.allclose(got, relu_of_sum)


def test_gradient_heatmap_resizes_batch_independent_and_keeps_mode(model: IRMTNet) -> None:
    g = torch.Generator().manual_seed(2)
    images = torch.rand(2, 3, 96, 96, generator=g)
    action, obj = torch.tensor([3, 4]), torch.tensor([5, 6])
    model.train()
    both = gradient_heatmap(model, images, action, obj, "v+c", size=(50, 70))
    assert model.training  # restored
    model.eval()
    assert both.shape == (2, 50, 70) and both.min() >= 0
    one = gradient_heatmap(model, images[1:], action[1:], obj[1:], "v+c", size=(50, 70))
    assert torch.allclose(both[1:], one, rtol=1e-5, atol=1e-7)
    default = gradient_heatmap(model, images, action, obj, "v")
    assert default.shape == (2, 96, 96)


def test_resize_heatmap_is_bilinear() -> None:
    heat = torch.tensor([[[0.0, 1.0], [2.0, 3.0]]])
    out = resize_heatmap(heat, (4, 4))
    assert out.shape == (1, 4, 4)
    assert out[0, 0, 0].item() == pytest.approx(0.0)
    # align_corners=False: output centres sample the input at -0.25 (clamped), 0.25, 0.75,
    # 1.25 (clamped); the map is f(row, col) = 2 row + col
    assert out[0, 1, 1].item() == pytest.approx(0.75)
    assert out[0, 1, 2].item() == pytest.approx(1.25)
    assert out[0, 3, 3].item() == pytest.approx(3.0)


def test_variant_errors(model: IRMTNet) -> None:
    o_p = torch.rand(1, 256, 6, 6)
    with pytest.raises(NetError, match="needs the object"):
        heatmap_from_features(model, o_p, torch.tensor([0]), None, "v+c")
    with pytest.raises(NetError, match="not known"):
        heatmap_from_features(model, o_p, torch.tensor([0]), torch.tensor([0]), "x")  # type: ignore[arg-type]
    with pytest.raises(NetError, match="needs the object"):
        heatmap_from_features(model, o_p, torch.tensor([0]), None, "c")


def test_gradient_from_c_alone_adds_up(model: IRMTNet) -> None:
    # eq. 4 is linear in the gradient before the ReLU: grad(v) + grad(c) = grad(v+c), so
    # where both single-source maps' element-wise terms are positive the sums agree; check
    # the pre-ReLU identity through the three maps' definitions on random features.
    torch.manual_seed(4)
    o_p = torch.rand(2, 256, 6, 6)
    a, c = torch.tensor([1, 2]), torch.tensor([0, 3])
    hv = heatmap_from_features(model, o_p, a, c, "v")
    hc = heatmap_from_features(model, o_p, a, c, "c")
    hvc = heatmap_from_features(model, o_p, a, c, "v+c")
    assert hc.shape == (2, 6, 6) and bool((hc >= 0).all())
    assert not torch.allclose(hc, hv)
    # ReLU(x + y) <= ReLU(x) + ReLU(y), element-wise, hence for the channel sums
    assert bool((hvc <= hv + hc + 1e-6).all())
