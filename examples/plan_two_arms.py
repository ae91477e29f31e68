"""Tutorial: plan one predicted interaction on two different arms, image-free.

A prediction is what IRMT-Net outputs: an interaction-region heatmap and a 31-point trajectory
relative to its start. Here the motion template of "revolute open cupboard" stands in for the
network. The same prediction is planned on a Panda and on a UR5, with the cupboard handle 0.6 m
in front of each base; the figures show how each arm does.

Run: python examples/plan_two_arms.py
"""

from __future__ import annotations

import math

import numpy as np

from predictor.templates import template_prediction
from retarget import Placement, PlanOptions, plan_interaction
from robots import load_robot

# 1. The prediction: a canonical trajectory for the motion, and a heatmap over the object.
prediction = template_prediction("revolute open cupboard")
print(f"command: {prediction.command}  (trajectory {prediction.trajectory.shape}, metres)")

# 2. Where the object is: 0.6 m along the base's x axis, at the standard height.
placement = Placement(distance=0.6)

for name in ("panda", "ur5"):
    # 3. Any URDF arm: a built-in name, or load_robot("path/to/arm.urdf").
    robot = load_robot(name)
    # 4. Plan: grasp preset, 32 waypoints, QP IK along them, TOPP-RA timing.
    plan = plan_interaction(robot, prediction, placement, PlanOptions(points=32, speed=0.5))
    jp = plan.joint_path
    print(f"\n{name}: {robot.dof} DOF, tool frame {robot.tool_frame}")
    print(f"  success {plan.success}, waypoints reached {100 * plan.fraction:.0f} %")
    if plan.failure:
        print(f"  first failure: waypoint {plan.failure['waypoint']} ({plan.failure['reason']})")
    reached = np.asarray(jp.reached, bool)
    print(f"  worst position error {1e3 * np.max(jp.position_error[reached]):.2g} mm")
    worst_deg = math.degrees(np.max(jp.orientation_error[reached]))
    print(f"  worst orientation error {worst_deg:.2g} deg")
    print(f"  least manipulability {np.min(jp.manipulability[reached]):.4f}")
    if plan.trajectory is not None:
        print(f"  duration {plan.trajectory.t[-1]:.2f} s at speed 0.5")
    print(f"  IK {plan.timing_ms['ik']:.1f} ms, TOPP-RA {plan.timing_ms['toppra']:.1f} ms")
