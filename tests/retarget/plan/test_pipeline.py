"""The pipeline end to end: every built-in arm, the seven Table VII motions, both distances,
every point count. Where a plan says success, every waypoint is reached within 1 mm and 1°
(measured here by FK) and the trajectory at 1 kHz stays within every limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from limits_check import limit_violation, waypoint_errors

from irmt.reach.spec import TABLE_VII_COMMANDS as TABLE_VII
from predictor.templates import template_prediction
from retarget.place.scene import Scene
from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
from robots import builtin_arms, load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_demo_plan_through_the_camera(panda):
    scene = Scene.standard(0.6)
    plan = plan_interaction(panda, template_prediction("pull open drawer"), scene, PlanOptions())
    assert plan.success, plan.failure
    # the deprojected start lies on the drawer face, 0.6 m ahead
    assert abs(plan.start[0] - 0.6) < 1e-3
    p_err, r_err = waypoint_errors(plan)
    assert p_err < 1e-3 and r_err < math.radians(1)
    assert limit_violation(plan) <= 1e-6
    data = plan.to_json()
    assert data["success"] and data["fraction"] == 1.0
    assert len(data["trajectory"]["q"][0]) == len(data["joint_names"]) == 7
    q = np.array(data["waypoints"][0]["quaternion"])
    assert abs(np.linalg.norm(q) - 1) < 1e-9


def test_out_of_reach_is_a_result(panda):
    plan = plan_interaction(panda, template_prediction("pull open drawer"), Placement(1.6))
    assert not plan.success
    assert plan.fraction < 1
    assert plan.failure["reason"] in {"out_of_reach", "joint_limit", "singular"}
    assert plan.to_json()["success"] is False


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(builtin_arms()))
def test_table_vii_on_every_arm(name):
    robot = load_robot(name)
    rows = []
    for distance in (0.6, 0.8):
        for text in TABLE_VII:
            pred = template_prediction(text)
            for n in (32, 16, 8, 4):
                plan = plan_interaction(robot, pred, Placement(distance), PlanOptions(points=n))
                rows.append((distance, text, n, plan.success))
                if plan.success:
                    p_err, r_err = waypoint_errors(plan)
                    assert p_err < 1e-3, (name, text, distance, n, p_err)
                    assert r_err < math.radians(1), (name, text, distance, n, r_err)
                    assert limit_violation(plan) <= 1e-6, (name, text, distance, n)
                else:
                    # A collision along the motion fails a fully reached path.
                    collided = plan.failure is not None and plan.failure["reason"] == "collision"
                    assert plan.fraction < 1 or plan.trajectory is None or collided
                    assert plan.failure is not None
    assert len(rows) == 56
