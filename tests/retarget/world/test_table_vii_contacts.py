"""Successful plans over the Table VII grid touch nothing, re-checked by sampling their
trajectories at 1 kHz against the same world, and pass the independent check of
``tests/plan_check.py`` on their plan.json (fresh FK from the URDF: waypoints in order, limits,
the tool within its tolerance of the waypoints' polyline at 1 kHz, the default joint margin)."""

from __future__ import annotations

import json

import pytest
from plan_check import check_plan

from irmt.reach import TABLE_VII_COMMANDS
from predictor.templates import template_prediction
from retarget.plan.phases import resampled_collisions
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from robots import builtin_arms, load_robot


def _grid(name: str, points: tuple[int, ...], start_q=None) -> tuple[int, int, list]:
    robot = load_robot(name)
    ok = collided = 0
    hits = []
    for text in TABLE_VII_COMMANDS:
        pred = template_prediction(text)
        for d in (0.6, 0.8):
            for n in points:
                plan = plan_interaction(
                    robot, pred, Placement(d), PlanOptions(points=n), start_q=start_q
                )
                if plan.success:
                    ok += 1
                    assert plan.collision is not None and plan.collision.hit is None
                    found = resampled_collisions(plan, rate_hz=1000.0)
                    # and from plan.json alone: waypoints, limits, the tool on its path, margins
                    written = json.loads(json.dumps(plan.to_json(), allow_nan=False))
                    assert check_plan(written) == [], (text, d, n)
                    if found is not None:
                        hits.append((text, d, n, found))
                elif plan.failure["reason"] == "collision":
                    collided += 1
                    assert len(plan.failure["bodies"]) == 2
    return ok, collided, hits


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_table_vii_plans_are_collision_free_at_1khz(name):
    ok, _, hits = _grid(name, (32, 4))
    assert ok >= 10  # most of the grid plans (the rest fail for a stated reason)
    assert hits == []


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(builtin_arms()))
def test_full_grid_every_arm_collision_free_at_1khz(name):
    _, _, hits = _grid(name, (32, 16, 8, 4))
    assert hits == []


@pytest.mark.slow
def test_phased_grid_panda_collision_free_at_1khz():
    ok, _, hits = _grid("panda", (32, 8), start_q="home")
    assert ok >= 10 and hits == []
