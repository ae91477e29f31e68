"""The built-in arms' URDFs read without yourdfpy give the same model as with it."""

from __future__ import annotations


def test_described_arms_read_without_yourdfpy_the_same():
    """The XML-only joint tree of a built-in arm says what yourdfpy's does."""
    from robots import builtin_arms
    from robots.urdf import default_package_dirs, read_urdf

    def summary(info):
        r = info.urdf.robot
        joints = [
            (
                j.name,
                j.type,
                j.parent,
                j.child,
                None if j.limit is None else (j.limit.lower, j.limit.upper, j.limit.velocity),
                None if j.mimic is None else j.mimic.joint,
            )
            for j in r.joints
        ]
        links = [(lk.name, None if lk.inertial is None else lk.inertial.mass) for lk in r.links]
        return r.name, joints, links, info.warnings

    arms = builtin_arms()
    assert len(arms) >= 4
    for arm in arms.values():
        dirs = default_package_dirs(arm.urdf)
        assert summary(read_urdf(arm.urdf, dirs, described=True)) == summary(
            read_urdf(arm.urdf, dirs)
        ), arm.name
