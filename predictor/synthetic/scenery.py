"""Backgrounds (wall, floor, table) and the props that targets are drawn as (bin, mat, vessel)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from predictor.synthetic.canvas import Canvas, jitter, shade

__all__ = [
    "FLOORS",
    "TABLES",
    "WALLS",
    "draw_bin",
    "draw_mat",
    "draw_vessel",
    "table_background",
    "wall_background",
]

WALLS = ((214, 208, 196), (190, 200, 210), (225, 220, 205), (200, 190, 175), (180, 195, 180))
TABLES = ((165, 130, 95), (200, 200, 195), (120, 110, 100), (185, 160, 120), (150, 160, 165))
FLOORS = ((140, 120, 100), (110, 110, 115), (170, 150, 120))


def wall_background(cv: Canvas, rng: np.random.Generator) -> None:
    wall = jitter(rng, WALLS[rng.integers(len(WALLS))], 12)
    floor = jitter(rng, FLOORS[rng.integers(len(FLOORS))], 12)
    cv.draw.rectangle([0, 0, cv.w, cv.h], fill=wall)
    big = 50.0
    cv.poly([(-big, -big, 0), (-big, big, 0), (big, big, 0), (big, -big, 0)], floor)
    # the wall's foot: the floor ends where the wall starts (x = 2 m behind the object)
    cv.poly([(2.0, -big, 0), (2.0, big, 0), (2.0, big, big), (2.0, -big, big)], wall)


def table_background(cv: Canvas, rng: np.random.Generator, x_front: float) -> None:
    """Wall, table top (z = 0 for x >= x_front) and the table's darker front face."""
    wall = jitter(rng, WALLS[rng.integers(len(WALLS))], 12)
    table = jitter(rng, TABLES[rng.integers(len(TABLES))], 12)
    cv.draw.rectangle([0, 0, cv.w, cv.h], fill=wall)
    big = 50.0
    cv.poly([(x_front, -big, 0), (x_front, big, 0), (big, big, 0), (big, -big, 0)], table)
    cv.poly(
        [(x_front, -big, 0), (x_front, big, 0), (x_front, big, -big), (x_front, -big, -big)],
        shade(table, 0.62),
    )


def draw_bin(cv: Canvas, rng: np.random.Generator, c: Sequence[float], r: float, h: float) -> None:
    cv.cylinder(c, r * 0.85, h, jitter(rng, (70, 72, 78), 15), top=(25, 25, 28), r_top=r)


def draw_mat(cv: Canvas, rng: np.random.Generator, c: Sequence[float], half: float) -> None:
    color = jitter(rng, (60, 120, 170), 30)
    x, y = c[0], c[1]
    cv.poly(
        [
            (x - half, y - half, 0.001),
            (x - half, y + half, 0.001),
            (x + half, y + half, 0.001),
            (x + half, y - half, 0.001),
        ],
        color,
    )


def draw_vessel(
    cv: Canvas, rng: np.random.Generator, c: Sequence[float], r: float, h: float
) -> None:
    cv.cylinder(c, r, h, jitter(rng, (175, 205, 225), 15), top=(110, 150, 185))


# --------------------------------------------------------------------------------------------
# objects: each builder draws its scene for one motion and returns what follows from it
