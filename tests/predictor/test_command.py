"""Command parsing onto Table I, the vocabulary, and user motions."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from predictor.command import Command
from predictor.errors import (
    AmbiguousCommandError,
    MotionFileError,
    UnknownWordError,
    VocabularyError,
)
from predictor.templates import motion_template
from predictor.vocabulary import (
    ACTIONS,
    MOTIONS,
    OBJECTS,
    TABLE_I,
    MotionSpec,
    default_vocabulary,
    load_user_motions,
    save_user_motion,
    table_i_vocabulary,
    user_motion_folder,
)

VOCAB = table_i_vocabulary()


def test_table_i_as_data():
    assert len(TABLE_I) == 26
    assert MOTIONS == (
        "pull open", "revolute open", "lift open", "rotate open", "push close",
        "revolute close", "press close", "rotate close", "take", "put", "throw", "turn-off",
        "turn-on", "turn", "cut", "wash", "dry", "mix", "adjust", "empty", "pour", "shake",
        "peel", "scoop", "move", "remove",
    )  # fmt: skip
    assert len(ACTIONS) == 20 and len(OBJECTS) == 20
    assert sum(spec.demonstrations for spec in TABLE_I) == 67
    assert VOCAB.motion("revolute open").objects == ("cupboard", "fridge", "microwave")
    assert VOCAB.motion("mix").description == "stir clockwise several times"
    assert [s.name for s in VOCAB.motions_for_action("close")] == [
        "push close", "revolute close", "press close", "rotate close",
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("text", "action", "obj", "motion"),
    [
        ("pull open drawer", "open", "drawer", "pull open"),
        ("revolute open cupboard", "open", "cupboard", "revolute open"),
        ("open the fridge", "open", "fridge", "revolute open"),
        ("Open the drawer.", "open", "drawer", "pull open"),
        ("open the jar", "open", "jar", "rotate open"),
        ("turn-on tap", "turn-on", "tap", "turn-on"),
        ("turn on tap", "turn-on", "tap", "turn-on"),
        ("turn the tap on", "turn-on", "tap", "turn-on"),
        ("turn off the hob", "turn-off", "hob", "turn-off"),
        ("turn the kettle", "turn", "kettle", "turn"),
        ("mix bowl", "mix", "bowl", "mix"),
        ("stir the bowl", "mix", "bowl", "mix"),
        ("shake bottle", "shake", "bottle", "shake"),
        ("take cup", "take", "cup", "take"),
        ("push close drawer", "close", "drawer", "push close"),
        ("revolute close cupboard", "close", "cupboard", "revolute close"),
        ("close the microwave", "close", "microwave", "revolute close"),
        ("please close drawers", "close", "drawer", "push close"),
    ],
)
def test_parse_phrasings(text, action, obj, motion):
    command = Command.parse(text, VOCAB)
    assert command == Command(action=action, object=obj, motion=motion)


def test_take_cup_is_accepted_with_a_warning(caplog):
    with caplog.at_level(logging.WARNING, logger="predictor.command"):
        command = Command.parse("take cup", VOCAB)
    assert str(command) == "take cup"
    assert any("'cup' is not listed" in r.getMessage() for r in caplog.records)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="predictor.command"):
        Command.parse("take plate", VOCAB)
    assert not caplog.records


def test_every_table_i_pair_round_trips_through_text():
    count = 0
    for spec in TABLE_I:
        for obj in spec.objects:
            command = Command(action=spec.action, object=obj, motion=spec.name)
            assert str(command) == f"{spec.name} {obj}"
            assert Command.parse(str(command), VOCAB) == command
            count += 1
    assert count == 67


@pytest.mark.parametrize(
    ("text", "word", "expected"),
    [
        ("pul open drawer", "pul", "pull open"),
        ("close drawr", "drawr", "drawer"),
        ("shak bottle", "shak", "shake"),
        ("revolut open cupboard", "revolut", "revolute open"),
        ("turn-of tap", "turn-of", "turn-off"),
    ],
)
def test_unknown_word_lists_closest(text, word, expected):
    with pytest.raises(UnknownWordError) as info:
        Command.parse(text, VOCAB)
    assert info.value.word == word
    assert info.value.suggestions[0] == expected
    assert expected in str(info.value) and word in str(info.value)


def test_unknown_word_without_close_words():
    with pytest.raises(UnknownWordError) as info:
        Command.parse("xyzzy drawer", VOCAB)
    assert "xyzzy" in str(info.value)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("open the pan", "say the motion"),
        ("open", "names no object"),
        ("mix bowl cup", "several objects"),
        ("pull open mix drawer", "several motions"),
        ("close pull open drawer", "contradicts"),
        ("drawer", "no action or motion"),
        ("", "empty"),
    ],
)
def test_ambiguous_commands(text, fragment):
    with pytest.raises(AmbiguousCommandError, match=fragment):
        Command.parse(text, VOCAB)


def test_command_json_round_trip():
    command = Command.parse("turn on tap", VOCAB)
    data = json.loads(json.dumps(command.to_json()))
    assert data == {"action": "turn-on", "object": "tap", "motion": "turn-on"}
    assert Command.from_json(data) == command


def _wipe() -> MotionSpec:
    s = np.linspace(0.0, 1.0, 31)
    traj = np.stack([np.zeros(31), 0.1 * np.sin(2 * np.pi * s), np.zeros(31)], axis=1)
    return MotionSpec(
        name="wipe",
        action="wipe",
        objects=("table",),
        description="swipe left and right",
        trajectory=traj,
        source="test",
        grasp={"approach": [0.0, 0.0, -1.0], "free": ["approach"]},
    )


def test_user_motions_extend_the_vocabulary(tmp_path, monkeypatch):
    monkeypatch.setenv("IRMT_HOME", str(tmp_path))
    assert user_motion_folder() == tmp_path / "motions"
    assert load_user_motions() == ()
    path = save_user_motion(_wipe())
    assert path == tmp_path / "motions" / "wipe.json"
    (loaded,) = load_user_motions()
    assert loaded.name == "wipe" and loaded.is_user
    np.testing.assert_array_equal(loaded.trajectory, _wipe().trajectory)
    vocab = default_vocabulary()
    assert len(vocab) == 27 and "wipe" in vocab
    assert Command.parse("wipe the table") == Command("wipe", "table", "wipe")
    with pytest.raises(UnknownWordError):
        Command.parse("wipe the table", VOCAB)
    template = motion_template("wipe", scale=0.5)
    assert template.points[8, 1] == pytest.approx(0.05 * np.sin(2 * np.pi * 8 / 30), abs=1e-15)


def test_broken_user_motion_file(tmp_path, caplog):
    folder = tmp_path / "motions"
    folder.mkdir()
    (folder / "bad.json").write_text("{not json")
    with pytest.raises(MotionFileError, match="bad.json"):
        load_user_motions(folder)
    with caplog.at_level(logging.WARNING):
        assert load_user_motions(folder, strict=False) == ()
    (folder / "bad.json").write_text(json.dumps({"schema": "irmt.motion/9", "name": "x"}))
    with pytest.raises(MotionFileError, match=r"irmt\.motion/9"):
        load_user_motions(folder)


def test_user_motion_cannot_shadow_table_i():
    spec = MotionSpec(name="mix", action="mix", objects=("pot",), description="")
    with pytest.raises(VocabularyError, match="defined twice"):
        VOCAB.extend([spec])
    with pytest.raises(VocabularyError, match="Table I"):
        save_user_motion(spec)
    with pytest.raises(VocabularyError, match="subtract the first point"):
        MotionSpec(
            name="bad", action="bad", objects=("x",), description="",
            trajectory=np.full((31, 3), 0.01),
        )  # fmt: skip
