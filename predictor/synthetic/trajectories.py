"""Trajectory primitives: (31, 3) [m] paths in the interaction frame with J[0] = 0.

Every primitive moves along the minimum-jerk progress :data:`PROGRESS` (0 -> 1 over the 31
points of :data:`PHASE`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["PHASE", "POINTS", "PROGRESS", "arc", "hop", "linear", "smooth_noise", "strokes"]

POINTS = 31
PHASE = np.linspace(0.0, 1.0, POINTS)
PROGRESS = 10 * PHASE**3 - 15 * PHASE**4 + 6 * PHASE**5  # minimum-jerk progress 0 -> 1


def linear(d: Sequence[float]) -> np.ndarray:
    """A straight move by ``d`` [m]."""
    return PROGRESS[:, None] * np.asarray(d, dtype=np.float64)[None, :]


def arc(start_from_centre: Sequence[float], axis: Sequence[float], angle: float) -> np.ndarray:
    """The start point rotated about ``axis`` (through the centre) by ``angle * PROGRESS``,
    re-based to start at 0."""
    v = np.asarray(start_from_centre, dtype=np.float64)
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    th = angle * PROGRESS
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    rot = v * c + np.cross(a, v) * s + a * (a @ v) * (1 - c)
    return rot - v


def strokes(d: Sequence[float], cycles: int) -> np.ndarray:
    """``cycles`` strokes out along ``d`` and back: d (1 - cos(2 pi cycles t)) / 2."""
    return ((1 - np.cos(2 * np.pi * cycles * PHASE)) / 2)[:, None] * np.asarray(d)[None, :]


def hop(end: Sequence[float], height: float) -> np.ndarray:
    """A move to ``end`` [m] lifted by up to ``height`` [m] half-way."""
    j = linear(end)
    j[:, 2] += height * np.sin(np.pi * PROGRESS)
    return j


def smooth_noise(rng: np.random.Generator, sigma: float) -> np.ndarray:
    """A smooth (31, 3) perturbation, random walk filtered by a width-5 moving average."""
    steps = rng.normal(0.0, sigma / math.sqrt(POINTS), size=(POINTS + 4, 3))
    walk = np.cumsum(steps, axis=0)
    kernel = np.ones(5) / 5
    sm = np.stack([np.convolve(walk[:, k], kernel, mode="valid") for k in range(3)], axis=1)
    return sm - sm[0]
