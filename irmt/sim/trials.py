"""Seeded trials of one plan, as the paper's Table VII ran each cell three times.

Each trial perturbs the object: its pose by up to ±1 cm (horizontal, uniform) and ±3° of yaw
about its vertical axis, every fixture friction (contact and joint dry friction) by up to
±20 %. Trial 0 is perturbed too (the paper's three trials are three placements). The
perturbations come from ``numpy.random.default_rng([seed, trial])``, so a cell's trials are
the same on every backend and every run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from irmt.sim.execute import load_fixture, simulate
from irmt.sim.model import SimOptions

__all__ = [
    "FRICTION_SPREAD",
    "OFFSET_SPREAD",
    "PAPER_TABLE_VII",
    "YAW_SPREAD",
    "run_trials",
    "trial_options",
]

OFFSET_SPREAD = 0.01  # [m]
YAW_SPREAD = math.radians(3.0)  # [rad]
FRICTION_SPREAD = 0.2

# The paper's real-robot Table VII: successes of 3 per (distance [m], motion) at 32/16/8/4 points.
PAPER_TABLE_VII: dict[tuple[float, str], tuple[int, int, int, int]] = {
    (0.6, "pull open drawer"): (2, 3, 3, 3),
    (0.6, "revolute open cupboard"): (2, 2, 2, 3),
    (0.6, "push close drawer"): (2, 3, 3, 3),
    (0.6, "revolute close cupboard"): (3, 3, 3, 3),
    (0.6, "take cup"): (2, 2, 3, 3),
    (0.6, "mix bowl"): (3, 3, 3, 3),
    (0.6, "shake bottle"): (3, 3, 3, 0),
    (0.8, "pull open drawer"): (2, 3, 3, 3),
    (0.8, "revolute open cupboard"): (2, 2, 3, 3),
    (0.8, "push close drawer"): (2, 3, 3, 2),
    (0.8, "revolute close cupboard"): (3, 3, 3, 3),
    (0.8, "take cup"): (3, 3, 3, 3),
    (0.8, "mix bowl"): (3, 3, 3, 3),
    (0.8, "shake bottle"): (3, 3, 3, 0),
}


def trial_options(seed: int, trial: int, base: SimOptions | None = None) -> SimOptions:
    """The :class:`SimOptions` of trial ``trial`` (seeded perturbation, see the module doc)."""
    rng = np.random.default_rng([int(seed), int(trial)])
    dx, dy = rng.uniform(-OFFSET_SPREAD, OFFSET_SPREAD, 2)
    yaw = rng.uniform(-YAW_SPREAD, YAW_SPREAD)
    fr = 1.0 + rng.uniform(-FRICTION_SPREAD, FRICTION_SPREAD)
    return replace(
        base or SimOptions(),
        object_offset=(float(dx), float(dy), 0.0),
        object_yaw=float(yaw),
        friction_scale=float(fr),
    )


def run_trials(
    plan: Mapping[str, Any], trials: int = 3, seed: int = 0, base: SimOptions | None = None
) -> list[dict[str, Any]]:
    """Simulate ``plan`` ``trials`` times, perturbed; one summary (sim.json's top level) each."""
    fixture = load_fixture(plan)
    out = []
    for k in range(trials):
        r = simulate(plan, trial_options(seed, k, base), fixture=fixture)
        out.append(r.summary)
    return out
