"""What an object builder returns, and the draws the builders share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from predictor.synthetic.canvas import Canvas

__all__ = ["Builder", "Built", "random_side", "uniform"]


@dataclass
class Built:
    """An object drawn for one motion: the part to touch (its mask on the canvas), where the
    hand starts on it (interaction frame [m]), the trajectory before noise and what was drawn."""

    part: str
    anchor: np.ndarray  # (3,) [m], where the hand starts (on the part)
    traj: np.ndarray  # (31, 3) [m], J[0] = 0, before noise
    params: dict[str, Any] = field(default_factory=dict)


def uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """One draw in [lo, hi)."""
    return float(rng.uniform(lo, hi))


def random_side(rng: np.random.Generator) -> int:
    """+1 (left, +y) or -1 (right), evenly."""
    return 1 if rng.random() < 0.5 else -1


Builder = Callable[[Canvas, np.random.Generator, str], Built]
"""Draws its object's scene for one motion on the canvas and returns what follows from it."""
