"""Tables II/III/V: the evaluation's rows against the metrics computed directly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from predictor import dataset as ds
from predictor import metrics
from tests.predictor.net.test_data import make_tiny_dataset


@pytest.fixture(scope="module", autouse=True)
def _torch_imports() -> None:
    """torch, and what imports it, loaded when a test of this module runs: not at collection."""
    global \
        torch, \
        Labels, \
        to_tensor_image, \
        CENTER_BIAS, \
        METHOD_NAMES, \
        evaluate, \
        gradient_heatmap, \
        IRMTNet, \
        NetConfig, \
        NetError
    torch = pytest.importorskip("torch")
    from predictor.net.data import Labels, to_tensor_image
    from predictor.net.evaluate import CENTER_BIAS, METHOD_NAMES, evaluate
    from predictor.net.heatmap import gradient_heatmap
    from predictor.net.model import IRMTNet, NetConfig, NetError


pytestmark = pytest.mark.torch


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, IRMTNet, Labels]:
    root = make_tiny_dataset(tmp_path_factory.mktemp("eval") / "data", n=9, test=3)
    info = ds.load_info(root)
    labels = Labels(info.actions, info.objects, info.motions)
    torch.manual_seed(0)
    model = IRMTNet(NetConfig.tiny(num_actions=2, num_objects=3, num_motions=3)).eval()
    return root, model, labels


def test_rows_equal_direct_metrics(setup: tuple[Path, IRMTNet, Labels]) -> None:
    root, model, labels = setup
    result = evaluate(model, labels, root, "test", batch_size=2)
    samples = ds.load_samples(root, "test")
    assert set(result.region) == {CENTER_BIAS, METHOD_NAMES["v"], METHOD_NAMES["v+c"]}
    cb, net, base = [], [], []
    means = {}
    for s in ds.load_samples(root, "train"):
        means.setdefault(s.motion, []).append(ds.load_trajectory(root, s))
    for s in samples:
        img = ds.load_positive(root, s)
        gt = ds.load_heatmap(root, s)
        fix = ds.fixation_map(ds.load_fixations(root, s), gt.shape)
        cbm = metrics.center_bias(gt.shape)
        cb.append((metrics.kld(cbm, gt), metrics.sim(cbm, gt), metrics.auc_judd(cbm, fix)))
        a, o, m = (labels.index(k, getattr(s, k[:-1])) for k in ("actions", "objects", "motions"))
        x = to_tensor_image(img, 64)[None]
        heat = gradient_heatmap(model, x, torch.tensor([a]), torch.tensor([o]), "v+c", gt.shape)
        pred = heat[0].double().numpy()
        net.append((metrics.kld(pred, gt), metrics.sim(pred, gt), metrics.auc_judd(pred, fix)))
        with torch.no_grad():
            traj = model.trajectory(model.static(x).h, torch.tensor([m]))[0].double().numpy()
        truth = ds.load_trajectory(root, s)
        net_t = (metrics.rms_t(traj, truth), metrics.rms_p(traj, truth))
        base.append(metrics.rms_p(np.mean(means[s.motion], axis=0), truth))
    want_cb, want_net = np.mean(cb, axis=0), np.mean(net, axis=0)
    got_cb, got_net = result.region[CENTER_BIAS], result.region[METHOD_NAMES["v+c"]]
    assert got_cb.count == got_net.count == 3
    assert [got_cb.kld, got_cb.sim, got_cb.auc_j] == pytest.approx(want_cb.tolist(), rel=1e-9)
    assert [got_net.kld, got_net.sim, got_net.auc_j] == pytest.approx(want_net.tolist(), rel=1e-5)
    assert result.trajectory["Per-motion mean"].rms_p == pytest.approx(np.mean(base), rel=1e-12)
    assert result.trajectory["IRMT-Net"].count == 3
    assert result.trajectory["IRMT-Net"].rms_p * 31 == pytest.approx(
        result.trajectory["IRMT-Net"].rms_t, rel=1e-12
    )
    assert net_t[1] * 31 == pytest.approx(net_t[0])
    # Table V has a row per motion of the split, its methods those of Table III
    assert set(result.per_motion) == {s.motion for s in samples}
    assert sum(result.motion_counts.values()) == 3
    titles = [t for t, _, _ in result.tables()]
    assert titles[0].startswith("Table II") and titles[2].startswith("Table V")
    assert "Center bias" in result.format_text()


def test_hotspots_protocol_and_errors(setup: tuple[Path, IRMTNet, Labels]) -> None:
    root, model, labels = setup
    result = evaluate(model, labels, root, "test", protocol="hotspots", reference_split=None)
    assert result.protocol == "hotspots" and set(result.trajectory) == {"IRMT-Net"}
    s = ds.load_samples(root, "test")[0]
    gt = ds.load_heatmap(root, s)
    cbm = metrics.resize_bilinear(metrics.hotspots_center_bias(), gt.shape)
    g28 = metrics.resize_bilinear(gt, (28, 28))
    c28 = metrics.resize_bilinear(cbm, (28, 28))
    one = metrics.kld(c28, g28, protocol="hotspots")
    assert np.isfinite(result.region[CENTER_BIAS].kld) and one > 0
    with pytest.raises(NetError, match="protocol"):
        evaluate(model, labels, root, "test", protocol="judd")
    with pytest.raises(NetError, match="no sample"):
        evaluate(model, labels, root, "val")
