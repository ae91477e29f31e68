"""Issue 13, start-up time: what ``irmt --help`` and ``irmt plan`` import, the lazy command
table, and the pydantic-free option converter (timings are in benchmarks/startup.py)."""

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

import retarget.cli as cli
from retarget.cli import COMMANDS, TOPICS, app, topic_commands
from retarget.cli._fastparse import fast_coercion_installed

ROOT = Path(__file__).resolve().parents[1]

HEAVY = ("toppra", "scipy.interpolate", "matplotlib", "torch", "mujoco", "meshcat", "yourdfpy")
HEAVY += ("trimesh", "pydantic")


def _modules_after(argv: list[str], tmp_path: Path) -> tuple[int, set[str]]:
    """Exit code and ``sys.modules`` of a fresh interpreter that ran ``irmt argv``."""
    code = (
        "import json, sys\n"
        "from retarget.cli import run\n"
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
    topics = [m for m in mods if m.startswith("retarget.cli.") and m[13:] in TOPICS]
    assert topics == []


def test_plan_on_a_builtin_arm_imports_only_what_it_uses(tmp_path):
    out = tmp_path / "plan"
    argv = ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    rc, mods = _modules_after(argv, tmp_path)
    assert rc == 0
    assert (out / "plan.json").is_file()
    assert _loaded(mods, HEAVY[2:]) == []  # toppra and scipy.interpolate do the timing
    assert {"toppra", "pinocchio", "retarget.cli.plan"} <= mods
    others = [m for m in mods if m.startswith("retarget.cli.") and m[13:] in set(TOPICS) - {"plan"}]
    assert others == []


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


def _main_sees(monkeypatch, argv):
    """The OPENBLAS_NUM_THREADS that ``run`` sees under ``main``, main's exit code, and whether
    main froze the collector before exiting."""
    import gc

    seen = {}

    def fake_run(args=None):
        seen["threads"] = os.environ.get("OPENBLAS_NUM_THREADS")
        return 3

    monkeypatch.setattr(cli, "run", fake_run)
    monkeypatch.setattr("sys.argv", ["irmt", *argv])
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
