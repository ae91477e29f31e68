"""Angles on the command line: degrees unless the text says ``rad``, the same in every command.

``irmt plan --bearing 30`` and ``irmt reach --bearings 30`` both mean 30°; ``30deg``, ``30°``
and ``0.5236rad`` are accepted everywhere. The library itself takes radians (SI).
"""

from __future__ import annotations

import math

from retarget.errors import PlanningError

__all__ = ["AngleInputError", "parse_angle", "parse_angles"]

_DEG_SUFFIXES = ("deg", "°")

#: [rad] The largest angle an option takes: one full turn either way.
MAX_ANGLE = 2.0 * math.pi * (1.0 + 1e-12)


class AngleInputError(PlanningError):
    """An angle option (``--bearing``, ``--bearings``) that cannot be read."""


def _split_unit(text: str, option: str) -> tuple[str, float]:
    raw = text.strip().lower()
    if raw.endswith("rad"):
        return raw[:-3].strip(), 1.0
    for suffix in _DEG_SUFFIXES:
        if raw.endswith(suffix):
            return raw[: -len(suffix)].strip(), math.pi / 180.0
    if raw and raw[-1].isalpha():
        raise AngleInputError(
            f"{option} {text!r}: unknown unit; write degrees (30, 30deg) or radians (0.52rad)"
        )
    return raw, math.pi / 180.0


def parse_angle(text: str, option: str = "--bearing") -> float:
    """One angle [rad] from ``"30"`` (degrees), ``"30deg"``, ``"30°"`` or ``"0.5rad"``."""
    raw, scale = _split_unit(str(text), option)
    try:
        value = float(raw)
    except ValueError:
        raise AngleInputError(
            f"{option} {text!r}: not an angle; write degrees (30, -45deg) or radians (0.5rad)"
        ) from None
    if not math.isfinite(value):
        raise AngleInputError(f"{option} {text!r}: the angle must be finite")
    return _within_a_turn((value * scale,), text, option)[0]


def parse_angles(text: str, option: str = "--bearings") -> tuple[float, ...]:
    """Angles [rad] from ``"start:stop:step"``, ``"a,b,c"`` or ``"a"``, in degrees unless the
    whole text ends in ``rad`` (``"-30:30:15"`` = ``"-30:30:15deg"``; ``"0,0.5rad"``)."""
    # The study's package costs ``irmt plan`` (which reads one angle) about 0.1 s at import.
    from irmt.reach import parse_range

    raw, scale = _split_unit(str(text), option)
    try:
        values = parse_range(raw) if scale == 1.0 else parse_range(raw + "deg", angle=True)
    except PlanningError as exc:
        raise AngleInputError(
            f"{option} {text!r}: {exc}; angles are degrees (-30:30:15, 30deg) or radians (0.5rad)"
        ) from None
    return _within_a_turn(values, text, option)


def _within_a_turn(values: tuple[float, ...], text: str, option: str) -> tuple[float, ...]:
    """``values`` [rad], each within one turn either way (1e300 "works", every digit lost in
    the cosine); else AngleInputError naming ``option`` and its ``text``."""
    if any(abs(v) > MAX_ANGLE for v in values):
        many = "angles" if len(values) > 1 else "an angle"
        raise AngleInputError(
            f"{option} {text!r}: more than a full turn; give {many} within -360..360 deg"
            " (-6.28..6.28 rad)"
        )
    return values
