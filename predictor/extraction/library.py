"""A motion template from demonstrations: the mean of extracted trajectories after alignment.

Extracted trajectories are already relative to their start, in their interaction frame (x
towards the object, z up), and resampled start-to-end to 31 points, so their duration is
normalised. What remains between demonstrations of one motion is mostly their heading: a drawer
not quite facing the base, a person pulling a little sideways. :func:`mean_trajectory` removes
it by a generalised Procrustes alignment restricted to rotations about the vertical through the
start (no translation: all start at 0; no scaling: the length of a pull matters): each
trajectory is turned onto the current mean, the turns are re-centred so that their average is
zero (the consensus heading is the demonstrations' average heading, not the first one's), and the
mean is recomputed, until it stops changing.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from predictor.dataset import load_samples, load_trajectory
from predictor.errors import ExtractionError

__all__ = [
    "MeanTrajectory",
    "align_yaw",
    "mean_trajectory",
    "trajectories_of_motion",
]


def _rz(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def align_yaw(trajectory: Any, reference: Any) -> tuple[np.ndarray, float]:
    """The rotation about z that best maps ``trajectory`` onto ``reference`` (least squares,
    both ``(N, 3)`` relative to a common origin): returns the turned trajectory and the angle
    [rad]."""
    a = np.asarray(trajectory, dtype=float)
    b = np.asarray(reference, dtype=float)
    num = float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]))
    den = float(np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    theta = math.atan2(num, den) if (abs(num) + abs(den)) > 1e-15 else 0.0
    return a @ _rz(theta).T, theta


@dataclass(frozen=True, eq=False)
class MeanTrajectory:
    """The mean of aligned demonstrations.

    Attributes:
        mean: ``(31, 3)`` [m] interaction frame, ``mean[0] = 0``.
        angles: ``(M,)`` [rad] the turn about z applied to each demonstration.
        aligned: ``(M, 31, 3)`` the demonstrations after their turn.
        spread: ``(31,)`` [m] RMS distance of the aligned demonstrations to the mean, per point.
        rms_p: ``(M,)`` [m] mean per-point distance of each aligned demonstration to the mean.
    """

    mean: np.ndarray
    angles: np.ndarray
    aligned: np.ndarray
    spread: np.ndarray
    rms_p: np.ndarray


def mean_trajectory(
    trajectories: Sequence[Any] | np.ndarray,
    *,
    align: str = "yaw",
    iterations: int = 100,
    tolerance: float = 1e-12,
) -> MeanTrajectory:
    """The template of a motion from ``M`` demonstrations ``(M, N, 3)`` (see the module docstring).

    ``align="none"`` averages them as they are.
    """
    trajs = np.asarray(trajectories, dtype=float)
    if trajs.ndim != 3 or trajs.shape[0] < 1 or trajs.shape[2] != 3:
        raise ExtractionError(
            f"mean_trajectory expects (M, N, 3) trajectories, got shape {trajs.shape}"
        )
    if not np.isfinite(trajs).all():
        raise ExtractionError("mean_trajectory: a trajectory holds NaN or infinite values")
    trajs = trajs - trajs[:, :1]
    if align not in ("yaw", "none"):
        raise ExtractionError(f"align={align!r}: use 'yaw' or 'none'")
    angles = np.zeros(len(trajs))
    mean = trajs.mean(axis=0)
    if align == "yaw" and len(trajs) > 1:
        mean = trajs[0]
        for _ in range(iterations):
            angles = np.array([align_yaw(t, mean)[1] for t in trajs])
            centre = math.atan2(np.sin(angles).mean(), np.cos(angles).mean())
            angles = angles - centre
            new = np.mean([t @ _rz(a).T for t, a in zip(trajs, angles, strict=True)], axis=0)
            change = float(np.abs(new - mean).max())
            mean = new
            if change < tolerance:
                break
    aligned = np.array([t @ _rz(a).T for t, a in zip(trajs, angles, strict=True)])
    dist = np.linalg.norm(aligned - mean, axis=2)
    mean = np.array(mean)
    mean[0] = 0.0
    return MeanTrajectory(
        mean=mean,
        angles=angles,
        aligned=aligned,
        spread=np.sqrt((dist**2).mean(axis=0)),
        rms_p=dist.mean(axis=1),
    )


def trajectories_of_motion(folder: Any, motion: str) -> tuple[np.ndarray, str, str, list[str]]:
    """The trajectories of the samples labelled ``motion`` in the data set ``folder``.

    Returns ``(M, 31, 3)`` trajectories, the most common action and object among them, and the
    sample ids. Raises :class:`~predictor.errors.ExtractionError` when there is none, listing
    the motions the data set holds.
    """
    samples = [s for s in load_samples(folder, check_labels=False) if s.trajectory is not None]
    chosen = [s for s in samples if s.motion == motion]
    if not chosen:
        held = sorted({s.motion for s in samples})
        raise ExtractionError(
            f"the data set {folder} has no trajectory labelled {motion!r}; it holds "
            f"{', '.join(repr(m) for m in held) or 'none'} (record some with irmt extract)"
        )
    trajs = np.stack([load_trajectory(folder, s) for s in chosen])
    action = Counter(s.action for s in chosen).most_common(1)[0][0]
    obj = Counter(s.object for s in chosen).most_common(1)[0][0]
    return trajs, action, obj, [s.id for s in chosen]
