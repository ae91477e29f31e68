"""Scenes shared by the tests (a test module imports them; tests/conftest.py puts this folder
on the path)."""

from __future__ import annotations

#: The scene of benchmarks/transit_speed.py: a shelf above the drawer, a box beside the arm
#: (the straight transit from home hits the shelf; RRT-Connect finds a way round).
SHELF_AND_BOX = [
    {"name": "shelf", "kind": "box", "size": [0.5, 0.8, 0.02], "position": [0.75, 0.0, 0.3]},
    {"name": "side_box", "kind": "box", "size": [0.3, 0.2, 0.5], "position": [0.35, 0.45, 0.25]},
]
