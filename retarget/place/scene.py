"""The scene a prediction is placed in: the camera, its pose on the robot, depth and colour.

Frames: the robot base frame is the URDF's root frame (z up, x forward); the camera frame is
OpenCV's (x right, y down, z forward, :mod:`predictor.camera`). ``camera_pose`` maps camera-frame
points into the frame the camera is mounted on: ``p_parent = R p_cam + t``.

- ``mount="fixed"``: the parent is the robot base; ``camera_pose`` *is* the camera in the base
  frame.
- ``mount="wrist"``: the parent is the link frame ``wrist_frame`` (a hand-eye calibration); the
  camera in the base frame is ``wrist_pose ∘ camera_pose`` where ``wrist_pose`` is that link's
  pose in the base frame *at the moment the image was taken*. Every function that needs the
  base-frame pose takes ``wrist_pose=`` as a ``pinocchio.SE3`` or as a callable
  ``f(wrist_frame: str) -> pinocchio.SE3`` (e.g. ``lambda name: robot.frame_pose(name, q)``
  with the capture posture ``q``).

File format (:meth:`Scene.save` / :meth:`Scene.load`): one JSON object, ``"schema":
"irmt.scene/1"``, with ``intrinsics`` (:meth:`Intrinsics.to_json`), ``camera_pose`` as
``{"position": [x, y, z] [m], "quaternion": [x, y, z, w]}`` (or ``"matrix"``: a 4×4 list),
``mount``, ``wrist_frame``, ``depth_window``, ``depth_range``, ``object_box`` and
``object_point``. ``depth`` ((H, W) float metres) and ``image`` ((H, W, 3) uint8) are either a
file name of a sibling ``.npy`` (relative to the JSON's folder; what :meth:`Scene.save` writes:
``<stem>.depth.npy`` and ``<stem>.image.npy``) or inline nested lists (fine for small arrays and
hand-written scenes; ``to_json(inline=True)``), or ``null``.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from predictor import jsonfile
from predictor.atomic import atomic_write
from predictor.camera import DEFAULT_DEPTH_RANGE, DEFAULT_DEPTH_WINDOW, Intrinsics, depth_in_window
from predictor.errors import PredictionError
from predictor.region import DEFAULT_REGION_THRESHOLD, CropBox, region_centre
from retarget.errors import (
    InvalidCameraPoseError,
    MissingWristPoseError,
    NoDepthAtStartError,
    SceneError,
    SceneFileError,
)

__all__ = [
    "SCENE_SCHEMA",
    "STANDARD_CAMERA_BACK",
    "STANDARD_CAMERA_HEIGHT",
    "STANDARD_HEIGHT",
    "Scene",
    "StartPoint",
    "WristPose",
    "locate_start",
    "look_at",
    "start_point",
]

SCENE_SCHEMA = "irmt.scene/1"

STANDARD_HEIGHT = 0.10
"""Height [m] of the standard object point above the robot base frame's origin.

