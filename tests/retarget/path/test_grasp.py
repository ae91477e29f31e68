"""Grasp presets: the data file, overrides, and the tool rotation on any robot's axes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from predictor.vocabulary import MOTIONS, MotionSpec, table_i_vocabulary
from retarget.errors import GraspAxesError, GraspPresetError, UnknownMotionError
from retarget.path.grasp import (
    FREE_AXES,
    ORIENTATIONS,
    GraspPreset,
    closing_direction,
    free_axes_in_tool,
    grasp_presets,
    grasp_rotation,
)

VOCAB = table_i_vocabulary()
PRESETS = grasp_presets(vocabulary=VOCAB)


def _random_axes(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q[:, 0], q[:, 1]


AXES = [
    (np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])),  # Panda-like: z approaches, y closes
    (np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])),
    (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0])),
    *[_random_axes(np.random.default_rng(seed)) for seed in range(3)],
]


def test_every_table_i_motion_has_a_preset():
    assert set(PRESETS) == set(MOTIONS)
    for name, preset in PRESETS.items():
        assert preset.motion == name
        assert np.linalg.norm(preset.approach) == pytest.approx(1.0, abs=1e-15)
        assert preset.orientation in ORIENTATIONS and set(preset.free) <= set(FREE_AXES)
        assert preset.pregrasp >= 0.0 and preset.note


def test_named_presets():
    np.testing.assert_array_equal(PRESETS["pull open"].approach, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(PRESETS["pull open"].closing, [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(PRESETS["mix"].approach, [0.0, 0.0, -1.0])
    assert PRESETS["mix"].free == ("approach",)
    np.testing.assert_array_equal(PRESETS["shake"].approach, [1.0, 0.0, 0.0])
    assert PRESETS["shake"].free == ("normal",)
    np.testing.assert_allclose(PRESETS["shake"].normal, [0.0, 0.0, 1.0], atol=1e-15)
    np.testing.assert_array_equal(PRESETS["take"].approach, [1.0, 0.0, 0.0])
    assert PRESETS["revolute open"].orientation == "hinge"
    assert PRESETS["rotate open"].orientation == "template"
    assert PRESETS["pull open"].orientation == "fixed"
    assert PRESETS["pull open"].pregrasp == pytest.approx(0.10)


@pytest.mark.parametrize("motion", MOTIONS)
@pytest.mark.parametrize("axes", range(len(AXES)))
def test_grasp_rotation_is_proper_and_aligns_axes(motion, axes):
    a, c = AXES[axes]
    preset = PRESETS[motion]
    rot = grasp_rotation(preset, a, c)
    assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(rot @ a, preset.approach, atol=1e-12)
    np.testing.assert_allclose(rot @ c, preset.closing, atol=1e-12)
    np.testing.assert_allclose(rot @ np.cross(a, c), preset.normal, atol=1e-12)


def test_panda_pull_open_drawer():
    rot = grasp_rotation(PRESETS["pull open"], [0, 0, 1], [0, 1, 0])
    np.testing.assert_allclose(rot, [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)
    # horizontal fingers closing across a vertical handle
    assert abs(rot[2, 1]) < 1e-15
    vertical = grasp_presets({"pull open": {"roll_deg": 90}}, vocabulary=VOCAB)["pull open"]
    np.testing.assert_allclose(vertical.closing, [0.0, 0.0, 1.0], atol=1e-15)


def test_closing_direction_reference_and_roll():
    np.testing.assert_allclose(closing_direction([1, 0, 0], 0.0), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(closing_direction([0, 0, -1], 0.0), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(closing_direction([0, 0, -1], math.pi / 2), [1, 0, 0], atol=1e-15)
    tilted = closing_direction([1, 1, -1], 0.3)
    assert tilted @ np.array([1, 1, -1]) == pytest.approx(0.0, abs=1e-15)


def test_free_axes_in_tool_frame():
    panda = ([0, 0, 1], [0, 1, 0])  # normal = z x y = -x
    assert free_axes_in_tool(PRESETS["shake"], *panda).tolist() == [True, False, False]
    assert free_axes_in_tool(PRESETS["mix"], *panda).tolist() == [False, False, True]
    assert free_axes_in_tool(PRESETS["pull open"], *panda).tolist() == [False, False, False]
    with pytest.raises(GraspAxesError, match="not a coordinate axis"):
        free_axes_in_tool(PRESETS["mix"], *AXES[3])


def test_overrides_dict_and_file(tmp_path):
    custom = grasp_presets({"Pull Open": {"pregrasp": 0.2}, "mix": {"free": []}}, vocabulary=VOCAB)
    assert custom["pull open"].pregrasp == 0.2
    np.testing.assert_array_equal(custom["pull open"].approach, PRESETS["pull open"].approach)
    assert custom["mix"].free == ()
    assert custom["shake"] == PRESETS["shake"]
    path = tmp_path / "mine.toml"
    path.write_text('[presets."shake"]\napproach = [0.0, 0.0, -1.0]\nroll_deg = 45.0\n')
    from_file = grasp_presets(path, vocabulary=VOCAB)
    np.testing.assert_array_equal(from_file["shake"].approach, [0.0, 0.0, -1.0])
    assert from_file["shake"].roll == pytest.approx(math.pi / 4)
    assert from_file["shake"].free == ("normal",)  # kept from the built-in preset
    top = tmp_path / "top.toml"
    top.write_text('["mix"]\npregrasp = 0.0\n')
    assert grasp_presets(top, vocabulary=VOCAB)["mix"].pregrasp == 0.0


def test_override_errors(tmp_path):
    with pytest.raises(UnknownMotionError, match="pull open"):
        grasp_presets({"pul open": {"pregrasp": 0.2}}, vocabulary=VOCAB)
    with pytest.raises(GraspPresetError, match="did you mean 'pregrasp'"):
        grasp_presets({"mix": {"pregrap": 0.2}}, vocabulary=VOCAB)
    with pytest.raises(GraspPresetError, match="orientation"):
        grasp_presets({"mix": {"orientation": "wobbly"}}, vocabulary=VOCAB)
    with pytest.raises(GraspPresetError, match="pregrasp must be >= 0"):
        grasp_presets({"mix": {"pregrasp": -0.1}}, vocabulary=VOCAB)
    with pytest.raises(GraspPresetError, match="non-zero"):
        grasp_presets({"mix": {"approach": [0, 0, 0]}}, vocabulary=VOCAB)
    with pytest.raises(GraspPresetError, match="not both"):
        grasp_presets({"mix": {"roll": 0.1, "roll_deg": 3}}, vocabulary=VOCAB)
    bad = tmp_path / "bad.toml"
    bad.write_text("[presets\n")
    with pytest.raises(GraspPresetError, match=r"bad\.toml.*TOML"):
        grasp_presets(bad, vocabulary=VOCAB)


def test_robot_axes_validation():
    preset = PRESETS["pull open"]
    with pytest.raises(GraspAxesError, match="not orthogonal"):
        grasp_rotation(preset, [0, 0, 1], [0, 0.6, 0.8])
    with pytest.raises(GraspAxesError, match="unit vector"):
        grasp_rotation(preset, [0, 0, 2], [0, 1, 0])
    with pytest.raises(GraspAxesError, match=r"\(3,\)"):
        grasp_rotation(preset, [0, 1], [0, 1, 0])


def test_user_motion_presets():
    wipe = MotionSpec(
        name="wipe", action="wipe", objects=("table",), description="",
        grasp={"approach": [0.0, 0.0, -1.0], "free": ["approach"]},
    )  # fmt: skip
    poke = MotionSpec(name="poke", action="poke", objects=("box",), description="")
    presets = grasp_presets(vocabulary=VOCAB.extend([wipe, poke]))
    np.testing.assert_array_equal(presets["wipe"].approach, [0.0, 0.0, -1.0])
    assert presets["wipe"].free == ("approach",) and presets["wipe"].pregrasp == 0.10
    np.testing.assert_array_equal(presets["poke"].approach, [1.0, 0.0, 0.0])
    assert isinstance(presets["poke"], GraspPreset)
