"""Robot geometry for Meshcat, small enough to embed: meshes once, decimated, binary.

Pinocchio's ``MeshcatVisualizer`` sends each mesh file as it is (a Panda's visual COLLADA
files are 11 MB of text). :class:`CompactMeshcatVisualizer` sends instead one binary triangle
mesh per geometry: the file's triangles (read with trimesh, keeping the COLLADA material colours
as vertex colours) merged by vertex clustering on a ``resolution`` [m] grid (3 mm by default,
invisible at arm scale), float32 positions, 16-bit indices when they fit, 8-bit colours, drawn
flat-shaded. Everything else (node names, placements, primitives) is Pinocchio's.

:func:`link_shapes` builds the last fallback when a URDF has no usable mesh: a cylinder along
each link segment and a sphere at each joint.
"""

from __future__ import annotations

import logging
import warnings
from functools import lru_cache
from typing import Any

import coal
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import trimesh
import umsgpack
from pinocchio.visualize import MeshcatVisualizer

__all__ = [
    "DEFAULT_RESOLUTION",
    "CompactMesh",
    "CompactMeshcatVisualizer",
    "cluster_vertices",
    "compact_mesh_arrays",
    "link_shapes",
    "load_robot_meshes",
    "read_mesh_file",
]

log = logging.getLogger(__name__)

DEFAULT_RESOLUTION = 0.003
"""Vertex-clustering grid [m] for robot meshes (0 keeps every triangle)."""

_EXT = {np.dtype(np.uint8): 0x12, np.dtype(np.uint16): 0x14, np.dtype(np.uint32): 0x16}
_EXT[np.dtype(np.float32)] = 0x17
_TYPE = {0x12: "Uint8Array", 0x14: "Uint16Array", 0x16: "Uint32Array", 0x17: "Float32Array"}


def _pack(x: np.ndarray, item: int, normalized: bool = False) -> dict:
    code = _EXT[x.dtype]
    return {
        "itemSize": item,
        "type": _TYPE[code],
        "array": umsgpack.Ext(code, np.ascontiguousarray(x).tobytes()),
        "normalized": normalized,
    }


class CompactMesh(mg.Geometry):
    """A triangle mesh as a three.js BufferGeometry: (N, 3) float32 vertices [m, file units],
    (M, 3) faces, optional (N, 3) colours in [0, 1] sent as normalized bytes."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray | None):
        super().__init__()
        self.vertices = np.asarray(vertices, np.float32)
        n = len(self.vertices)
        self.faces = np.asarray(faces, np.uint16 if n < 65536 else np.uint32)
        self.colors = (
            None
            if colors is None
            else np.clip(np.round(np.asarray(colors) * 255.0), 0, 255).astype(np.uint8)
        )

    def lower(self, object_data):
        attrs = {"position": _pack(self.vertices.reshape(-1), 3)}
        if self.colors is not None:
            attrs["color"] = _pack(self.colors.reshape(-1), 3, normalized=True)
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {"attributes": attrs, "index": _pack(self.faces.reshape(-1), 1)},
        }

    @property
    def nbytes(self) -> int:
        c = 0 if self.colors is None else self.colors.nbytes
        return self.vertices.nbytes + self.faces.nbytes + c


def cluster_vertices(
    vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray, cell: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge the vertices in each ``cell``-sized grid box into their mean (colours too), drop
    the triangles that collapse or repeat. Returns new (vertices, faces, colors) arrays."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    c = np.asarray(colors, float)
    if cell <= 0 or len(f) == 0:
        return v.copy(), f.copy(), c.copy()
    key = np.floor(v / cell).astype(np.int64)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    n = len(uniq)
    count = np.bincount(inv, minlength=n)[:, None].astype(float)
    vn = np.zeros((n, 3))
    np.add.at(vn, inv, v)
    cn = np.zeros((n, 3))
    np.add.at(cn, inv, c)
    vn /= count
    cn /= count
    fn = inv[f]
    ok = (fn[:, 0] != fn[:, 1]) & (fn[:, 1] != fn[:, 2]) & (fn[:, 0] != fn[:, 2])
    fn = fn[ok]
    if len(fn) == 0:
        return v.copy(), f.copy(), c.copy()  # too coarse for this part: keep it whole
    _, first = np.unique(np.sort(fn, axis=1), axis=0, return_index=True)
    fn = fn[np.sort(first)]
    used = np.unique(fn)
    remap = np.full(n, -1, np.int64)
    remap[used] = np.arange(len(used))
    return vn[used], remap[fn], cn[used]


@lru_cache(maxsize=256)
def read_mesh_file(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
    """Triangles of a mesh file in its own units: (vertices, faces, colors or None); colours
    per vertex from the file's materials (COLLADA) when it has any. ``None`` if unreadable."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(path)
    except Exception as exc:  # any reader failure: the caller falls back
        log.info("trimesh cannot read %s: %s", path, exc)
        return None
    parts = []
    if isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            transform, name = loaded.graph[node]
            m = loaded.geometry[name]
            if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
                continue
            parts.append((trimesh.transform_points(m.vertices, transform), m.faces, _color(m)))
    elif isinstance(loaded, trimesh.Trimesh):
        parts.append((np.asarray(loaded.vertices), np.asarray(loaded.faces), None))
    if not parts:
        return None
    offsets = np.cumsum([0] + [len(p[0]) for p in parts[:-1]])
    v = np.vstack([p[0] for p in parts]).astype(float)
    f = np.vstack([np.asarray(p[1], np.int64) + o for p, o in zip(parts, offsets, strict=True)])
    if all(p[2] is None for p in parts):
        return v, f, None
    grey = np.array([0.8, 0.8, 0.8])
    c = np.vstack([np.tile(grey if p[2] is None else p[2], (len(p[0]), 1)) for p in parts])
    return v, f, c


