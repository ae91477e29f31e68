"""Start-up: what ``irmt --help`` and ``irmt plan`` import, the lazy command table, and the
pydantic-free option converter (timings are in benchmarks/startup.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import typer.main
import typer.testing
from typer._click import Context
from typer._click.exceptions import BadParameter
from typer._click.utils import make_default_short_help
from typer._coercion import build_runtime_param

import irmt.cli as cli
from irmt.cli import COMMANDS, TOPICS, app, topic_commands
from irmt.cli._fastparse import fast_coercion_installed

ROOT = Path(__file__).resolve().parents[3]

HEAVY = ("toppra", "scipy.interpolate", "matplotlib", "torch", "mujoco", "meshcat", "yourdfpy")
HEAVY += ("trimesh", "pydantic")


def _modules_after(argv: list[str], tmp_path: Path) -> tuple[int, set[str]]:
    """Exit code and ``sys.modules`` of a fresh interpreter that ran ``irmt argv``."""
    code = (
        "import json, sys\n"
        "from irmt.cli import run\n"
        f"rc = run({argv!r})\n"
        "sys.stdout.flush()\n"
        "sys.stderr.write('\\nMODULES' + json.dumps({'rc': rc, 'mods': sorted(sys.modules)}))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert "MODULES" in proc.stderr, proc.stderr[-3000:]
    out = json.loads(proc.stderr.rsplit("MODULES", 1)[1])
    return out["rc"], set(out["mods"])


def _loaded(mods: set[str], names: tuple[str, ...]) -> list[str]:
    return sorted(m for m in mods if any(m == n or m.startswith(n + ".") for n in names))


def test_help_imports_no_topic_and_nothing_heavy(tmp_path):
    rc, mods = _modules_after(["--help"], tmp_path)
    assert rc == 0
    assert _loaded(mods, HEAVY) == []
    assert _loaded(mods, ("numpy", "pinocchio", "rich")) == []
    topics = [m for m in mods if m.startswith("irmt.cli.") and m[13:] in TOPICS]
    assert topics == []


def test_plan_on_a_builtin_arm_imports_only_what_it_uses(tmp_path):
    out = tmp_path / "plan"
    argv = ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    rc, mods = _modules_after(argv, tmp_path)
    assert rc == 0
    assert (out / "plan.json").is_file()
    assert _loaded(mods, (*HEAVY[1:], "scipy")) == []  # toppra does the timing, no scipy
    assert {"toppra", "pinocchio", "irmt.cli.plan"} <= mods
    others = [m for m in mods if m.startswith("irmt.cli.") and m[13:] in set(TOPICS) - {"plan"}]
    assert others == []


def _fresh(code: str) -> dict:
    """The JSON a fresh interpreter prints after ``OUT =`` on its last line of stderr."""
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert "\nOUT" in proc.stderr, proc.stderr[-3000:]
    return json.loads(proc.stderr.rsplit("\nOUT", 1)[1])


def test_a_plan_in_a_fresh_process_loads_no_scipy():
    out = _fresh(
        "import json, sys\n"
        "from predictor.templates import template_prediction\n"
        "from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction\n"
        "from robots import load_robot\n"
        "p = plan_interaction(load_robot('panda'), template_prediction('pull open drawer'),"
        " Placement(0.6), PlanOptions())\n"
        "tr = p.trajectory\n"
        "sys.stderr.write('\\nOUT' + json.dumps({'ok': p.success, 'n': len(tr),"
        " 'T': tr.duration, 'mods': sorted(sys.modules)}))\n"
    )
    assert out["ok"] and out["n"] > 50 and 0.3 < out["T"] < 3.0
    mods = set(out["mods"])
    assert _loaded(mods, ("scipy.linalg", "scipy.interpolate", "scipy.sparse")) == []
    assert _loaded(mods, ("scipy", "matplotlib")) == []
    assert {"toppra", "toppra.algorithm", "retarget.timing.spline"} <= mods


def test_toppras_own_api_still_works_after_the_lazy_import():
    # toppra imported irmt's way (scipy and matplotlib stood in while it loads), then used as
    # its users would: the names it imported from scipy import scipy on first use.
    out = _fresh(
        "import json, sys\n"
        "import numpy as np\n"
        "import retarget.timing\n"
        "before = sorted(m for m in sys.modules if m.startswith(('scipy', 'matplotlib')))\n"
        "import toppra\n"
        "from toppra.solverwrapper import ecos_solverwrapper as ew\n"
        "rng = np.random.default_rng(4)\n"
        "s = np.cumsum(rng.uniform(0.1, 1.0, 9)); X = rng.standard_normal((9, 3))\n"
        "sp = toppra.SplineInterpolator(s, X)\n"
        "from scipy.interpolate import CubicSpline\n"
        "ref = CubicSpline(s, X)\n"
        "t = np.linspace(s[0], s[-1], 50)\n"
        "err = max(float(np.abs(sp(t, k) - ref(t, k)).max()) for k in range(3))\n"
        "simple = toppra.SimplePath(s, X)\n"
        "serr = float(np.abs(simple(s) - X).max())\n"
        "lil = ew.scipy.sparse.lil_matrix((2, 3)).shape\n"
        "real = [type(sys.modules[m]).__name__ for m in ('scipy', 'scipy.interpolate',"
        " 'scipy.sparse')]\n"
        "sys.stderr.write('\\nOUT' + json.dumps({'before': before, 'err': err, 'serr': serr,"
        " 'cspl': type(sp.cspl).__name__, 'lil': lil, 'real': real,"
        " 'repr': repr(toppra.interpolator.CubicSpline)}))\n"
    )
    assert out["before"] == []  # nothing of scipy or matplotlib until toppra's API is used
    assert out["err"] < 1e-12 and out["cspl"] == "CubicSpline"  # scipy's, through toppra
    assert out["serr"] < 1e-12  # SimplePath (scipy's BPoly) interpolates its points
    assert out["lil"] == [2, 3]  # the ECOS wrapper's scipy.sparse
    assert out["real"] == ["module", "module", "module"]  # the stand-ins are gone
    assert out["repr"] == "<lazy scipy.interpolate.CubicSpline>"


def test_the_ik_step_without_scipy_solves_as_before_and_falls_through_to_daqp():
    import warnings

    import numpy as np

    from retarget.ik.solver import _backend

    rng = np.random.default_rng(2)
    J = rng.standard_normal((6, 7))
    H = J.T @ J + 1e-3 * np.eye(7)
    g = rng.standard_normal(7) * 1e-3

    class _P:  # the fields of IkProblem the back end reads
        def __init__(self, H, g, bound):
            self.H, self.g = H, g
            self.lb, self.ub = np.full(7, -bound), np.full(7, bound)

    b = _backend("daqp", 7)
    free = -np.linalg.solve(H, g)
    x = b(_P(H, g, 10.0 * np.abs(free).max()))  # the bounds do not bind: one solve
    assert b.constrained_calls == 0
    np.testing.assert_allclose(x, free, rtol=1e-12, atol=1e-15)
    tight = 0.5 * np.abs(free).max()
    x = b(_P(H, g, tight))  # they bind: DAQP
    assert b.constrained_calls == 1
    assert np.abs(x).max() <= tight and np.abs(x).max() == pytest.approx(tight, rel=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy's "invalid value in solve1"
        x = b(_P(np.zeros((7, 7)), g, 1.0))  # singular: no free step, DAQP (an LP here)
    assert b.constrained_calls == 2
    np.testing.assert_allclose(x, -np.sign(g), atol=1e-9)  # the LP's corner: min g.x


def test_the_command_table_is_what_the_topics_register():
    registered: dict[str, str] = {}
    for topic in TOPICS:
        for name in topic_commands(topic):
            assert name not in registered, f"{name} registered by {registered.get(name)} too"
            registered[name] = topic
    assert registered == {name: topic for name, (topic, _) in COMMANDS.items()}
    for name, (topic, text) in COMMANDS.items():
        cmd = topic_commands(topic)[name]
        assert not cmd.hidden
        for limit in (20, 45, 60, 94, 10_000):
            assert make_default_short_help(text, limit).strip() == cmd.get_short_help_str(limit)


def test_the_lazy_help_list_equals_the_loaded_one():
    runner = typer.testing.CliRunner()
    lazy = runner.invoke(app, ["--help"], env={"COLUMNS": "100"})
    assert lazy.exit_code == 0
    root = typer.main.get_command(app)
    ctx = Context(root, info_name="irmt")
    full = {n: root.commands[n] for n in root.list_commands(ctx)}  # every topic loaded
    assert list(full) == list(COMMANDS)
    assert all(root.commands.loaded(n) is full[n] for n in full)
    loaded = runner.invoke(app, ["--help"], env={"COLUMNS": "100"})
    assert loaded.output == lazy.output
    for name in COMMANDS:
        assert f"\n  {name} " in lazy.output


def test_a_typo_still_gets_a_suggestion_and_exit_2(capsys):
    assert cli.run(["pln"]) == 2
    assert "Did you mean 'plan'?" in capsys.readouterr().err


SAMPLES = {
    str: ["drawer", "", "0.5", "  spaced  "],
    int: ["12", "-3", "0", "007", "1.0", "1e3", "x", " 4", "", 5],
    float: ["0.6", "-1.5e-3", ".5", "3", "1e", "nan", "inf", "-", "", "1_0", 2, 0.25],
    bool: [True, False],
    Path: ["some/rel.json", "/", "/no/such/file.json", "-", ""],
}


def _outcome(rp, value, param, ctx):
    try:
        v = rp.coerce(value, param=param, ctx=ctx)
    except BadParameter as exc:
        return ("error", exc.message)
    return ("ok", type(v).__name__, repr(v))


def _params():
    out = []
    for topic in TOPICS:
        for cmd in topic_commands(topic).values():
            stack = [cmd]
            while stack:
                c = stack.pop()
                stack.extend(getattr(c, "commands", {}).values())
                out.extend((c, p) for p in getattr(c, "params", ()))
    return out


def test_fast_option_conversion_agrees_with_typer_on_every_option():
    params = _params()
    fast = [(c, p) for c, p in params if fast_coercion_installed(p)]
    assert len(fast) == len(params) > 100  # every irmt option is a plain one
    checked = 0
    for cmd, p in fast:
        ann = p.type_descriptor.annotation
        many = getattr(ann, "__origin__", None) is list
        leaf = ann.__args__[0] if many else ann
        ctx = Context(cmd, info_name=cmd.name)
        slow = build_runtime_param(p.type_descriptor)
        values = [tuple(SAMPLES[leaf][:2]), tuple(SAMPLES[leaf])] if many else SAMPLES[leaf]
        for value in [*values, None]:
            assert _outcome(p._runtime_param, value, p, ctx) == _outcome(slow, value, p, ctx), (
                f"{cmd.name} {p.name} {value!r}"
            )
            checked += 1
    assert checked > 500


def test_plan_help_and_the_plan_options_parse_as_before(tmp_path):
    res = typer.testing.CliRunner().invoke(app, ["plan", "--help"], env={"COLUMNS": "200"})
    assert res.exit_code == 0 and "--distance" in res.output
    bad = typer.testing.CliRunner().invoke(
        app, ["plan", "--robot", "panda", "--distance", "0,6", "--out", str(tmp_path)]
    )
    assert bad.exit_code == 2
    assert "Invalid value for '--distance'" in bad.output  # Typer's own message (fallback)
    assert "valid number" in bad.output


@pytest.mark.parametrize("argv", [["robots", "inspect", "panda", "--json"], ["robots", "--json"]])
def test_sub_groups_load_and_run(argv, capsys):
    assert cli.run(argv) == 0
    text = capsys.readouterr().out
    assert "panda" in text


def _main_sees(monkeypatch, argv, ompl=False):
    """The OPENBLAS_NUM_THREADS that ``run`` sees under ``main``, main's exit code, and whether
    main froze the collector before exiting (``ompl``: OMPL imported, as after a search)."""
    import gc

    seen = {}

    def fake_run(args=None):
        seen["threads"] = os.environ.get("OPENBLAS_NUM_THREADS")
        return 3

    monkeypatch.setattr(cli, "run", fake_run)
    monkeypatch.setattr("sys.argv", ["irmt", *argv])
    if ompl:  # as after a command that ran an OMPL search
        monkeypatch.setitem(sys.modules, "ompl", sys.modules.get("ompl") or object())
    else:
        monkeypatch.delitem(sys.modules, "ompl", raising=False)
    gc.unfreeze()
    try:
        with pytest.raises(SystemExit) as info:
            cli.main()
        frozen = gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
    return seen["threads"], info.value.code, frozen


def test_main_defaults_openblas_to_one_thread_and_freezes_before_exit(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "unset")  # so the teardown restores it
    monkeypatch.delenv("OPENBLAS_NUM_THREADS")
    assert _main_sees(monkeypatch, ["--help"]) == ("1", 3, True)


def test_main_keeps_a_thread_count_the_user_set(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "4")
    assert _main_sees(monkeypatch, ["--help"]) == ("4", 3, True)


def test_main_does_not_freeze_after_an_ompl_search(monkeypatch):
    """nanobind reports OMPL's objects as leaked when the shutdown's collection is skipped."""
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "4")
    assert _main_sees(monkeypatch, ["--help"], ompl=True) == ("4", 3, False)
