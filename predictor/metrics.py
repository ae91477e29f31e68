"""Metrics of the paper's Section VI: heatmaps (KLD, SIM, AUC-Judd; Table II) and trajectories
(RMS_t, RMS_p; eqs. 8-9, Tables III and V), plus the center-bias baseline. numpy only.

Heatmap metrics follow the MIT saliency benchmark's reference code (Bylinskii et al. [28]),
repository ``cvzoya/saliency``, folder ``code_forMetrics/``: ``KLdiv.m`` (commit 3c4d2448),
``similarity.m`` (commit 3e3f9ec4) and ``AUC_Judd.m`` (commits 3c4d2448 / 26e7105b, which agree
on the computation). ``protocol="hotspots"`` instead reproduces the evaluation of the Hotspots
code (Nagarajan et al. [4], repository ``Tushar-N/interaction-hotspots``, ``utils/evaluation.py``,
``Evaluator.score``), which Table II's Hotspot and HAG-Net rows were scored with: the prediction
divided by its maximum, blurred by ``cv2.GaussianBlur(pred, (5, 5), 0)``, the metrics computed
with eps = 1e-12 and SIM without min-max normalisation, and the ground truth binarised at half
its maximum for AUC-J. That evaluator also resizes every map to 28 × 28 (bilinear, its
``--res`` default) first; do that with :func:`resize_bilinear` before calling the metrics.

Maps are (H, W) arrays of the same shape (the reference code resizes the prediction to the
ground truth's size; here a shape mismatch raises, resize first). Inputs are never modified.
Degenerate cases return ``nan`` exactly where the reference code does (SIM of a constant
non-zero map, AUC-J without fixations or of a constant map without jitter); invalid inputs
(wrong shapes, NaN/inf, negative values where a density is expected) raise
:class:`~predictor.errors.MetricInputError`.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from predictor.errors import MetricInputError

__all__ = [
    "HOTSPOTS_EPS",
    "MATLAB_EPS",
    "Protocol",
    "auc_judd",
    "blur5",
    "center_bias",
    "gaussian_blur",
    "hotspots_center_bias",
    "kld",
    "resize_bilinear",
    "rms_p",
    "rms_t",
    "separable",
    "sim",
]

Protocol = Literal["mit", "hotspots"]

MATLAB_EPS = 2.220446049250313e-16
"""MATLAB's ``eps`` (= ``np.finfo(float).eps``), used by ``KLdiv.m``."""

HOTSPOTS_EPS = 1e-12
"""The eps of the Hotspots evaluation code."""

_FWHM_TO_SIGMA = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


# --------------------------------------------------------------------------------------------
# input checks


def _map(a: object, name: str) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != 2 or arr.size == 0 or not np.issubdtype(arr.dtype, np.number):
        if arr.dtype == bool and arr.ndim == 2 and arr.size:
            return arr.astype(np.float64)
        raise MetricInputError(
            f"{name} must be a non-empty (H, W) numeric map, got shape {arr.shape} "
            f"dtype {arr.dtype}"
        )
    arr = arr.astype(np.float64)  # a copy: callers' arrays are never changed
    if not np.all(np.isfinite(arr)):
        raise MetricInputError(f"{name} holds NaN or inf")
    return arr


def _pair(pred: object, gt: object, gt_name: str = "gt") -> tuple[np.ndarray, np.ndarray]:
    p, g = _map(pred, "pred"), _map(gt, gt_name)
    if p.shape != g.shape:
        raise MetricInputError(
            f"pred has shape {p.shape} and {gt_name} {g.shape}; resize the prediction to the "
            "ground truth's size first (predictor.metrics.resize_bilinear)"
        )
    return p, g


def _check_protocol(protocol: str) -> None:
    if protocol not in ("mit", "hotspots"):
        raise MetricInputError(f"protocol must be 'mit' or 'hotspots', got {protocol!r}")


# --------------------------------------------------------------------------------------------
# image operations


def blur5(a: np.ndarray) -> np.ndarray:
    """``cv2.GaussianBlur(a, (5, 5), 0)`` in numpy: the separable kernel [1, 4, 6, 4, 1] / 16
    (OpenCV's fixed kernel for ksize 5 and sigma 0) with OpenCV's default border
    BORDER_REFLECT_101. Used by the Hotspots protocol."""
    m = _map(a, "map")
    k = np.array([1.0, 4.0, 6.0, 4.0, 1.0]) / 16.0
    return separable(m, k)


