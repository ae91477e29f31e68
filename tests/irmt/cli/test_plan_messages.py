"""What ``irmt plan`` and ``irmt robots`` print: the resolved command, the hint for missing
meshes (naming the CLI flags and ``--geometry none``), one reach definition and the
out-of-reach verdict."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from irmt.cli import app

runner = CliRunner()


def test_plan_prints_the_resolved_command(tmp_path):
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "open the fridge",
            "--distance",
            "0.5",
            "--out",
            str(tmp_path),
        ],
        env={"COLUMNS": "200"},
    )
    assert res.exit_code in (0, 1), res.output
    assert "read as revolute open fridge" in " ".join(res.output.split())


def test_missing_meshes_hint_names_the_cli_flags_and_geometry_none_plans(tmp_path):
    from urdf_factory import write_urdf

    urdf = write_urdf(tmp_path / "arm.urdf", name="meshless")
    text = urdf.read_text().replace(
        '<collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>',
        '<collision><geometry><mesh filename="package://gone/link.stl"/></geometry></collision>',
        1,
    )
    urdf.write_text(text)
    args = [
        "plan",
        "--robot",
        str(urdf),
        "--command",
        "pull open drawer",
        "--distance",
        "0.3",
        "--height",
        "0.3",
        "--points",
        "4",
    ]
    res = runner.invoke(app, [*args, "--out", str(tmp_path / "a")], env={"COLUMNS": "200"})
    flat = " ".join(res.output.split())
    assert res.exit_code == 2 and "--package-dir DIR" in flat and "--geometry none" in flat
    res = runner.invoke(app, [*args, "--geometry", "none", "--out", str(tmp_path / "b")])
    assert res.exit_code in (0, 1), res.output
    assert json.loads((tmp_path / "b" / "plan.json").read_text())["robot"] == "meshless"


def test_one_reach_definition_in_robots_and_the_out_of_reach_verdict(tmp_path):
    res = runner.invoke(app, ["robots", "--json"])
    bound = {r["name"]: r for r in json.loads(res.output)}["panda"]["reach_bound"]
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "pull open drawer",
            "--distance",
            "1.3",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 1
    failure = json.loads((tmp_path / "plan.json").read_text())["failure"]
    assert failure["reason"] == "out_of_reach"
    assert (
        f"reach bound ({bound:.3f} m from the first joint, every link straight" in failure["detail"]
    )
