"""Start-up time of the ``irmt`` command line, measured from outside the process.

Each case is a whole process (``python -m irmt.cli ...`` through the venv's interpreter,
the same work the ``irmt`` console script does), timed with a wall clock from ``fork`` to
exit, ``--repeat`` times, interleaved across cases. The table prints the median and the best;
the targets are ``irmt --help`` <= 0.2 s and ``irmt plan`` on a built-in arm <= 0.6 s
(median of 10). ``--imports`` adds ``python -X importtime`` for the plan case: the ten
slowest packages (the self times of each top-level package's modules, summed), so a regression
names its cause, and which of the packages plan should not need (scipy, matplotlib, ...) it
imported.

    python benchmarks/startup.py                 # 10 repeats of each case
    python benchmarks/startup.py --repeat 3 --imports
    git archive HEAD~3 | tar -x -C /tmp/before   # an older tree (read-only git), then:
    python benchmarks/startup.py --compare /tmp/before   # both trees, runs interleaved

The machine may be shared: with ``--compare`` both trees run under the same load, and the
CPU column (user + system time of the process) moves much less with the load than wall time.

Bytecode: an installed irmt runs from ``.pyc`` files. Where ``PYTHONDONTWRITEBYTECODE`` is set
(as in some sandboxes), every run would compile irmt's ~60 modules from source (about 0.1 s), so
by default the processes keep their bytecode in a temporary ``-X pycache_prefix`` folder (the
tree stays clean) and the first, warming run fills it; ``--no-pyc`` keeps the inherited setting.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_PY_FLAGS: list[str] = []  # -X pycache_prefix=... (set by main)
_ENV: dict[str, str] = dict(os.environ)


def _cases(out: Path) -> dict[str, list[str]]:
    plan = ["plan", "--robot", "panda", "--command", "pull open drawer", "--out", str(out)]
    return {
        "irmt --help": ["--help"],
        "irmt plan --help": ["plan", "--help"],
        "irmt plan (panda, drawer)": plan,
        "irmt robots inspect panda": ["robots", "inspect", "panda", "--json"],
    }


TARGETS = {"irmt --help": 0.2, "irmt plan (panda, drawer)": 0.6}


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _entry(tree: Path) -> str:
    """The CLI's module in ``tree`` (trees laid out before the applications left ``retarget/``
    keep it there)."""
    return "irmt.cli" if (tree / "irmt" / "cli").is_dir() else "retarget.cli"


def _run(args: list[str], tree: Path = ROOT) -> tuple[float, float]:
    """(wall, CPU) seconds of one whole process running ``tree``'s irmt (its folder is the
    working directory, first on ``sys.path`` for ``python -m``)."""
    c0 = _cpu()
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, *_PY_FLAGS, "-m", _entry(tree), *args],
        cwd=tree,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**_ENV, "COLUMNS": "100"},
    )
    dt = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{args}: exit {proc.returncode}\n{proc.stderr.decode()[-2000:]}")
    return dt, _cpu() - c0


#: Packages ``irmt plan`` on a built-in arm should not import: listed if it does.
WATCHED = ("scipy", "matplotlib", "yourdfpy", "trimesh", "torch", "mujoco", "pydantic")


def _importtime(args: list[str], top: int = 10) -> tuple[list[tuple[float, str]], set[str]]:
    proc = subprocess.run(
        [sys.executable, *_PY_FLAGS, "-X", "importtime", "-m", "irmt.cli", *args],
        cwd=ROOT,
        env=_ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    own: dict[str, int] = {}  # self time [us] of every module, summed by top-level package
    for line in proc.stderr.splitlines():
        parts = line.split("|")
        if not line.startswith("import time:") or len(parts) != 3:
            continue
        try:
            self_us = int(parts[0].split(":", 1)[1])
        except ValueError:  # the header line
            continue
        package = parts[2].strip().split(".", 1)[0]
        own[package] = own.get(package, 0) + self_us
    rows = sorted(((us / 1e6, name) for name, us in own.items()), reverse=True)
    return rows[:top], set(own)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10, help="runs of each case [-]")
    ap.add_argument("--imports", action="store_true", help="also list the slowest imports")
    ap.add_argument("--compare", type=Path, help="another irmt tree to time alongside [path]")
    ap.add_argument(
        "--no-pyc", action="store_true", help="no bytecode cache of our own (see the docstring)"
    )
    args = ap.parse_args()
    trees = {"this tree": ROOT}
    if args.compare is not None:
        trees = {f"{args.compare}": args.compare.resolve(), "this tree": ROOT}
    with tempfile.TemporaryDirectory() as tmp:
        if args.no_pyc:
            pyc = (
                "inherited (PYTHONDONTWRITEBYTECODE="
                + os.environ.get("PYTHONDONTWRITEBYTECODE", "unset")
                + ")"
            )
        else:
            _PY_FLAGS[:] = ["-X", f"pycache_prefix={tmp}/pyc"]
            _ENV.pop("PYTHONDONTWRITEBYTECODE", None)
            pyc = "cached (-X pycache_prefix, a temporary folder)"
        cases = _cases(Path(tmp) / "plan")
        for tree in trees.values():
            for argv in cases.values():
                _run(argv, tree)  # warm the file cache (and the bytecode) once
        times: dict[tuple[str, str], list[tuple[float, float]]] = {
            (t, k): [] for t in trees for k in cases
        }
        load0 = os.getloadavg()[0]
        for _ in range(args.repeat):
            for name, argv in cases.items():
                for label, tree in trees.items():
                    times[(label, name)].append(_run(argv, tree))
        load = os.getloadavg()[0]
        print(
            f"python {sys.version.split()[0]}, {args.repeat} runs each, load average"
            f" {load0:.1f} -> {load:.1f} (wall times grow with it; CPU times less); bytecode {pyc}"
        )
        head = ("median [s]", "best [s]", "CPU med [s]", "target [s]")
        print(f"{'case':30s} " + " ".join(f"{h:>11s}" for h in head))
        for label in trees:
            if len(trees) > 1:
                print(f"-- {label}")
            for name in cases:
                ts = times[(label, name)]
                wall = [w for w, _ in ts]
                cpu = [c for _, c in ts]
                target = TARGETS.get(name)
                mark = "" if target is None else f"{target:11.2f}"
                print(
                    f"{name:30s} {statistics.median(wall):11.3f} {min(wall):11.3f}"
                    f" {statistics.median(cpu):11.3f} {mark}"
                )
        if args.imports:
            print("\nslowest packages to import for irmt plan (each one's own modules [s]):")
            rows, packages = _importtime(cases["irmt plan (panda, drawer)"])
            for dt, name in rows:
                print(f"  {dt:7.3f}  {name}")
            loaded = [p for p in WATCHED if p in packages]
            print(f"imported of {', '.join(WATCHED)}: {', '.join(loaded) or 'none'}")


if __name__ == "__main__":
    main()