The robot stands on the table (its base frame at the table top), so this is the height of a
drawer handle or a cupboard knob low on a cabinet standing on the same table. Chosen by
measurement: over the seven Table VII motions at 0.6 and 0.8 m, heights of 0.10–0.20 m suit the
built-in arms best (at 0.30 m, damped least squares from 8 starts found no horizontal-hand
Panda pose anywhere 0.3–0.9 m ahead)."""

STANDARD_CAMERA_BACK = 0.10
"""How far [m] behind the base (against the object's bearing) the standard camera sits."""

STANDARD_CAMERA_HEIGHT = 0.70
"""Height [m] of the standard camera above the base frame (a mast or head camera)."""

_ROTATION_TOLERANCE = 1e-6

MAX_IMAGE_SIDE = 16384
"""[px] Largest image width or height a scene file may declare (checked before any array is
read, so a typo cannot allocate terabytes)."""

WristPose = pin.SE3 | Callable[[str], pin.SE3]
"""The wrist link's pose in the base frame at capture time, or a function of the link's name."""


def _check_rotation(rotation: np.ndarray, what: str) -> None:
    r = np.asarray(rotation, dtype=float)
    if r.shape != (3, 3) or not np.isfinite(r).all():
        raise InvalidCameraPoseError(
            f"{what}: the rotation must be a finite 3×3 matrix, got {r.shape}."
        )
    ortho = float(np.abs(r.T @ r - np.eye(3)).max())
    det = float(np.linalg.det(r))
    if ortho > _ROTATION_TOLERANCE or abs(det - 1.0) > _ROTATION_TOLERANCE:
        raise InvalidCameraPoseError(
            f"{what}: the rotation is not a rotation (|RᵀR − I|max = {ortho:.3g}, det = {det:.6g}; "
            f"both must be within {_ROTATION_TOLERANCE} of I and +1). A scaled or mirrored matrix "
            "does not describe a camera pose; re-orthonormalise it (e.g. pinocchio's "
            "`pin.Quaternion(R).normalized().matrix()`) or fix its source."
        )


def _as_se3(pose: Any, what: str) -> pin.SE3:
    if isinstance(pose, pin.SE3):
        rotation, translation = np.array(pose.rotation), np.array(pose.translation)
    else:
        m = np.asarray(pose, dtype=float)
        if m.shape != (4, 4):
            raise InvalidCameraPoseError(
                f"{what} must be a pinocchio.SE3 or a 4×4 homogeneous matrix, got {type(pose)}."
            )
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise InvalidCameraPoseError(
                f"{what}: the last row of the 4×4 matrix is not (0 0 0 1)."
            )
        rotation, translation = m[:3, :3].copy(), m[:3, 3].copy()
    _check_rotation(rotation, what)
    if not np.isfinite(translation).all():
        raise InvalidCameraPoseError(
            f"{what}: the translation {translation.tolist()} is not finite."
        )
    return pin.SE3(rotation, translation)


def _pose_to_json(pose: pin.SE3) -> dict[str, list[float]]:
    xyzquat = pin.SE3ToXYZQUAT(pose)
    return {
        "position": [float(v) for v in xyzquat[:3]],
        "quaternion": [float(v) for v in xyzquat[3:]],
    }


def _pose_from_json(data: Any, what: str) -> pin.SE3:
    if not isinstance(data, Mapping):
        raise SceneFileError(f"{what} must be an object with position and quaternion (x, y, z, w).")
    if "matrix" in data:
        return _as_se3(np.asarray(data["matrix"], dtype=float), what)
    try:
        position = np.asarray(data["position"], dtype=float)
        quat = np.asarray(data["quaternion"], dtype=float)
    except KeyError as exc:
        raise SceneFileError(
            f"{what} lacks {exc.args[0]!r}; give position [x, y, z] [m] and quaternion "
            "[x, y, z, w], or a 4×4 matrix."
        ) from exc
    if position.shape != (3,) or quat.shape != (4,):
        raise SceneFileError(f"{what}: position must have 3 values and quaternion 4 (x, y, z, w).")
    norm = float(np.linalg.norm(quat))
    if not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
        raise InvalidCameraPoseError(
            f"{what}: quaternion {quat.tolist()} has norm {norm:.9g}, so it is not a rotation; "
            "write a unit quaternion (x, y, z, w)."
        )
    return _as_se3(pin.XYZQUATToSE3(np.concatenate([position, quat])), what)


def look_at(eye: Any, target: Any, up: Any = (0.0, 0.0, 1.0)) -> pin.SE3:
    """The pose of a camera at ``eye`` [m] whose optical axis passes through ``target`` [m].

    Both in the same (base) frame; the image's "up" (−y of the camera) leans towards ``up``.
    """
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    z = target - eye
    if np.linalg.norm(z) < 1e-9:
        raise InvalidCameraPoseError("look_at: eye and target coincide.")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise InvalidCameraPoseError(
            "look_at: the optical axis is parallel to `up`; pick another up."
        )
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return pin.SE3(np.column_stack([x, y, z]), eye)


@dataclass(frozen=True, eq=False)
class Scene:
    """A camera on (or in front of) the robot, with what it saw.

    Attributes:
        intrinsics: the camera model (:class:`predictor.camera.Intrinsics`).
        camera_pose: the camera frame in the robot base frame (``mount="fixed"``) or in
            ``wrist_frame`` (``mount="wrist"``); see the module docstring.
        depth: ``(H, W)`` float depth [m] (z in the camera frame; 0 = no value), or ``None``.
            Stored as a read-only copy; convert raw ``uint16`` with
            :func:`predictor.camera.depth_to_metres`.
        image: ``(H, W, 3)`` uint8 colour image (RGB), or ``None``.
        mount: ``"fixed"`` or ``"wrist"``.
        wrist_frame: the link the camera is mounted on (``mount="wrist"`` only).
        depth_window: side [px] of the median window of the robust depth (odd).
        depth_range: ``(min, max)`` valid depth [m].
        object_box: ``(x1, y1, x2, y2)`` [px, edge coordinates as a detector writes them] of the
            object's detection in the image, if known (the square crop of Section VI.E is cut
            around it, :func:`predictor.region.square_crop`).
        object_point: the object point [m] in the base frame, where known (built-in scenes).
        obstacles: user obstacles (:class:`retarget.world.Obstacle`, base frame) around the
            object; the JSON ``obstacles`` list (see :mod:`retarget.world.obstacles`).
    """

    intrinsics: Intrinsics
    camera_pose: pin.SE3
    depth: np.ndarray | None = None
    image: np.ndarray | None = None
    mount: str = "fixed"
    wrist_frame: str | None = None
    depth_window: int = DEFAULT_DEPTH_WINDOW
    depth_range: tuple[float, float] = field(default=DEFAULT_DEPTH_RANGE)
    object_box: tuple[float, float, float, float] | None = None
    object_point: np.ndarray | None = None
    obstacles: tuple = ()

    def __post_init__(self) -> None:
        if not isinstance(self.intrinsics, Intrinsics):
            raise SceneError(
                f"Scene intrinsics must be a predictor.camera.Intrinsics, got "
                f"{type(self.intrinsics).__name__}."
            )
        object.__setattr__(self, "camera_pose", _as_se3(self.camera_pose, "Scene camera_pose"))
        object.__setattr__(self, "obstacles", tuple(self.obstacles or ()))
        if self.mount not in ("fixed", "wrist"):
            raise SceneError(f"Scene mount={self.mount!r}; use 'fixed' or 'wrist'.")
        if self.mount == "wrist" and not self.wrist_frame:
            raise SceneError(
                "Scene mount='wrist' needs wrist_frame, the link the camera is mounted on; its "
                "camera_pose is then the camera in that link's frame."
            )
        if self.mount == "fixed" and self.wrist_frame is not None:
            raise SceneError(
                f"Scene mount='fixed' with wrist_frame={self.wrist_frame!r}; set mount='wrist' or "
                "drop wrist_frame."
            )
        shape = self.intrinsics.shape
        if self.depth is not None:
            d = np.array(self.depth)
            if not np.issubdtype(d.dtype, np.floating):
                raise SceneError(
                    f"Scene depth has dtype {d.dtype}; give metres as floats (convert raw sensor "
                    "units with predictor.camera.depth_to_metres(depth, depth_scale))."
                )
            if d.shape != shape:
                raise SceneError(
                    f"Scene depth has shape {d.shape} but the intrinsics are "
                    f"{self.intrinsics.width}×{self.intrinsics.height} (expected {shape})."
                )
            d = d.astype(float)
            d.setflags(write=False)
            object.__setattr__(self, "depth", d)
        if self.image is not None:
            im = np.array(self.image)
            if im.shape != (*shape, 3) or im.dtype != np.uint8:
                raise SceneError(
                    f"Scene image is {im.shape} {im.dtype}; expected {(*shape, 3)} uint8 (RGB)."
                )
            im.setflags(write=False)
            object.__setattr__(self, "image", im)
        w = self.depth_window
        if isinstance(w, bool) or int(w) != w or w < 1 or w % 2 == 0:
            raise SceneError(f"Scene depth_window={w!r} must be a positive odd number of pixels.")
        object.__setattr__(self, "depth_window", int(w))
        lo, hi = (float(v) for v in self.depth_range)
        if not (0.0 <= lo < hi):
            raise SceneError(
                f"Scene depth_range={self.depth_range!r} must be (min, max) [m], min < max."
            )
        object.__setattr__(self, "depth_range", (lo, hi))
        if self.object_box is not None:
            b = tuple(float(v) for v in self.object_box)
            if len(b) != 4 or not (b[2] > b[0] and b[3] > b[1]):
                raise SceneError(f"Scene object_box={self.object_box!r} must be (x1, y1, x2, y2).")
            w, h = self.intrinsics.width, self.intrinsics.height
            if b[2] <= 0 or b[3] <= 0 or b[0] >= w or b[1] >= h:
                raise SceneError(
                    f"Scene object_box={[round(v, 3) for v in b]} lies outside the {w}×{h} image;"
                    " give the box in pixels of this image (x1, y1, x2, y2)"
                )
            object.__setattr__(self, "object_box", b)
        if self.object_point is not None:
            p = np.array(self.object_point, dtype=float)
            if p.shape != (3,) or not np.isfinite(p).all():
                raise SceneError(f"Scene object_point must be 3 finite values [m], got {p.shape}.")
            p.setflags(write=False)
            object.__setattr__(self, "object_point", p)

    # ------------------------------------------------------------------ poses

    def camera_in_base(self, wrist_pose: WristPose | None = None) -> pin.SE3:
        """The camera frame in the robot base frame (a new SE3).

        ``wrist_pose`` is needed (and only allowed) for a wrist-mounted camera: the wrist link's
        pose in the base frame at capture time, or a callable ``f(wrist_frame) -> SE3``.
        """
        if self.mount == "fixed":
            if wrist_pose is not None:
                raise SceneError(
                    "wrist_pose given for a fixed camera; drop it or set mount='wrist'."
                )
            return pin.SE3(self.camera_pose)
        if wrist_pose is None:
            raise MissingWristPoseError(
                f"The camera is mounted on {self.wrist_frame!r}; pass wrist_pose=, that link's "
                "pose in the base frame when the image was taken (a pinocchio.SE3, or a callable "
                "taking the link name, e.g. lambda name: robot.frame_pose(name, q_capture))."
            )
        pose = wrist_pose(self.wrist_frame) if callable(wrist_pose) else wrist_pose
        return _as_se3(pose, f"wrist pose of {self.wrist_frame!r}") * self.camera_pose

    # ------------------------------------------------------------------ JSON and files

    def to_json(self, *, inline: bool = False) -> dict[str, Any]:
        """A JSON-ready dict. Arrays are written inline as nested lists when ``inline`` is true,
        else left out (``null``); :meth:`save` writes them as sibling ``.npy`` files."""
        return {
            "schema": SCENE_SCHEMA,
            "intrinsics": self.intrinsics.to_json(),
            "camera_pose": _pose_to_json(self.camera_pose),
            "mount": self.mount,
            "wrist_frame": self.wrist_frame,
            "depth_window": self.depth_window,
            "depth_range": list(self.depth_range),
            "object_box": None if self.object_box is None else list(self.object_box),
            "object_point": None if self.object_point is None else self.object_point.tolist(),
            "depth": self.depth.tolist() if inline and self.depth is not None else None,
            "image": self.image.tolist() if inline and self.image is not None else None,
            "obstacles": [o.to_json() for o in self.obstacles],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any] | str, base_dir: str | Path | None = None) -> Scene:
        """A scene from :meth:`to_json`'s dict (or JSON text); ``depth``/``image`` given as file
        names are read relative to ``base_dir`` (the JSON file's folder)."""
        if isinstance(data, str):
            data = jsonfile.loads(data, what="Scene JSON", error=SceneFileError)
        if not isinstance(data, Mapping):
            raise SceneFileError(
                "A scene JSON must be an object (see retarget.place.scene's docstring)."
            )
        schema = data.get("schema", SCENE_SCHEMA)
        if schema != SCENE_SCHEMA:
            raise SceneFileError(f"Scene schema {schema!r} is not {SCENE_SCHEMA!r}.")
        for key in ("intrinsics", "camera_pose"):
            if key not in data:
                raise SceneFileError(
                    f"Scene JSON lacks {key!r}; it holds {sorted(map(str, data))}."
                )
        shape = _validate_scene_json(data)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        try:
            intrinsics = Intrinsics.from_json(data["intrinsics"])
        except PredictionError as exc:
            raise SceneFileError(f"Scene intrinsics: {exc}") from exc
        depth = _read_array(data.get("depth"), base, "depth", float, shape)
        image = _read_array(data.get("image"), base, "image", np.uint8, (*shape, 3))
        box = data.get("object_box")
        point = data.get("object_point")
        from retarget.world.obstacles import obstacles_from_json  # obstacles: issue 11

        obstacles = obstacles_from_json(data.get("obstacles"), base)
        return cls(
            intrinsics=intrinsics,
            camera_pose=_pose_from_json(data["camera_pose"], "Scene camera_pose"),
            depth=depth,
            image=image,
            mount=data.get("mount", "fixed"),
            wrist_frame=data.get("wrist_frame"),
            depth_window=data.get("depth_window", DEFAULT_DEPTH_WINDOW),
            depth_range=tuple(data.get("depth_range", DEFAULT_DEPTH_RANGE)),
            object_box=None if box is None else tuple(box),
            object_point=None if point is None else np.asarray(point, dtype=float),
            obstacles=obstacles,
        )

    def save(self, path: str | Path) -> Path:
        """Write ``path`` (JSON) and, next to it, ``<stem>.depth.npy`` / ``<stem>.image.npy``.

        Each file is written whole or not at all (temp file + ``os.replace``). Returns ``path``.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data = self.to_json()
        for key, array in (("depth", self.depth), ("image", self.image)):
            if array is not None:
                name = f"{path.stem}.{key}.npy"
                _atomic_write(path.parent / name, lambda f, a=array: np.save(f, a), binary=True)
                data[key] = name
        text = json.dumps(data, indent=2)
        _atomic_write(path, lambda f: f.write(text), binary=False)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """Read a scene written by :meth:`save` (or by hand, see the module docstring)."""
        if not isinstance(path, (str, os.PathLike)):
            raise SceneFileError(f"Scene.load(path=...): expected a file path, got {path!r}")
        path = Path(path)
        try:
            data = jsonfile.read_json(path, what="scene file", error=SceneFileError)
        except SceneFileError as exc:
            raise SceneFileError(f"Cannot read scene file: {exc}") from None
        from retarget.world.obstacles import ObstacleError

        try:
            return cls.from_json(data, base_dir=path.parent)
        except SceneFileError as exc:
            raise SceneFileError(f"scene file {str(path)!r}: {exc}") from exc
        except (SceneError, ObstacleError) as exc:  # from the fields' checks: same class
            named = copy.copy(exc)
            named.args = (f"scene file {str(path)!r}: {exc}",)
            raise named from exc

    # ------------------------------------------------------------------ the built-in scene

    @classmethod
    def standard(
        cls,
        distance: float = 0.6,
        height: float = STANDARD_HEIGHT,
        bearing: float = 0.0,
        *,
        intrinsics: Intrinsics | None = None,
        camera_back: float = STANDARD_CAMERA_BACK,
        camera_height: float = STANDARD_CAMERA_HEIGHT,
        face_size: tuple[float, float] = (0.5, 0.4),
        wall_behind: float = 1.0,
    ) -> Scene:
        """The built-in scene: an object's front face seen by a camera on the robot.

        The object point stands ``distance`` [m] from the base origin along the horizontal
        direction ``bearing`` [rad] (0 = the base's x axis, positive towards +y), ``height`` [m]
        above the base frame. The camera (RealSense-D435-like 640×480 by default,
        :meth:`Intrinsics.standard`) sits ``camera_back`` behind the base and ``camera_height``
        above it, on the bearing line, looking at the object point: the optical axis (the
        principal point's ray) hits it. The depth image is rendered exactly (z in the camera
        frame) from three planes: the object's vertical front face, facing the robot, centred
        laterally on the point and spanning ``face_size = (width, height)`` [m] around it
        (down to the table when that is lower); the table top ``z = 0``; and a wall
        ``wall_behind`` [m] behind the face. Rays hitting none of them read 0 (invalid). The
        colour image shades the three planes; ``object_box`` is the face's bounding box in the
        image and ``object_point`` the point.
        """
        if not (distance > 0 and math.isfinite(distance)):
            raise SceneError(f"Scene.standard distance={distance!r} m must be positive.")
        if not all(math.isfinite(v) for v in (height, bearing, camera_back, camera_height)):
            raise SceneError("Scene.standard height, bearing and camera placement must be finite.")
        from predictor.prediction import MAX_TRAJECTORY_EXTENT

        far = max(distance, abs(height), abs(camera_back), abs(camera_height))
        if far > MAX_TRAJECTORY_EXTENT:  # the camera's look-at lost every digit: "parallel to up"
            raise SceneError(
                f"Scene.standard distance={distance:g} m, height={height:g} m: more than"
                f" {MAX_TRAJECTORY_EXTENT:g} m from the base, out of any arm's reach; check the"
                " units, metres"
            )
        cam = intrinsics if intrinsics is not None else Intrinsics.standard()
        c, s = math.cos(bearing), math.sin(bearing)
        forward, lateral = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
        target = distance * forward + np.array([0.0, 0.0, height])
        eye = -camera_back * forward + np.array([0.0, 0.0, camera_height])
        pose = look_at(eye, target)

        # One ray per pixel, with camera-z = 1 so that a hit at ray parameter t has depth t.
        vv, uu = np.mgrid[0 : cam.height, 0 : cam.width]
        pixels = np.column_stack([uu.ravel(), vv.ravel()]).astype(float)
        rays = np.column_stack([cam.undistort_normalised(pixels), np.ones(len(pixels))])
        dirs = rays @ pose.rotation.T
        half_w = face_size[0] / 2.0
        z_lo = min(0.0, height - face_size[1] / 2.0)
        z_hi = height + face_size[1] / 2.0
        with np.errstate(divide="ignore", invalid="ignore"):
            along = dirs @ forward
            t_face = (distance - eye @ forward) / along
            hit = eye + t_face[:, None] * dirs
            on_face = (
                (t_face > 0)
                & (np.abs(hit @ lateral) <= half_w)
                & (hit[:, 2] >= z_lo)
                & (hit[:, 2] <= z_hi)
            )
            t_table = np.where(dirs[:, 2] < 0, -eye[2] / dirs[:, 2], np.inf)
            t_wall = (distance + wall_behind - eye @ forward) / along
        t_face = np.where(on_face, t_face, np.inf)
        t_wall = np.where(t_wall > 0, t_wall, np.inf)
        stack = np.column_stack([t_face, t_table, t_wall])
        which = np.argmin(stack, axis=1)
        t = stack[np.arange(len(stack)), which]
        depth = np.where(np.isfinite(t), t, 0.0).reshape(cam.shape)
        colours = np.array([[150, 150, 160], [170, 120, 80], [230, 230, 225]], dtype=float)
        shade = np.clip(1.15 - 0.08 * depth.ravel(), 0.6, 1.0)
        rgb = colours[which] * shade[:, None]
        rgb[~np.isfinite(t)] = 0.0
        image = np.clip(rgb, 0, 255).astype(np.uint8).reshape(*cam.shape, 3)

        corners = [
            distance * forward + sl * half_w * lateral + np.array([0.0, 0.0, z])
            for sl in (-1.0, 1.0)
            for z in (z_lo, z_hi)
        ]
        in_cam = [pose.actInv(p) for p in corners]
        box = None
        if all(p[2] > 0 for p in in_cam):
            uv = cam.project(np.array(in_cam)) + 0.5  # pixel centres → edge coordinates
            x1, y1 = np.clip(uv.min(axis=0), 0, [cam.width, cam.height])
            x2, y2 = np.clip(uv.max(axis=0), 0, [cam.width, cam.height])
            if x2 > x1 and y2 > y1:
                box = (float(x1), float(y1), float(x2), float(y2))
        return cls(
            intrinsics=cam,
            camera_pose=pose,
            depth=depth,
            image=image,
            object_box=box,
            object_point=target,
        )


_SCENE_KEYS = (
    "schema",
    "intrinsics",
    "camera_pose",
    "mount",
    "wrist_frame",
    "depth_window",
    "depth_range",
    "object_box",
    "object_point",
    "depth",
    "image",
    "obstacles",
)


def _validate_scene_json(data: Mapping[str, Any]) -> tuple[int, int]:
    """Check a scene dict's fields by path before anything is built; returns (H, W).

    Unknown keys are kept for other readers, unless one is a near miss of a known key (a
    misspelt "obstacles" would silently drop them).
    """
    err = SceneFileError
    for key in data:
        near = difflib.get_close_matches(str(key), _SCENE_KEYS, n=1, cutoff=0.8)
        if key not in _SCENE_KEYS and near:  # a misspelt "obstacles" dropped every obstacle
            raise err(f"unknown key {key!r}: did you mean {near[0]!r}?")
    intr = data["intrinsics"]
    if not isinstance(intr, Mapping):
        raise err(f"intrinsics: expected an object (fx, fy, cx, cy, width, height), got {intr!r}")
    for key in ("width", "height"):
        if key in intr:
            jsonfile.integer(intr[key], f"intrinsics.{key}", err, low=1)
            if intr[key] > MAX_IMAGE_SIDE:
                raise err(
                    f"intrinsics.{key}: {intr[key]} px is more than {MAX_IMAGE_SIDE} px; check the"
                    " camera's image size"
                )
    for key in ("fx", "fy", "cx", "cy", "ppx", "ppy"):
        if key in intr:
            jsonfile.number(intr[key], f"intrinsics.{key}", err, unit="px")
    for key in ("distortion", "coeffs", "dist_coeffs"):
        if key in intr and intr[key] is not None:
            jsonfile.numbers(intr[key], f"intrinsics.{key}", err, ndim=1, max_size=16)
    if "camera_matrix" in intr:
        jsonfile.numbers(
            intr["camera_matrix"], "intrinsics.camera_matrix", err, ndim=2, shape=(3, 3)
        )
    pose = data["camera_pose"]
    if not isinstance(pose, Mapping):
        raise err(
            f"camera_pose: expected an object with position [x, y, z] [m] and quaternion"
            f" [x, y, z, w], got {type(pose).__name__}"
        )
    if "matrix" in pose and ("position" in pose or "quaternion" in pose):
        raise err(
            "camera_pose: give the pose as 'matrix' or as 'position' + 'quaternion', not both"
        )
    if "matrix" in pose:
        jsonfile.numbers(pose["matrix"], "camera_pose.matrix", err, ndim=2, shape=(4, 4))
    else:
        for key, n in (("position", 3), ("quaternion", 4)):
            if key in pose:
                jsonfile.numbers(pose[key], f"camera_pose.{key}", err, ndim=1, shape=(n,))
    for key, n in (("depth_range", 2), ("object_box", 4), ("object_point", 3)):
        if data.get(key) is not None:
            jsonfile.numbers(data[key], key, err, ndim=1, shape=(n,))
    if "depth_window" in data:
        jsonfile.integer(data["depth_window"], "depth_window", err, low=1)
    for key in ("mount", "wrist_frame"):
        if data.get(key) is not None and not isinstance(data[key], str):
            raise err(f"{key}: expected text, got {type(data[key]).__name__}")
    for key in ("depth", "image"):
        v = data.get(key)
        if v is not None and not isinstance(v, (str, list)):
            raise err(
                f"{key}: expected the file name of a .npy array beside the scene, inline nested"
                f" lists, or null; got {type(v).__name__}"
            )
    w, h = intr.get("width"), intr.get("height")
    return (int(h), int(w)) if w is not None and h is not None else (0, 0)


def _read_array(
    value: Any, base: Path, key: str, dtype: Any, shape: tuple[int, ...] = ()
) -> np.ndarray | None:
    """An array from a sibling ``.npy`` file name or inline lists; its shape is checked against
    ``shape`` (from the intrinsics) before the data is read or converted."""
    if value is None:
        return None
    check = bool(shape) and all(shape)
    if isinstance(value, str):
        path = base / value
        try:
            arr = np.load(path, allow_pickle=False, mmap_mode="r")
        except (OSError, ValueError, EOFError) as exc:  # EOFError: an empty file
            raise SceneFileError(
                f"Cannot read scene {key} file {str(path)!r}: {exc or type(exc).__name__}."
            ) from exc
        if not isinstance(arr, np.ndarray):
            raise SceneFileError(f"scene {key} file {str(path)!r} holds no single array")
        if check and arr.shape != shape:
            raise SceneFileError(
                f"{key}: the array in {str(path)!r} has shape {arr.shape}, the intrinsics say"
                f" {shape}"
            )
        return np.array(arr)
    dims = jsonfile.shape_of(value, key, SceneFileError, len(shape) if shape else 2)
    if check and dims != shape:
        raise SceneFileError(f"{key}: inline array has shape {dims}, the intrinsics say {shape}")
    try:
        raw = np.asarray(value)  # no dtype: numbers written as text are refused, not parsed
        arr = raw.astype(float) if raw.dtype.kind in "iuf" else None
    except (TypeError, ValueError, OverflowError):
        arr = None
    if arr is None or (check and arr.shape != shape) or not np.isfinite(arr).all():
        jsonfile.numbers(value, key, SceneFileError, ndim=len(dims))
        raise SceneFileError(f"Scene {key} inline array is not rectangular numbers.")
    if np.dtype(dtype) == np.uint8:
        if arr.size and (arr.min() < 0 or arr.max() > 255 or not np.all(arr == np.round(arr))):
            raise SceneFileError(f"{key}: an image holds integers 0..255 (RGB)")
        return arr.astype(np.uint8)
    return arr.astype(dtype)


def _atomic_write(path: Path, write: Callable[[Any], Any], *, binary: bool) -> None:
    """Write ``path`` whole or not at all through ``write(open_file)`` (binary or text)."""

    def through_file(tmp: Path) -> None:
        with open(tmp, "wb" if binary else "w") as f:
            write(f)

    atomic_write(path, through_file)


# ---------------------------------------------------------------------- the start point


@dataclass(frozen=True, eq=False)
class StartPoint:
    """Where an interaction starts, and how it was found.

    Attributes:
        position: ``(3,)`` [m] in the robot base frame.
        point_camera: ``(3,)`` [m] in the camera frame.
        pixel: ``(u, v)`` [px] in the full image (the region centre mapped out of the crop).
        map_pixel: ``(u, v)`` [heatmap px] of the region centre.
        depth: the robust depth [m] at ``pixel``.
    """

    position: np.ndarray
    point_camera: np.ndarray
    pixel: np.ndarray
    map_pixel: np.ndarray
    depth: float


def locate_start(
    scene: Scene,
    heatmap: Any,
    crop_box: CropBox | Any | None = None,
    *,
    method: str = "box",
    threshold: float = DEFAULT_REGION_THRESHOLD,
    wrist_pose: WristPose | None = None,
) -> StartPoint:
    """Region centre → full-image pixel → robust depth → deprojection → base frame.

    Args:
        scene: the camera, its pose and the depth image (required).
        heatmap: ``(H, W)`` interaction-region map of the crop (or of the whole image).
        crop_box: the crop the heatmap covers, as a :class:`~predictor.region.CropBox` (or its
            JSON / ``(x0, y0, x1, y1)``); ``None`` = the whole image.
        method, threshold: see :func:`predictor.region.region_centre` (``"box"``, 0.5 × max).
        wrist_pose: for a wrist camera, see :meth:`Scene.camera_in_base`.
    """
    if scene.depth is None:
        raise NoDepthAtStartError(
            "The scene has no depth image, so the region centre cannot be deprojected; give the "
            "scene a depth image (Scene(depth=...)) or use Scene.standard()."
        )
    if crop_box is None:
        crop = CropBox.full(scene.intrinsics.width, scene.intrinsics.height)
    elif isinstance(crop_box, CropBox):
        crop = crop_box
    else:
        crop = CropBox.from_json(crop_box)
    hm = np.asarray(heatmap, dtype=float)
    centre = region_centre(hm, method=method, threshold=threshold)
    pixel = crop.to_image(centre, hm.shape if hm.ndim == 2 else None)
    inside = (-0.5 <= pixel[0] < scene.intrinsics.width - 0.5) and (
        -0.5 <= pixel[1] < scene.intrinsics.height - 0.5
    )
    if not inside:
        raise NoDepthAtStartError(
            f"The region centre maps to pixel ({pixel[0]:.1f}, {pixel[1]:.1f}), outside the "
            f"{scene.intrinsics.width}×{scene.intrinsics.height} image (crop {crop.to_json()}); "
            "the interaction region lies in the crop's padding. Check the crop box."
        )
    depth = depth_in_window(
        scene.depth,
        pixel,
        window=scene.depth_window,
        depth_scale=1.0,
        depth_range=scene.depth_range,
    )
    if math.isnan(depth):
        w = scene.depth_window
        raise NoDepthAtStartError(
            f"No valid depth in the {w}×{w} window around the region centre at pixel "
            f"({pixel[0]:.1f}, {pixel[1]:.1f}) (valid: {scene.depth_range[0]}–"
            f"{scene.depth_range[1]} m). The region lies in the camera's blind area; widen "
            "Scene.depth_window, fill the depth image, or check the crop box."
        )
    point_camera = scene.intrinsics.deproject(pixel, depth)
    position = scene.camera_in_base(wrist_pose).act(point_camera)
    return StartPoint(
        position=np.asarray(position, dtype=float),
        point_camera=point_camera,
        pixel=pixel,
        map_pixel=centre,
        depth=depth,
    )


def start_point(
    scene: Scene,
    heatmap: Any,
    crop_box: CropBox | Any | None = None,
    *,
    method: str = "box",
    threshold: float = DEFAULT_REGION_THRESHOLD,
    wrist_pose: WristPose | None = None,
) -> np.ndarray:
    """The interaction's start point ``(3,)`` [m] in the robot base frame (see
    :func:`locate_start`, which also returns the pixel and depth used)."""
    return locate_start(
        scene, heatmap, crop_box, method=method, threshold=threshold, wrist_pose=wrist_pose
    ).position
