"""The plan file: :mod:`~retarget.planfile.reader` reads and checks ``plan.json`` (PlanFile,
load_plan), :mod:`~retarget.planfile.writer` writes it and ``trajectory.csv`` as one set,
:mod:`~retarget.planfile.ros2` exports the trajectory for ROS 2."""
