"""A small cache keyed by objects' identities (a robot's Pinocchio model, its geometry).

Pinocchio objects are neither hashable by value nor cheap to compare, and a plan asks the same
questions of the same model many times (its layout, its collision pairs, its hulls). The cache
keys on ``id()`` and holds the key objects themselves, so an id cannot be reused by another
object while its entry lives; the oldest entry leaves past ``size``.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any, TypeVar

__all__ = ["IdentityCache"]

T = TypeVar("T")


class IdentityCache:
    """Values by the identity of a tuple of objects (plus hashable ``extra`` key parts)."""

    def __init__(self, size: int):
        self.size = int(size)
        self._entries: dict[tuple, tuple[tuple, Any]] = {}

    def fetch(self, objects: tuple, make: Callable[[], T], extra: tuple[Hashable, ...] = ()) -> T:
        """The value cached for ``objects`` (the same objects, by identity) and ``extra``, made
        by ``make()`` when there is none."""
        key = (*map(id, objects), *extra)
        hit = self._entries.get(key)
        if hit is not None:  # the same ids: the same objects? (a loop: no generator to build)
            for a, b in zip(hit[0], objects):  # noqa: B905 - equal lengths, as the key has
                if a is not b:
                    break
            else:
                return hit[1]
        value = make()
        self._entries[key] = (tuple(objects), value)
        while len(self._entries) > self.size:
            self._entries.pop(next(iter(self._entries)))
        return value

    def __len__(self) -> int:
        return len(self._entries)
