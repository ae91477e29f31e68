"""A PNG of an extraction: raw centres, kept ones and the final trajectory in 3D (matplotlib)."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from predictor.atomic import atomic_write_bytes
from predictor.camera.intrinsics import Intrinsics
from predictor.camera.pose import as_pose_matrix
from predictor.extraction.pipeline import Extraction

__all__ = ["plot_extraction"]


def plot_extraction(
    extraction: Extraction,
    intrinsics: Intrinsics,
    camera_pose: object,
    path: str | os.PathLike[str] | None = None,
    *,
    title: str = "",
) -> bytes:
    """Render ``extraction`` and return the PNG bytes (also written to ``path`` if given,
    atomically).

    Left: in the robot base frame [m], every centre with a valid depth deprojected (grey: kept;
    red: removed as a depth jump), the filtered path (blue) and the 31 resampled points (green,
    the start marked). Right: the depth [m] at each frame's centre, marking the removals.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    d = extraction.diagnostics
    m = as_pose_matrix(camera_pose)
    valid = np.isfinite(d.depths) & np.isfinite(d.centres).all(axis=1)
    idx = np.flatnonzero(valid)
    raw_cam = intrinsics.deproject(d.centres[idx], d.depths[idx]) if idx.size else np.zeros((0, 3))
    raw = raw_cam @ m[:3, :3].T + m[:3, 3]
    jumped = np.isin(idx, d.removed.get("depth_jump", ()))

    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    if raw.size:
        ax.scatter(*raw[~jumped].T, s=6, c="0.6", label="raw centres (kept)")
        ax.scatter(*raw[jumped].T, s=14, c="tab:red", marker="x", label="removed: depth jump")
    ax.plot(*d.path_base.T, c="tab:blue", lw=1.2, label="filtered (MAF)")
    pts = extraction.points_base
    ax.plot(*pts.T, "o-", c="tab:green", ms=3, lw=1.5, label=f"{len(pts)} points")
    ax.scatter(*pts[0], s=60, c="green", edgecolors="k", label="start")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title("robot base frame")

    ax2 = fig.add_subplot(1, 2, 2)
    frames = np.arange(d.frames)
    ax2.plot(frames[valid], d.depths[valid], ".", c="0.5", label="depth at centre")
    kept = d.kept_frames
    ax2.plot(kept, d.depths[kept], ".", c="tab:blue", label=f"kept ({len(kept)})")
    for key, colour, marker in (
        ("depth_jump", "tab:red", "x"),
        ("blind_area", "tab:orange", "v"),
        ("no_box", "k", "|"),
    ):
        frames_removed = np.asarray(d.removed.get(key, ()), dtype=int)
        if frames_removed.size:
            y = np.where(
                np.isfinite(d.depths[frames_removed]),
                d.depths[frames_removed],
                np.nanmin(d.depths[kept]) if kept.size else 0.0,
            )
            ax2.plot(frames_removed, y, marker, c=colour, label=f"{key} ({frames_removed.size})")
    ax2.set_xlabel("frame")
    ax2.set_ylabel("depth [m]")
    ax2.legend(fontsize=7)
    ax2.set_title("depth at the hand-box centre")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    data = buf.getvalue()
    if path is not None:
        write_bytes_atomic(Path(path), data)
    return data


# the name irmt.cli.extract imports; one implementation for every whole-or-nothing write
write_bytes_atomic = atomic_write_bytes
