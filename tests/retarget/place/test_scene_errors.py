"""Scene files on hostile content: every error is a SceneFileError naming the field."""

from __future__ import annotations

import json

import numpy as np
import pytest

from retarget.errors import SceneFileError
from retarget.place.scene import Scene


def test_scene_library_errors_are_scene_errors(tmp_path):
    path = tmp_path / "s.json"
    Scene.standard(0.6).save(path)
    data = json.loads(path.read_text())
    data["depth_range"] = 0.3
    with pytest.raises(SceneFileError, match="depth_range: expected a list"):
        Scene.from_json(data, base_dir=tmp_path)
    data = json.loads(path.read_text())
    np.save(tmp_path / "s.depth.npy", np.zeros((10, 10)))  # the file lies about the camera
    with pytest.raises(SceneFileError, match=r"shape \(10, 10\), the intrinsics say \(480, 640\)"):
        Scene.from_json(data, base_dir=tmp_path)
    data["image"] = [[["a"] * 3] * 640] * 480
    data["depth"] = None
    with pytest.raises(SceneFileError, match=r"image\[0\]\[0\]\[0\]"):
        Scene.from_json(data, base_dir=tmp_path)
    with pytest.raises(SceneFileError, match="file path"):
        Scene.load(None)  # type: ignore[arg-type]
