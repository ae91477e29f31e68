"""The plan file: plan.json and trajectory.csv read and written in one place; ROS 2 export."""
