"""The object builders, one a Table I category, and the scale each category is drawn at."""

from __future__ import annotations

from predictor.synthetic.objects.built import Builder, Built
from predictor.synthetic.objects.containers import (
    build_box,
    build_kettle,
    capped_builder,
    vessel_builder,
)
from predictor.synthetic.objects.fixtures import build_drawer, build_hob, build_tap, door_builder
from predictor.synthetic.objects.tabletop import flat_builder, stick_builder

__all__ = ["BUILDERS", "SPANS", "Builder", "Built"]

SPANS: dict[str, float] = {
    "drawer": 1.0,
    "cupboard": 1.4,
    "fridge": 2.3,
    "microwave": 1.1,
    "tap": 0.45,
    "box": 0.7,
    "container": 0.4,
    "bottle": 0.5,
    "jar": 0.4,
    "plate": 0.6,
    "knife": 0.55,
    "spoon": 0.45,
    "lid": 0.55,
    "hob": 0.8,
    "kettle": 0.5,
    "carrot": 0.4,
    "sausage": 0.3,
    "pan": 1.2,
    "bowl": 0.5,
    "cup": 0.4,
}
"""Metres covered by the image height, per object category."""

BUILDERS: dict[str, Builder] = {
    "drawer": build_drawer,
    "cupboard": door_builder("cupboard"),
    "fridge": door_builder("fridge"),
    "microwave": door_builder("microwave"),
    "tap": build_tap,
    "box": build_box,
    "container": capped_builder("container"),
    "bottle": capped_builder("bottle"),
    "jar": capped_builder("jar"),
    "plate": flat_builder("plate"),
    "knife": flat_builder("knife"),
    "spoon": flat_builder("spoon"),
    "lid": flat_builder("lid"),
    "hob": build_hob,
    "kettle": build_kettle,
    "carrot": stick_builder("carrot"),
    "sausage": stick_builder("sausage"),
    "pan": vessel_builder("pan"),
    "bowl": vessel_builder("bowl"),
    "cup": vessel_builder("cup"),
}
