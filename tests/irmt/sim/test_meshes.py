"""Mesh resolution and conversion for MuJoCo (irmt.sim.meshes): .dae to a cached STL."""

from __future__ import annotations

from pathlib import Path

import pytest

from irmt.sim.errors import MeshCompileError
from irmt.sim.meshes import mujoco_mesh, resolve_mesh


def _erd() -> Path:
    import sysconfig

    root = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share"
    if not (root / "example-robot-data").is_dir():
        pytest.skip("example-robot-data is not installed")
    return root


def test_dae_is_converted_once_into_the_cache(tmp_path, monkeypatch):
    pytest.importorskip("trimesh")
    monkeypatch.setenv("IRMT_SIM_CACHE", str(tmp_path))
    share = _erd()
    name = "package://example-robot-data/robots/panda_description/meshes/visual/link1.dae"
    src = resolve_mesh(name, Path("."), [share], "panda_link1")
    assert src.suffix == ".dae" and src.is_file()
    out = mujoco_mesh(src, "panda_link1")
    assert out.parent == tmp_path and out.suffix == ".stl"
    import trimesh

    mesh = trimesh.load(out, force="mesh")
    assert len(mesh.faces) > 100
    # the link is ~0.2 m long: the converted mesh keeps the source's metres
    assert 0.1 < float(mesh.extents.max()) < 0.5
    stamp = out.stat().st_mtime_ns
    assert mujoco_mesh(src, "panda_link1") == out and out.stat().st_mtime_ns == stamp
    stl = src.parent.parent / "collision" / "link1.stl"
    assert mujoco_mesh(stl, "panda_link1") == stl  # MuJoCo reads STL itself


def test_missing_package_mesh_names_the_link():
    with pytest.raises(MeshCompileError) as err:
        resolve_mesh("package://nowhere/meshes/a.stl", Path("."), [], "wrist")
    assert err.value.link == "wrist" and "nowhere" in str(err.value)
