"""retarget.identity_cache: values by the identity of their key objects, bounded."""

from __future__ import annotations

from retarget.identity_cache import IdentityCache


class _Key:  # unhashable by value on purpose, like a pinocchio model
    __hash__ = None  # type: ignore[assignment]


def test_same_objects_share_a_value_others_do_not_and_the_oldest_leaves():
    cache = IdentityCache(2)
    a, b, c = _Key(), _Key(), _Key()
    made = []

    def make(tag):
        return lambda: made.append(tag) or tag

    assert cache.fetch((a,), make("a")) == "a"
    assert cache.fetch((a,), make("again")) == "a"  # not made twice
    assert cache.fetch((a,), make("a1"), (1,)) == "a1"  # another extra part: another entry
    assert cache.fetch((b,), make("b")) == "b"
    assert made == ["a", "a1", "b"] and len(cache) == 2  # the oldest (a) left
    assert cache.fetch((a,), make("a2")) == "a2"
    assert cache.fetch((a, c), make("ac")) == "ac" and cache.fetch((c, a), make("ca")) == "ca"
    assert len(cache) == 2