def separable(m: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``m`` (H, W) filtered along both axes by the 1-D kernel ``k`` (odd length, summing to 1),
    borders reflected as OpenCV's BORDER_REFLECT_101."""
    r = len(k) // 2
    out = m
    for axis in (0, 1):
        if out.shape[axis] == 1:
            continue  # reflect-101 of a single row/column is itself: the kernel sums to 1
        pad = [(0, 0), (0, 0)]
        pad[axis] = (r, r)
        padded = np.pad(out, pad, mode="reflect")  # numpy 'reflect' == BORDER_REFLECT_101
        n = out.shape[axis]
        acc = np.zeros_like(out)
        for i, w in enumerate(k):
            sl = [slice(None), slice(None)]
            sl[axis] = slice(i, i + n)
            acc += w * padded[tuple(sl)]
        out = acc
    return out


def gaussian_blur(a: np.ndarray, sigma: float) -> np.ndarray:
    """Blur a map with a normalised Gaussian of standard deviation ``sigma`` [px], truncated at
    3 sigma, reflect-101 borders. ``sigma <= 0`` returns a copy."""
    m = _map(a, "map")
    if not math.isfinite(sigma):
        raise MetricInputError(f"sigma must be finite, got {sigma!r}")
    if sigma <= 0:
        return m
    r = max(1, math.ceil(3.0 * sigma))
    x = np.arange(-r, r + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return separable(m, k / k.sum())


def resize_bilinear(a: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Resize a map to ``shape`` = (H, W) by bilinear interpolation with half-pixel centres
    (``torch.nn.functional.interpolate(mode="bilinear", align_corners=False)`` without
    antialiasing, as the Hotspots evaluator uses to bring maps to 28 × 28)."""
    m = _map(a, "map")
    out_h, out_w = (int(v) for v in shape)
    if out_h < 1 or out_w < 1:
        raise MetricInputError(f"shape must be two positive integers, got {shape!r}")

    def axis(n_in: int, n_out: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        src = (np.arange(n_out) + 0.5) * (n_in / n_out) - 0.5
        src = np.maximum(src, 0.0)
        i0 = np.minimum(np.floor(src).astype(np.int64), n_in - 1)
        i1 = np.minimum(i0 + 1, n_in - 1)
        return i0, i1, src - i0

    r0, r1, wr = axis(m.shape[0], out_h)
    c0, c1, wc = axis(m.shape[1], out_w)
    top = m[r0][:, c0] * (1 - wc) + m[r0][:, c1] * wc
    bottom = m[r1][:, c0] * (1 - wc) + m[r1][:, c1] * wc
    return top * (1 - wr)[:, None] + bottom * wr[:, None]


def _hotspots_pred(p: np.ndarray) -> np.ndarray:
    """The Hotspots evaluator's preprocessing of a prediction: divide by (max + 1e-12), blur."""
    return blur5(p / (p.max() + HOTSPOTS_EPS))


# --------------------------------------------------------------------------------------------
# heatmap metrics


def kld(pred: np.ndarray, gt: np.ndarray, *, protocol: Protocol = "mit") -> float:
    """Kullback-Leibler divergence KL(gt || pred) of two maps seen as distributions (lower is
    better; Table II's KLD).

    ``protocol="mit"`` follows ``KLdiv.m`` of cvzoya/saliency: each map that is not all zero is
    divided by its sum; then ``sum(gt * log(eps + gt / (pred + eps)))`` with eps = MATLAB's
    ``eps`` = 2.2204e-16.

    ``protocol="hotspots"`` follows ``Evaluator.score`` + ``KLD`` of Tushar-N/interaction-hotspots:
    ``pred`` is divided by (its max + 1e-12) and blurred (:func:`blur5`); an all-zero ``gt``
    becomes uniform; both are divided by (sum + 1e-12); then
    ``sum(gt * log(gt / (pred + 1e-12) + 1e-12))``.

    Args:
        pred: (H, W) predicted map, >= 0.
        gt: (H, W) ground-truth density, >= 0.

    Raises:
        MetricInputError: Shapes differ, maps are not 2-D, hold NaN/inf or negative values.
    """
    _check_protocol(protocol)
    p, g = _pair(pred, gt)
    if p.min() < 0 or g.min() < 0:
        raise MetricInputError(
            "kld needs non-negative maps (densities); clip or shift the prediction (e.g. a ReLU "
            "heatmap) before scoring"
        )
    if protocol == "mit":
        eps = MATLAB_EPS
        if np.any(p):
            p = p / p.sum()
        if np.any(g):
            g = g / g.sum()
        return float(np.sum(g * np.log(eps + g / (p + eps))))
    p = _hotspots_pred(p)
    if g.sum() == 0:
        g = np.full(g.shape, 1.0 / g.size)
    eps = HOTSPOTS_EPS
    p = p / (p.sum() + eps)
    g = g / (g.sum() + eps)
    return float(np.sum(g * np.log(g / (p + eps) + eps)))


def sim(pred: np.ndarray, gt: np.ndarray, *, protocol: Protocol = "mit") -> float:
    """Similarity (histogram intersection) of two maps, in [0, 1] (higher is better; Table II's
    SIM).

    ``protocol="mit"`` follows ``similarity.m`` of cvzoya/saliency: each map that is not all
    zero is min-max normalised to [0, 1], then divided by its sum; the score is
    ``sum(min(pred, gt))``. A constant non-zero map gives 0/0 there, and ``nan`` here too.

    ``protocol="hotspots"`` follows ``Evaluator.score`` + ``SIM`` of Tushar-N/interaction-hotspots:
    ``pred`` divided by (max + 1e-12) and blurred (:func:`blur5`); an all-zero ``gt`` becomes
    uniform; both divided by (sum + 1e-12), **without** min-max normalisation; then
    ``sum(min(pred, gt))``.

    Args:
        pred: (H, W) predicted map.
        gt: (H, W) ground-truth map.
    """
    _check_protocol(protocol)
    p, g = _pair(pred, gt)
    if protocol == "mit":
        maps = []
        for m in (p, g):
            if np.any(m):
                span = m.max() - m.min()
                if span == 0:
                    return math.nan  # (m - min) / 0 in similarity.m: all NaN -> score NaN
                m = (m - m.min()) / span
                m = m / m.sum()
            maps.append(m)
        return float(np.sum(np.minimum(maps[0], maps[1])))
    if p.min() < 0 or g.min() < 0:
        raise MetricInputError("sim with protocol='hotspots' needs non-negative maps")
    p = _hotspots_pred(p)
    if g.sum() == 0:
        g = np.full(g.shape, 1.0 / g.size)
    eps = HOTSPOTS_EPS
    p = p / (p.sum() + eps)
    g = g / (g.sum() + eps)
    return float(np.sum(np.minimum(p, g)))


def auc_judd(
    pred: np.ndarray,
    fixations: np.ndarray,
    *,
    protocol: Protocol = "mit",
    jitter: bool = True,
    rng: np.random.Generator | None = None,
) -> float:
    """AUC-Judd: area under the ROC curve of ``pred`` classifying fixated pixels (higher is
    better, 0.5 is chance; Table II's AUC-J).

    ``protocol="mit"`` follows ``AUC_Judd.m`` of cvzoya/saliency: a pixel is fixated where
    ``fixations > 0``; with ``jitter`` (the reference's default, ``jitter = 1``) uniform noise in
    [0, 1e-7) is added to ``pred`` to break ties; ``pred`` is min-max normalised; the
    thresholds are the prediction's values at the fixated pixels, in descending order; for the
    i-th threshold t, TP rate = i / N_fix and FP rate = (#{pred >= t} - i) / (N_pixels - N_fix),
    with the end points (0, 0) and (1, 1); the score is the trapezoidal area.

    ``protocol="hotspots"`` follows ``Evaluator.score`` + ``AUC_Judd`` of
    Tushar-N/interaction-hotspots: ``fixations`` is then the **ground-truth heatmap**, binarised
    as ``gt / gt.max() + 1e-12 > 0.5`` (half its maximum); ``pred`` is divided by
    (max + 1e-12) and blurred (:func:`blur5`), jittered as above, min-max normalised with
    1e-12 added to the range, and scored the same way.

    Args:
        pred: (H, W) predicted map.
        fixations: (H, W) fixation map (MIT: > 0 means fixated, e.g.
            :func:`predictor.dataset.fixation_map`), or for ``"hotspots"`` the ground-truth
            heatmap.
        jitter: Add the tie-breaking noise (both reference codes do by default). Without it,
            ties between fixated and other pixels count as above threshold.
        rng: Source of the jitter; ``None`` uses ``numpy.random.default_rng(0)`` so that scores
            are reproducible (the references use the global generator).

    Returns:
        The area in [0, 1]; ``nan`` where the reference gives NaN: no fixated pixel, or a
        constant ``pred`` without jitter (MIT protocol).
    """
    _check_protocol(protocol)
    p, f = _pair(pred, fixations, "fixations")
    if protocol == "hotspots":
        if f.max() > 0:
            f = f / f.max() + HOTSPOTS_EPS
        fixated = f > 0.5
        p = _hotspots_pred(p)
    else:
        fixated = f > 0
    if not np.any(fixated):
        return math.nan
    if jitter:
        gen = rng if rng is not None else np.random.default_rng(0)
        p = p + gen.random(p.shape) / 1e7
    span = p.max() - p.min()
    if protocol == "hotspots":
        p = (p - p.min()) / (span + HOTSPOTS_EPS)
    else:
        if span == 0:
            return math.nan
        p = (p - p.min()) / span
    s = p.ravel()
    s_fix = s[fixated.ravel()]
    n_fix, n_pix = s_fix.size, s.size
    if n_fix == n_pix:
        return math.nan  # every pixel fixated: FP rate is 0/0 in the reference code
    thresholds = np.sort(s_fix)[::-1]
    # #{s >= t} for every threshold at once (ties count as above, as in `S >= thresh`)
    above = n_pix - np.searchsorted(np.sort(s), thresholds, side="left")
    i = np.arange(1, n_fix + 1)
    tp = np.concatenate([[0.0], i / n_fix, [1.0]])
    fp = np.concatenate([[0.0], (above - i) / (n_pix - n_fix), [1.0]])
    return float(np.sum((fp[1:] - fp[:-1]) * (tp[1:] + tp[:-1]) / 2.0))


# --------------------------------------------------------------------------------------------
# baselines


def center_bias(shape: tuple[int, int], sigma: float | None = None) -> np.ndarray:
    """The center-bias baseline of Table II: a Gaussian centred on the image, peak 1.

    Args:
        shape: (H, W) [px].
        sigma: Standard deviation [px]; default: the Hotspots baseline's width, a full width at
            half maximum of a quarter of the image (``fwhm = min(H, W) / 4``, i.e.
            sigma = 0.1062 · min(H, W)).

    Returns:
        (H, W) float64 map, ``exp(-((r - rc)^2 + (c - cc)^2) / (2 sigma^2))`` with the centre
        (rc, cc) = ((H - 1) / 2, (W - 1) / 2). (:func:`hotspots_center_bias` is that code's exact
        224 × 224 map, off-centre by half a pixel and cut off beyond one fwhm.)
    """
    h, w = (int(v) for v in shape)
    if h < 1 or w < 1:
        raise MetricInputError(f"shape must be two positive integers, got {shape!r}")
    if sigma is None:
        sigma = min(h, w) / 4.0 * _FWHM_TO_SIGMA
    if not (math.isfinite(sigma) and sigma > 0):
        raise MetricInputError(f"sigma must be a positive number of pixels, got {sigma!r}")
    r = (np.arange(h) - (h - 1) / 2.0)[:, None]
    c = (np.arange(w) - (w - 1) / 2.0)[None, :]
    return np.exp(-(r**2 + c**2) / (2.0 * sigma**2))


def hotspots_center_bias() -> np.ndarray:
    """The exact center-bias map of the Hotspots code (``Baselines.gaussian`` in
    Tushar-N/interaction-hotspots ``utils/evaluation.py``): a 225 × 225 delta at (112, 112)
    convolved with a 112 × 112 Gaussian kernel of fwhm 56 centred at (56, 56), padding 55,
    giving a 224 × 224 map equal to ``exp(-4 ln 2 ((111 - i)^2 + (111 - j)^2) / 56^2)`` for
    56 <= i, j <= 167 and 0 elsewhere. Resize it to the evaluation size (28 × 28 there) with
    :func:`resize_bilinear`."""
    idx = np.arange(224)
    inside = (idx >= 56) & (idx <= 167)
    g = np.where(inside, np.exp(-4.0 * math.log(2.0) * (111.0 - idx) ** 2 / 56.0**2), 0.0)
    return g[:, None] * g[None, :]


# --------------------------------------------------------------------------------------------
# trajectory metrics


def _traj_pair(pred: object, gt: object) -> tuple[np.ndarray, np.ndarray]:
    p, g = np.asarray(pred, dtype=np.float64), np.asarray(gt, dtype=np.float64)
    if p.shape != g.shape or p.ndim < 2 or p.shape[-1] != 3 or p.shape[-2] < 1:
        raise MetricInputError(
            f"trajectories must have the same shape (..., M, 3), got pred {p.shape} and "
            f"gt {g.shape}"
        )
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(g))):
        raise MetricInputError("trajectories hold NaN or inf")
    return p, g


def rms_t(pred: np.ndarray, gt: np.ndarray) -> float | np.ndarray:
    """Trajectory-level error of eq. (8): ``sum_i ||pred_i - gt_i||_2`` over the M points.

    Despite its name this is a **sum** of per-point Euclidean distances (not a root mean
    square); units are those of the input ([m] for trajectories; Table III reports cm).

    Args:
        pred, gt: (M, 3) trajectories, or stacks (..., M, 3) of them.

    Returns:
        A float for (M, 3) inputs, else an array of the leading shape.
    """
    p, g = _traj_pair(pred, gt)
    out = np.linalg.norm(p - g, axis=-1).sum(axis=-1)
    return float(out) if out.ndim == 0 else out


def rms_p(pred: np.ndarray, gt: np.ndarray) -> float | np.ndarray:
    """Point-level error of eq. (9): RMS_t / M, the mean per-point Euclidean distance (same units
    as the input; Tables III and V report cm)."""
    p, g = _traj_pair(pred, gt)
    out = np.linalg.norm(p - g, axis=-1).mean(axis=-1)
    return float(out) if out.ndim == 0 else out
