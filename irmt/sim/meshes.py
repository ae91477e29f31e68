"""Robot meshes for MuJoCo: resolve ``package://`` names and convert what MuJoCo cannot read.

MuJoCo reads STL, OBJ and MSH meshes. Any other format (``.dae``, ``.ply``, ``.glb`` ...) is
converted once with trimesh into a cache folder (``$IRMT_SIM_CACHE``, else
``~/.cache/irmt/sim-meshes``), keyed by the source's absolute path, size and modification time,
so a second model build reads the cached STL. A mesh that trimesh cannot read, or that has no
triangles, raises :class:`~irmt.sim.errors.MeshCompileError` naming the mesh and its link.
"""

from __future__ import annotations

import hashlib
import logging
import os
from collections.abc import Sequence
from pathlib import Path

import trimesh

from irmt.sim.errors import MeshCompileError

__all__ = ["MUJOCO_MESH_FORMATS", "cache_dir", "mujoco_mesh", "resolve_mesh"]

log = logging.getLogger(__name__)

MUJOCO_MESH_FORMATS = (".stl", ".obj", ".msh")


def cache_dir() -> Path:
    """The folder converted meshes are written to (created on demand)."""
    root = os.environ.get("IRMT_SIM_CACHE")
    path = Path(root) if root else Path.home() / ".cache" / "irmt" / "sim-meshes"
    path.mkdir(parents=True, exist_ok=True)
    return path


def resolve_mesh(
    filename: str, urdf_dir: Path, package_dirs: Sequence[str | Path], link: str
) -> Path:
    """The file a URDF mesh ``filename`` names: ``package://`` against ``package_dirs`` (each
    tried as the folder holding the package, and as the package itself), ``file://`` and
    relative names against the URDF's folder."""
    name = filename
    if name.startswith("file://"):
        name = name[len("file://") :]
    if name.startswith("package://"):
        rel = name[len("package://") :]
        pkg, _, rest = rel.partition("/")
        for d in package_dirs:
            d = Path(d)
            for cand in (d / rel, d / rest if d.name == pkg else None):
                if cand is not None and cand.is_file():
                    return cand.resolve()
        raise MeshCompileError(
            f"mesh {filename!r} of link {link!r}: not found under any package folder "
            f"({', '.join(map(str, package_dirs)) or 'none given'}); pass the folder holding "
            f"package {pkg!r} as a package dir",
            mesh=filename,
            link=link,
        )
    path = Path(name)
    if not path.is_absolute():
        path = urdf_dir / path
    if not path.is_file():
        raise MeshCompileError(
            f"mesh {filename!r} of link {link!r}: no file at {path}; fix the URDF's path",
            mesh=filename,
            link=link,
        )
    return path.resolve()


def mujoco_mesh(path: Path, link: str) -> Path:
    """``path`` itself when MuJoCo reads its format, else an STL converted with trimesh (cached)."""
    if path.suffix.lower() in MUJOCO_MESH_FORMATS:
        return path
    st = path.stat()
    key = hashlib.sha1(f"{path}|{st.st_size}|{st.st_mtime_ns}".encode()).hexdigest()[:16]
    out = cache_dir() / f"{path.stem}-{key}.stl"
    if out.is_file():
        return out
    try:
        mesh = trimesh.load(path, force="mesh")
        if len(getattr(mesh, "faces", ())) == 0:
            raise ValueError("no triangles")
        tmp = out.with_suffix(f".{os.getpid()}.tmp.stl")
        mesh.export(tmp)
        os.replace(tmp, out)
    except Exception as exc:  # trimesh raises many types; all mean "cannot convert"
        raise MeshCompileError(
            f"mesh {str(path)!r} of link {link!r}: MuJoCo cannot read {path.suffix!r} files and "
            f"trimesh could not convert it ({exc}); give the link an STL or OBJ collision mesh",
            mesh=str(path),
            link=link,
        ) from exc
    log.info("converted %s -> %s", path, out)
    return out
