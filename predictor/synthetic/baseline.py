"""The per-motion mean trajectory baseline: the best a model that ignores the image can do."""

from __future__ import annotations

import os

import numpy as np

from predictor.dataset import load_samples, load_trajectory
from predictor.errors import DatasetError
from predictor.metrics import rms_p

__all__ = ["mean_trajectory_baseline", "mean_trajectory_rms"]


def mean_trajectory_baseline(
    folder: str | os.PathLike[str], split: str = "train"
) -> dict[str, np.ndarray]:
    """The mean trajectory of each motion over a split: ``{motion: (31, 3) [m]}``.

    This is what a model that ignores the image can do at best (in squared error): a
    prediction from the motion label alone. Samples without a trajectory are skipped.
    """
    sums: dict[str, np.ndarray] = {}
    counts: dict[str, int] = {}
    for s in load_samples(folder, split):
        if s.trajectory is None:
            continue
        j = load_trajectory(folder, s)
        sums[s.motion] = sums.get(s.motion, 0.0) + j
        counts[s.motion] = counts.get(s.motion, 0) + 1
    if not sums:
        raise DatasetError(f"{folder}: split {split!r} holds no trajectory")
    return {m: sums[m] / counts[m] for m in sums}


def mean_trajectory_rms(
    folder: str | os.PathLike[str], train_split: str = "train", test_split: str = "test"
) -> dict[str, float]:
    """RMS_p [m] (eq. 9) of the per-motion mean baseline on ``test_split``, per motion, plus
    ``"average"`` over all scored samples. Motions absent from ``train_split`` are skipped."""
    means = mean_trajectory_baseline(folder, train_split)
    per: dict[str, list[float]] = {}
    for s in load_samples(folder, test_split):
        if s.trajectory is None or s.motion not in means:
            continue
        per.setdefault(s.motion, []).append(
            float(rms_p(means[s.motion], load_trajectory(folder, s)))
        )
    if not per:
        raise DatasetError(f"{folder}: no test trajectory with a motion seen in {train_split!r}")
    out = {m: float(np.mean(v)) for m, v in per.items()}
    out["average"] = float(np.mean([x for v in per.values() for x in v]))
    return out
