"""Fixtures: one description of each interactable object, shared by the collision world, the
viewer and physics (geometry, articulation, grasp feature, default sizes and masses).

    from retarget.objects import build_fixture
    fx = build_fixture("drawer", "pull open", start, bearing, trajectory)
    fx.shapes({"drawer_slide": 0.2})   # every shape and its base-frame pose, drawer 20 cm open
"""

from __future__ import annotations

from retarget.objects.build import (
    CLOSING_MOTIONS,
    OBJECT_KINDS,
    build_fixture,
    fixture_defaults,
    fixture_for_plan,
    fixture_kind,
)
from retarget.objects.model import (
    FIXTURE_KINDS,
    Body,
    Fixture,
    FixtureError,
    GraspFeature,
    Joint,
    Shape,
    rotation_about,
    transform,
)

__all__ = [
    "CLOSING_MOTIONS",
    "FIXTURE_KINDS",
    "OBJECT_KINDS",
    "Body",
    "Fixture",
    "FixtureError",
    "GraspFeature",
    "Joint",
    "Shape",
    "build_fixture",
    "fixture_defaults",
    "fixture_for_plan",
    "fixture_kind",
    "rotation_about",
    "transform",
]
