"""irmt: the applications on top of robots, predictor and retarget (CLI, viewer, physics, studies)."""
