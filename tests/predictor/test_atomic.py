"""predictor.atomic: files written whole or not at all."""

from __future__ import annotations

import ast
import os
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

from predictor.atomic import atomic_write, atomic_write_bytes, atomic_write_text, file_mode


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_text_appears_whole_and_parent_is_created(tmp_path):
    target = tmp_path / "a" / "b" / "plan.json"
    text = "first line\nzweite Zeile ü\r\n" * 1000
    out = atomic_write_text(target, text)
    assert out == target
    assert target.read_bytes() == text.encode("utf-8")  # as given, no newline translation
    assert sorted(p.name for p in target.parent.iterdir()) == ["plan.json"]


def test_text_encoding_and_bytes(tmp_path):
    atomic_write_text(tmp_path / "l1.txt", "é", encoding="latin-1")
    assert (tmp_path / "l1.txt").read_bytes() == b"\xe9"
    atomic_write_bytes(tmp_path / "b.bin", bytes(range(256)))
    assert (tmp_path / "b.bin").read_bytes() == bytes(range(256))


def test_replaces_an_existing_file(tmp_path):
    target = tmp_path / "x.txt"
    target.write_text("old")
    atomic_write_text(target, "new")
    assert target.read_text() == "new"
    assert os.listdir(tmp_path) == ["x.txt"]


@pytest.mark.parametrize("error", [RuntimeError("half way"), KeyboardInterrupt()])
def test_writer_raising_half_way_leaves_old_file_and_no_temp(tmp_path, error):
    target = tmp_path / "x.npy"
    np.save(target, np.arange(3))
    before = target.read_bytes()
    seen = []

    def write(tmp):
        seen.append(tmp)
        with open(tmp, "wb") as f:
            f.write(b"half of it")
        raise error

    with pytest.raises(type(error)):
        atomic_write(target, write)
    assert target.read_bytes() == before
    assert os.listdir(tmp_path) == ["x.npy"]
    assert len(seen) == 1 and seen[0].parent == tmp_path and not seen[0].exists()


def test_failed_first_write_leaves_nothing(tmp_path):
    def write(tmp):
        raise ValueError("no")

    with pytest.raises(ValueError, match="no"):
        atomic_write(tmp_path / "new.json", write)
    assert os.listdir(tmp_path) == []


def test_temp_file_keeps_the_suffix(tmp_path):
    seen = []

    def write(tmp):
        seen.append(tmp.name)
        np.save(tmp, np.arange(4.0))  # np.save appends .npy unless the name ends with it

    atomic_write(tmp_path / "x.npy", write)
    assert os.listdir(tmp_path) == ["x.npy"]
    np.testing.assert_array_equal(np.load(tmp_path / "x.npy"), np.arange(4.0))
    assert seen[0].endswith(".npy") and seen[0].startswith(".")


def test_matplotlib_picks_png_from_the_temp_name(tmp_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    FigureCanvasAgg(fig)
    atomic_write(tmp_path / "p.png", fig.savefig)
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert os.listdir(tmp_path) == ["p.png"]


def test_mode_is_what_open_would_give(tmp_path):
    assert file_mode() == 0o666 & ~_umask()
    out = atomic_write_text(tmp_path / "m.txt", "x")
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~_umask()
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert stat.S_IMODE(out.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode)


def test_mode_follows_the_umask_and_an_explicit_mode(tmp_path):
    old = os.umask(0o027)
    try:
        assert file_mode() == 0o640
        out = atomic_write_bytes(tmp_path / "u.bin", b"x")
        assert stat.S_IMODE(out.stat().st_mode) == 0o640
    finally:
        os.umask(old)
    out = atomic_write(tmp_path / "e.bin", lambda tmp: tmp.write_bytes(b"x"), mode=0o600)
    assert stat.S_IMODE(out.stat().st_mode) == 0o600


def test_module_imports_only_the_standard_library():
    import predictor.atomic

    tree = ast.parse(Path(predictor.atomic.__file__).read_text(encoding="utf-8"))
    names = {
        a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
    }
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert names <= set(sys.stdlib_module_names) | {"__future__"}, names
