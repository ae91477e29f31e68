"""``irmt view``: the page, the live viewer (a taken port), and bad input."""

from __future__ import annotations

import json
import socket
import urllib.request

import pytest
from typer.testing import CliRunner

from irmt.cli import app
from irmt.viz.live import port_is_free, start_viewer
from irmt.viz.synthetic import synthetic_plan
from robots import load_robot

runner = CliRunner()


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("plans") / "plan.json"
    path.write_text(json.dumps(synthetic_plan(load_robot("xarm7", geometry="none"))))
    return path


def _text(res) -> str:
    return " ".join((res.output + (getattr(res, "stderr", "") or "")).split())


def test_view_html_writes_one_page(tmp_path, plan_file, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    out = tmp_path / "page.html"
    res = runner.invoke(app, ["view", str(plan_file), "--html", str(out)])
    assert res.exit_code == 0, _text(res)
    size = out.stat().st_size
    assert f"({size / 1e6:.2f} MB)" in _text(res)
    assert 0.8e6 < size < 2.0e6  # xarm7: STL meshes, decimated
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]


def test_view_rejects_a_file_that_does_not_parse(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "irmt.plan/1",')
    res = runner.invoke(app, ["view", str(bad), "--html", str(tmp_path / "x.html")])
    assert res.exit_code == 2
    assert "bad.json: not valid JSON" in _text(res)
    assert not (tmp_path / "x.html").exists()


def test_view_names_the_robot_that_cannot_be_loaded(tmp_path, plan_file):
    plan = json.loads(plan_file.read_text())
    plan.update(robot="ghost_arm", urdf=str(tmp_path / "ghost_arm.urdf"))
    path = tmp_path / "ghost.json"
    path.write_text(json.dumps(plan))
    res = runner.invoke(app, ["view", str(path), "--html", str(tmp_path / "x.html")])
    assert res.exit_code == 2
    text = _text(res)
    assert "the plan's robot 'ghost_arm'" in text and "URDF not found" in text


@pytest.mark.slow
def test_live_viewer_takes_a_free_port_when_asked_one_is_taken(plan_file):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        assert not port_is_free(taken)
        with start_viewer(port=taken) as viewer:
            assert viewer.port != taken and viewer.requested_port == taken
            assert viewer.web_url == f"http://127.0.0.1:{viewer.port}/static/"
            with urllib.request.urlopen(viewer.web_url, timeout=10) as page:
                assert page.status == 200 and b"MeshCat" in page.read()
        assert viewer.process.poll() is not None  # stopped on exit
        res = runner.invoke(
            app, ["view", str(plan_file), "--port", str(taken), "--serve-seconds", "0"]
        )
    assert res.exit_code == 0, _text(res)
    text = _text(res)
    assert f"port {taken} is taken" in text and "Meshcat viewer: http://127.0.0.1:" in text


def _png_header_only(path, width, height):
    """A PNG whose header claims width × height pixels (one row of data): cheap to write."""
    import struct
    import zlib

    def chunk(kind, data):
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    body = chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(width + 1)))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + body + chunk(b"IEND", b""))


@pytest.mark.slow
def test_view_image_that_cannot_be_shown_is_named(tmp_path, plan_file):
    # an empty or one-channel .npy and a PNG over PIL's pixel limit: named, not internal
    # errors (exit 3: "cannot write empty image", "Cannot handle this data type")
    import numpy as np

    np.save(tmp_path / "empty.npy", np.zeros((0, 0, 3), np.uint8))
    np.save(tmp_path / "one.npy", np.zeros((4, 4, 1), np.uint8))
    _png_header_only(tmp_path / "bomb.png", 30000, 30000)
    out = tmp_path / "x.html"
    for name, needle in (
        ("empty.npy", "at least 1x1 pixel, got uint8 (0, 0, 3)"),
        ("one.npy", "(H, W, 4) uint8 image of at least 1x1 pixel, got uint8 (4, 4, 1)"),
        ("bomb.png", "900000000 pixels"),
    ):
        img = tmp_path / name
        res = runner.invoke(app, ["view", str(plan_file), "--html", str(out), "--image", str(img)])
        assert res.exit_code == 2, _text(res)
        assert f"--image {img}" in _text(res) and needle in _text(res)
        assert not out.exists()


def test_view_non_finite_numbers_are_refused(tmp_path, plan_file):
    # --mesh-resolution nan/inf must not write a page (every triangle kept); --serve-seconds
    # nan must not start the live viewer (time.sleep(nan) would then fail)
    out = tmp_path / "x.html"
    for args, needle in (
        (["--mesh-resolution", "nan"], "--mesh-resolution nan: must be a finite number >= 0"),
        (["--mesh-resolution", "inf"], "--mesh-resolution inf: must be a finite number >= 0"),
        (["--serve-seconds", "nan"], "--serve-seconds nan: must be a number of seconds >= 0"),
    ):
        res = runner.invoke(app, ["view", str(plan_file), "--html", str(out), *args])
        assert res.exit_code == 2 and needle in _text(res), _text(res)
        assert not out.exists()