def _color(m) -> np.ndarray | None:
    vis = m.visual
    for get in (lambda: vis.material.main_color, lambda: vis.main_color):
        try:
            rgba = np.asarray(get(), float)
        except Exception:
            continue
        if rgba.shape[-1] >= 3:
            return rgba[:3] / 255.0
    return None


@lru_cache(maxsize=256)
def compact_mesh_arrays(
    path: str, scale: tuple[float, float, float], resolution: float, rgb: tuple | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(float32 vertices [file units], faces, colours in [0, 1]) of the mesh file ``path``,
    merged on a ``resolution`` [m] grid at ``scale``; every vertex ``rgb`` when given (else the
    file's colours, grey without). ``None`` if trimesh cannot read it. Cached."""
    read = read_mesh_file(path)
    if read is None:
        return None
    v, f, c = read
    if c is None or rgb is not None:
        c = np.tile(np.asarray(rgb if rgb is not None else (0.8, 0.8, 0.8)), (len(v), 1))
    cell = resolution / max(min(abs(s) for s in scale), 1e-9) if resolution > 0 else 0.0
    v, f, c = cluster_vertices(v, f, c, cell)
    return v.astype(np.float32), f, c


class CompactMeshcatVisualizer(MeshcatVisualizer):
    """Pinocchio's Meshcat visualizer sending decimated binary meshes (see the module doc).

    ``resolution`` [m]: the vertex-clustering grid; 0 keeps every triangle. A mesh file trimesh
    cannot read goes through Pinocchio's own loader.
    """

    def __init__(self, *args, resolution: float = DEFAULT_RESOLUTION, **kwargs):
        super().__init__(*args, **kwargs)
        self.resolution = float(resolution)
        self.mesh_bytes = 0

    def loadMeshFromFile(self, geometry_object):
        path = geometry_object.meshPath
        scale = tuple(float(s) for s in np.asarray(geometry_object.meshScale).reshape(-1)[:3])
        override = geometry_object.overrideMaterial or path.lower().endswith((".stl", ".obj"))
        rgb = tuple(float(x) for x in geometry_object.meshColor[:3]) if override else None
        got = compact_mesh_arrays(path, scale, self.resolution, rgb)
        if got is None:
            return super().loadMeshFromFile(geometry_object)
        v, f, c = got
        geom = CompactMesh(v, f, c)
        self.mesh_bytes += geom.nbytes
        opacity = float(geometry_object.meshColor[3])
        material = mg.MeshPhongMaterial(
            color=0xFFFFFF,
            vertexColors=True,
            opacity=opacity,
            flatShading=True,
            shininess=30,
        )
        return mg.Mesh(geom, material)


def _rotation_z_to(direction: np.ndarray) -> np.ndarray:
    d = direction / np.linalg.norm(direction)
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d).toRotationMatrix()


def link_shapes(
    model: pin.Model,
    tool_frame_id: int | None = None,
    radius: float = 0.035,
    color=(0.85, 0.55, 0.2, 1.0),
) -> pin.GeometryModel:
    """A stand-in geometry: a sphere at each joint, a cylinder from each joint to its children
    (and to the tool frame), ``radius`` [m]. For URDFs whose meshes cannot be found."""
    geom = pin.GeometryModel()
    rgba = np.asarray(color, float)

    def add(name, joint, shape, placement):
        obj = pin.GeometryObject(name, joint, placement, shape)
        obj.meshColor = rgba
        geom.addGeometryObject(obj)

    children: dict[int, list[np.ndarray]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(model.jointPlacements[j].translation.copy())
    if tool_frame_id is not None:
        f = model.frames[tool_frame_id]
        children[f.parentJoint].append(f.placement.translation.copy())
    for j in range(model.njoints):
        if j > 0:
            add(f"joint{j}_sphere", j, coal.Sphere(radius * 1.25), pin.SE3.Identity())
        for k, p in enumerate(children[j]):
            length = float(np.linalg.norm(p))
            if length < 1e-4:
                continue
            placement = pin.SE3(_rotation_z_to(p), p / 2.0)
            add(f"link{j}_{k}_cylinder", j, coal.Cylinder(radius, length), placement)
    return geom


def load_robot_meshes(node: Any, view_robot: Any, resolution: float = DEFAULT_RESOLUTION):
    """Put a robot's meshes under ``node/robot``: its visual model, its collision model, or
    simple shapes per link, as ``view_robot.geometry`` says. Returns the visualizer, ready for
    ``display(q)``."""
    robot = view_robot.robot
    if view_robot.geometry == "visual":
        geom = robot.visual_model
    elif view_robot.geometry == "collision":
        geom = robot.collision_model
    else:
        geom = link_shapes(robot.model, robot.tool_frame_id)
    viz = CompactMeshcatVisualizer(
        robot.model, None, geom, copy_models=False, resolution=resolution
    )
    viz.initViewer(viewer=node)
    viz.loadViewerModel(rootNodeName="robot")
    return viz
