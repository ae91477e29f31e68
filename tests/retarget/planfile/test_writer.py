"""retarget.planfile.writer: a member of an output set that is a folder (a rosbag2 folder)
replaces only an earlier folder of its kind, whole, and is put back when the swap fails."""

from __future__ import annotations

import os

import pytest

from retarget.planfile.writer import OutputPathError, OutputSet, check_output_tree


def _bag(folder, text: str):
    folder.mkdir(parents=True)
    (folder / "metadata.yaml").write_text(text)
    (folder / "data.mcap").write_text(text)
    return folder


def test_check_output_tree_accepts_nothing_or_an_earlier_folder(tmp_path):
    assert check_output_tree(tmp_path / "bag", marker="metadata.yaml") == tmp_path / "bag"
    _bag(tmp_path / "bag", "old")
    assert check_output_tree(tmp_path / "bag", marker="metadata.yaml") == tmp_path / "bag"


@pytest.mark.parametrize(
    "kind, needle",
    [
        ("no marker", "has no metadata.yaml"),
        ("a subfolder", "holds 'sub', not a regular file"),
        ("a symlink inside", "holds 'link', not a regular file"),
        ("a symlink", "is a symbolic link"),
        ("a file", "is a file"),
    ],
)
def test_check_output_tree_refuses_what_irmt_did_not_write(tmp_path, kind, needle):
    target = tmp_path / "bag"
    if kind == "no marker":
        target.mkdir()
        (target / "notes.txt").write_text("mine")
    elif kind == "a subfolder":
        (_bag(target, "old") / "sub").mkdir()
    elif kind == "a symlink inside":
        os.symlink(tmp_path, _bag(target, "old") / "link")
    elif kind == "a symlink":
        os.symlink(_bag(tmp_path / "elsewhere", "old"), target)
    else:
        target.write_text("mine")
    with pytest.raises(OutputPathError, match="remove it or choose another path") as err:
        check_output_tree(target, marker="metadata.yaml")
    assert needle in str(err.value)
    assert str(target) in str(err.value)


def test_folder_member_is_swapped_in_whole(tmp_path):
    out = tmp_path / "out"
    _bag(out / "bag", "old")
    (out / "bag" / "old_only.db3").write_text("old")
    with OutputSet(out, folders={"bag": "metadata.yaml"}) as s:
        _bag(s.path("bag"), "new")
        s.commit()
    assert sorted(p.name for p in out.iterdir()) == ["bag"]
    assert sorted(p.name for p in (out / "bag").iterdir()) == ["data.mcap", "metadata.yaml"]
    assert (out / "bag" / "metadata.yaml").read_text() == "new"


def test_folder_member_is_put_back_when_the_swap_fails(tmp_path, monkeypatch):
    from retarget.planfile import writer

    out = tmp_path / "out"
    _bag(out / "bag", "old")
    (out / "a.txt").write_text("old")
    real = os.replace
    failed = []

    def flaky(src, dst):  # the new bag's move fails once, after a.txt is in place
        if dst == out / "bag" and src.name == "bag" and not failed:
            failed.append(src)
            raise OSError(28, "No space left on device", str(dst))
        return real(src, dst)

    with OutputSet(out, ["a.txt"], folders={"bag": "metadata.yaml"}) as s:
        _bag(s.path("bag"), "new")
        s.write_text("a.txt", "new")
        monkeypatch.setattr(writer.os, "replace", flaky)
        with pytest.raises(OSError, match="No space"):
            s.commit()
        assert failed
    monkeypatch.undo()
    assert (out / "bag" / "metadata.yaml").read_text() == "old"
    assert (out / "a.txt").read_text() == "old"
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "bag"]


def test_a_folder_written_for_a_file_member_is_refused(tmp_path):
    with OutputSet(tmp_path / "out", ["x"]) as s, pytest.raises(OutputPathError, match="folder"):
        s.path("x").mkdir()
        s.commit()
