"""Placing a prediction: the scene (camera, its pose, depth) and the start point."""
