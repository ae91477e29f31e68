"""``irmt view``: the page, the live viewer (a taken port), and bad input."""

from __future__ import annotations

import json
import socket
import urllib.request

import pytest
from typer.testing import CliRunner

from retarget.cli import app
from retarget.viz._synthetic import synthetic_plan
from retarget.viz.live import port_is_free, start_viewer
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
