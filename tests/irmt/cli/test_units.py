"""Issue 13, misleading output: one bearing unit everywhere, the resolved command printed,
named reach counts, failed plans that cannot pass for successful ones."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from irmt.cli import app
from irmt.cli._units import AngleInputError, parse_angle, parse_angles
from irmt.reach import read_results

runner = CliRunner()


@pytest.mark.parametrize(
    "text,rad",
    [
        ("30", math.radians(30)),
        ("30deg", math.radians(30)),
        ("30°", math.radians(30)),
        ("0.5rad", 0.5),
        (" -45 DEG ", math.radians(-45)),
    ],
)
def test_one_angle_reads_degrees_unless_told(text, rad):
    assert parse_angle(text) == pytest.approx(rad, abs=1e-12)


def test_angle_lists_read_degrees_unless_told():
    assert parse_angles("-30:30:15") == pytest.approx(np.radians([-30, -15, 0, 15, 30]))
    assert parse_angles("0,0.5rad") == pytest.approx([0.0, 0.5])
    assert parse_angles("30") == pytest.approx([math.radians(30)])
    with pytest.raises(AngleInputError, match="--bearings '30grad'.*degrees"):
        parse_angles("30grad")
    with pytest.raises(AngleInputError, match="--bearing 'north'"):
        parse_angle("north")


def test_plan_and_reach_place_a_30_degree_object_at_the_same_start(tmp_path):
    """The same object at 30° through plan (--bearing 30) and reach (--bearings 30): the same
    start point, at 30° from the base x axis (not 30 rad = 278.9°)."""
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--distance",
            "0.5",
            "--bearing",
            "30",
            "--out",
            str(tmp_path / "p"),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    start_plan = np.asarray(json.loads((tmp_path / "p" / "plan.json").read_text())["start_point"])
    res = runner.invoke(
        app,
        [
            "reach",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--distances",
            "0.5",
            "--bearings",
            "30",
            "--points",
            "32",
            "--backend",
            "serial",
            "--no-maps",
            "--out",
            str(tmp_path / "r"),
        ],
    )
    assert res.exit_code in (0, 1), res.output
    (row,) = read_results(tmp_path / "r" / "results.csv")
    start_reach = np.array([row["start_x"], row["start_y"], row["start_z"]])
    np.testing.assert_allclose(start_reach, start_plan, atol=1e-9)
    angle = math.degrees(math.atan2(start_plan[1], start_plan[0]))
    assert angle == pytest.approx(30.0, abs=1e-6)
    # the suffixes mean the same object
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--distance",
            "0.5",
            "--bearing",
            f"{math.radians(30)}rad",
            "--out",
            str(tmp_path / "q"),
        ],
    )
    start_rad = np.asarray(json.loads((tmp_path / "q" / "plan.json").read_text())["start_point"])
    np.testing.assert_allclose(start_rad, start_plan, atol=1e-9)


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


def test_bad_bearing_is_bad_input(tmp_path):
    res = runner.invoke(
        app,
        [
            "plan",
            "--robot",
            "panda",
            "--command",
            "take plate",
            "--bearing",
            "north",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 2 and "--bearing 'north'" in res.output
    assert not (tmp_path / "plan.json").exists()


def test_plan_on_a_builtin_arm_imports_only_what_it_needs(tmp_path):
    """Start-up (benchmarks/startup.py times it): a built-in arm's URDF is read without
    yourdfpy / trimesh, toppra comes without matplotlib, the IK without qpsolvers."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from irmt.cli import run\n"
        f"rc = run(['plan', '--robot', 'panda', '--command', 'pull open drawer', '--out', {str(tmp_path)!r}])\n"
        "heavy = ('yourdfpy', 'trimesh', 'matplotlib', 'qpsolvers', 'torch', 'meshcat')\n"
        "print(rc, sorted(m for m in heavy if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "0 []", out.stdout[-500:]


def test_toppra_without_pyplot_still_plots_on_demand():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from retarget.timing.toppra import ensure_toppra\n"
        "ensure_toppra()\n"
        "before = 'matplotlib' in sys.modules\n"
        "import matplotlib\n"
        "matplotlib.use('Agg')\n"
        "import matplotlib.pyplot as plt\n"
        "import toppra.algorithm.algorithm as a\n"
        "print(before, a.plt.figure is plt.figure, type(sys.modules['matplotlib']).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True", "module"], out.stdout


def test_described_arms_read_without_yourdfpy_the_same():
    """The XML-only joint tree of a built-in arm says what yourdfpy's does."""
    from robots import builtin_arms
    from robots.urdf import default_package_dirs, read_urdf

    def summary(info):
        r = info.urdf.robot
        joints = [
            (
                j.name,
                j.type,
                j.parent,
                j.child,
                None if j.limit is None else (j.limit.lower, j.limit.upper, j.limit.velocity),
                None if j.mimic is None else j.mimic.joint,
            )
            for j in r.joints
        ]
        links = [(lk.name, None if lk.inertial is None else lk.inertial.mass) for lk in r.links]
        return r.name, joints, links, info.warnings

    arms = builtin_arms()
    assert len(arms) >= 4
    for arm in arms.values():
        dirs = default_package_dirs(arm.urdf)
        assert summary(read_urdf(arm.urdf, dirs, described=True)) == summary(
            read_urdf(arm.urdf, dirs)
        ), arm.name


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
