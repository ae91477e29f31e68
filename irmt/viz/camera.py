"""The scene's camera and floor: a view that frames everything drawn, meshcat's default camera
placed there, and a floor ruled under it.

Positions are in the scene frame (z up) [m] unless a name says three.js (y up).
"""

from __future__ import annotations

from collections.abc import Sequence

import meshcat
import meshcat.geometry as mg
import numpy as np

from irmt.viz.geometry import translation

__all__ = ["camera_view", "draw_floor", "set_camera", "three_coords"]


def camera_view(
    bounds: np.ndarray, fov_deg: float = 75.0, many: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """A camera ``(position, target)`` [m, scene frame] seeing all of ``bounds`` (2, 3).

    One plan: from the robot's right side, a little in front and above, so +x (towards the
    object) runs to the right and the motion along x shows. Several (``many``: lanes along y):
    from behind the arms, a little to their right and high above, so the lanes stand side by
    side at about the same depth (the first on the left), each object in front of its arm."""
    lo, hi = np.asarray(bounds, float)
    target = (lo + hi) / 2
    half = np.maximum((hi - lo) / 2, 0.15)
    direction = np.array([-0.75, -0.3, 0.9]) if many else np.array([0.45, -1.0, 0.5])
    direction /= np.linalg.norm(direction)
    distance = _fit_distance(target - half, target + half, target, direction, fov_deg)
    return target + direction * distance, target


def _fit_distance(
    lo: np.ndarray,
    hi: np.ndarray,
    target: np.ndarray,
    direction: np.ndarray,
    fov_deg: float,
    aspect: float = 4 / 3,
    fill: float = 0.92,
) -> float:
    """The camera distance [m] along ``direction`` from ``target`` at which every corner of
    the box (lo, hi) lies within ``fill`` of the view (vertical field ``fov_deg``, width /
    height ``aspect``; a wider window only shows more): the box projected, not its bounding
    sphere, so the robots are as large as they can be."""
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    forward = -direction
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= max(np.linalg.norm(right), 1e-12)
    up = np.cross(right, forward)
    tv = np.tan(np.radians(fov_deg) / 2) * fill
    th = tv * aspect

    def fits(d: float) -> bool:
        v = corners - (target + direction * d)
        depth = v @ forward
        if np.any(depth <= 0.05):
            return False
        return bool(
            np.all(np.abs(v @ right) <= th * depth) and np.all(np.abs(v @ up) <= tv * depth)
        )

    near, far = 0.05, 1.0
    while not fits(far):
        far *= 2
    for _ in range(40):
        mid = (near + far) / 2
        near, far = (near, mid) if fits(mid) else (mid, far)
    return far


def three_coords(p: Sequence[float]) -> list[float]:
    """A scene point (z up) in three.js world coordinates (y up): (x, z, −y)."""
    x, y, z = (float(v) for v in p)
    return [x, z, -y]


def draw_floor(
    vis: meshcat.Visualizer, bounds: np.ndarray, spacing: float = 0.1, margin: float = 0.4
) -> np.ndarray:
    """Replace meshcat's 20 m line grid (whose lines vanish near the camera in software
    renderers, so the floor seemed to float behind the robot) by a floor under everything
    drawn: a light plane at z = 0 covering ``bounds`` (2, 3) [m, scene frame] plus ``margin``
    [m], ruled every ``spacing`` [m] with thin strips (triangles, drawn at any distance), under
    ``/meshcat/floor``. Returns the floor's (2, 2) x-y extent [m]."""
    lo, hi = np.asarray(bounds, float)[:, :2]
    lo = np.floor((lo - margin) / spacing) * spacing
    hi = np.ceil((hi + margin) / spacing) * spacing
    vis["/Grid"].set_property("visible", False)
    plane = mg.Box([hi[0] - lo[0], hi[1] - lo[1], 0.002])
    vis["floor/plane"].set_object(plane, mg.MeshLambertMaterial(color=0xE4E4E4))
    vis["floor/plane"].set_transform(translation([*((lo + hi) / 2), -0.0015]))
    w = 0.0035  # strip width [m]
    verts, faces = [], []

    def strip(a: np.ndarray, b: np.ndarray, across: np.ndarray) -> None:
        k = len(verts)
        verts.extend([a - across, a + across, b + across, b - across])
        faces.extend([[k, k + 1, k + 2], [k, k + 2, k + 3]])

    z = 0.0002
    for x in np.arange(lo[0], hi[0] + spacing / 2, spacing):
        strip(np.array([x, lo[1], z]), np.array([x, hi[1], z]), np.array([w / 2, 0, 0]))
    for y in np.arange(lo[1], hi[1] + spacing / 2, spacing):
        strip(np.array([lo[0], y, z]), np.array([hi[0], y, z]), np.array([0, w / 2, 0]))
    lines = mg.TriangularMeshGeometry(np.asarray(verts), np.asarray(faces))
    vis["floor/lines"].set_object(lines, mg.MeshBasicMaterial(color=0x9A9A9A))
    return np.array([lo, hi])


def set_camera(
    vis: meshcat.Visualizer, bounds: np.ndarray, fov_deg: float = 75.0, many: bool = False
) -> np.ndarray:
    """Place the default camera per :func:`camera_view` (above the floor, seeing the robots
    and their objects) and draw the floor under them (:func:`draw_floor`); returns the
    target [m].

    Meshcat's orbit controls always look at the scene origin, and its protocol cannot move that
    target: a live viewer looks from the chosen position towards the robot base (the origin),
    and :func:`irmt.viz.static.static_html` pages also set the target.
    """
    draw_floor(vis, bounds)
    position, target = camera_view(bounds, fov_deg, many)
    # The camera's parent frames cancel the scene's z-up rotation: its position is in three.js
    # world coordinates.
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property("position", three_coords(position))
    return target
