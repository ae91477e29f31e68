"""The Cartesian path: grasp presets, waypoints, and the tool-on-path measure."""
