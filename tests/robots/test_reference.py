"""Portable robot references (robots.reference): a plan.json names its URDF portably (a built-in
name or a ``package://`` URI plus the URDF's SHA-256) and loads after being copied elsewhere;
the robot is called by the URDF's own ``<robot name>``."""

from __future__ import annotations

import json
import shutil

import pytest
from typer.testing import CliRunner
from urdf_factory import write_urdf

from irmt.cli import app
from irmt.viz import PlanRobotError
from irmt.viz.planio import load_plan_robot, read_plan
from robots import load_robot
from robots.reference import (
    UrdfReferenceError,
    resolve_urdf,
    urdf_reference,
    urdf_sha256,
)

runner = CliRunner()


def _plan(tmp_path, robot, out="plan"):
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            str(robot),
            "--command",
            "pull open drawer",
            "--distance",
            "0.5",
            "--out",
            str(tmp_path / out),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    return json.loads((tmp_path / out / "plan.json").read_text())


def test_builtin_plan_is_portable(tmp_path):
    data = _plan(tmp_path, "panda")
    assert data["urdf_ref"] == "builtin:panda"
    assert data["urdf_sha256"] == urdf_sha256(data["urdf"]) and len(data["urdf_sha256"]) == 64
    # as if written in another venv on another machine: its absolute paths do not exist here
    data["urdf"] = "/elsewhere/venv/site-packages/panda_description/urdf/panda.urdf"
    data["package_dirs"] = ["/elsewhere/venv/share"]
    moved = tmp_path / "another" / "folder" / "plan.json"
    moved.parent.mkdir(parents=True)
    moved.write_text(json.dumps(data))
    vr = load_plan_robot(read_plan(moved))
    assert vr.robot.name == "panda" and vr.robot.dof == 7
    res = runner.invoke(app, ["view", str(moved), "--html", str(tmp_path / "v.html")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "v.html").stat().st_size > 100_000


def _package(root, name="my_arm_description"):
    pkg = root / name
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "package.xml").write_text(f"<package><name>{name}</name></package>")
    return write_urdf(pkg / "urdf" / "model.urdf", name="lbr_test")


def test_package_urdf_plan_moves_with_its_package(tmp_path):
    urdf = _package(tmp_path / "ws" / "src")
    data = _plan(tmp_path, urdf)
    assert data["robot"] == "lbr_test"  # the URDF's <robot name>, not the file name "model"
    assert data["urdf_ref"] == "package://my_arm_description/urdf/model.urdf"
    # copy the package and the plan to another place, then remove the original
    new_ws = tmp_path / "other_machine"
    shutil.copytree(tmp_path / "ws", new_ws / "ws")
    shutil.copy(tmp_path / "plan" / "plan.json", new_ws / "plan.json")
    shutil.rmtree(tmp_path / "ws")
    with pytest.raises(PlanRobotError, match="(?s)package://my_arm_description.*--package-dir"):
        load_plan_robot(read_plan(new_ws / "plan.json"))
    data["package_dirs"] = [str(new_ws / "ws" / "src")]  # what --package-dir gives
    vr = load_plan_robot(read_plan(data))
    assert vr.robot.name == "lbr_test"
    assert vr.robot.urdf_path == str(
        (new_ws / "ws" / "src" / "my_arm_description" / "urdf" / "model.urdf").resolve()
    )
    # next to its package, the plan file finds it alone
    beside = new_ws / "ws" / "src" / "plan.json"
    shutil.copy(new_ws / "plan.json", beside)
    assert load_plan_robot(read_plan(beside)).robot.name == "lbr_test"


def test_a_different_urdf_is_refused(tmp_path):
    urdf = _package(tmp_path / "src")
    ref = urdf_reference(urdf)
    text = urdf.read_text().replace('velocity="', 'velocity="1')  # someone edited the file
    urdf.write_text(text)
    with pytest.raises(UrdfReferenceError, match="sha256 .* differs|differs from the one planned"):
        resolve_urdf(ref.uri, ref.sha256, near=[tmp_path / "src"])
    path, name = resolve_urdf(ref.uri, None, near=[tmp_path / "src"])  # no hash: no check
    assert path == urdf.resolve() and name is None


def test_old_plans_without_a_reference_still_load(tmp_path):
    data = _plan(tmp_path, "ur5")
    for key in ("urdf_ref", "urdf_sha256"):
        data.pop(key)
    assert load_plan_robot(read_plan(data)).robot.name == "ur5"


def test_unknown_builtin_says_which_exist():
    with pytest.raises(UrdfReferenceError, match="built-in arm 'nope'.*panda"):
        resolve_urdf("builtin:nope")


def test_robot_name_comes_from_the_urdf(tmp_path):
    urdf = write_urdf(tmp_path / "model.urdf", name="lbr_iiwa")
    assert load_robot(urdf, geometry="none").name == "lbr_iiwa"
