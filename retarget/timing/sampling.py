"""Sample times of a trajectory: a uniform rate plus the times that must be kept."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["sample_times", "sorted_unique"]


def sample_times(duration: float, rate_hz: float, keep=None) -> np.ndarray:
    """Every ``1 / rate_hz`` [s] from 0, the end ``duration``, and the times ``keep`` (the
    waypoints'); a uniform sample closer than 1 µs to a kept time gives way to it."""
    if duration <= 0.0:
        return np.zeros(1)
    dt = 1.0 / rate_hz
    n = math.floor(duration / dt + 1e-9)
    ts = np.arange(n + 1) * dt
    if duration - ts[-1] > 1e-9:
        ts = np.append(ts, duration)
    else:
        ts[-1] = duration
    if keep is None or len(keep) == 0:
        return ts
    kept = np.clip(np.asarray(keep, float), 0.0, duration)
    kept = sorted_unique(np.concatenate([[0.0], kept, [duration]]))
    i = np.minimum(np.maximum(np.searchsorted(kept, ts), 1), len(kept) - 1)
    near = np.minimum(np.abs(ts - kept[i - 1]), np.abs(ts - kept[i])) < 1e-6
    return sorted_unique(np.concatenate([ts[~near], kept]))


def sorted_unique(a: np.ndarray) -> np.ndarray:
    """``np.unique`` of a finite 1-D float array (what it computes), without the
    ``numpy.ma`` import that numpy 2.4's ``unique`` makes on its first call (7 ms of start-up)."""
    a = np.sort(a)
    if a.size > 1:
        a = a[np.concatenate([[True], a[1:] != a[:-1]])]
    return a
