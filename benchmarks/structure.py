"""The house's structure in numbers: file and function sizes, imports inside functions, import
cycles and private names imported across modules, counted from the source alone (AST).

    python benchmarks/structure.py [--list]

Library packages: robots, predictor, retarget, irmt. An import inside a function counts as
*deferred* when it brings a heavy optional dependency (torch, torchvision, mujoco, ray, meshcat,
matplotlib, ompl), itself or through the module-level imports of the project module it imports; ``--list`` prints every other one with its place. Cycles are strongly
connected components of the module import graph (imports at any depth, ``from pkg import name``
resolved to the submodule when ``name`` is one); a package's ``__init__`` re-exporting its own
submodules is not an edge back from them.
"""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("robots", "predictor", "retarget", "irmt")
HEAVY = {"torch", "torchvision", "mujoco", "ray", "meshcat", "matplotlib", "ompl"}
BIG_FILE, BIG_FUNCTION = 700, 80


def modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def resolve(mod: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".")
    if path.name != "__init__.py":
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(mod: str, path: Path, tree: ast.AST, mods: dict) -> list[tuple[str, str, ast.AST]]:
    """(target module, imported name or '', node) for every import in the file."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, "", node) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = resolve(mod, path, node)
            for a in node.names:
                sub = f"{target}.{a.name}"
                out.append((sub, "", node) if sub in mods else (target, a.name, node))
    return out


def top_level_imports(mod: str, path: Path, tree: ast.AST, mods: dict) -> set[str]:
    """The modules ``mod`` imports when it is imported (not those inside its functions)."""
    inner = {id(n) for n in inside_functions(tree)}
    out = set()
    for target, _, node in imports(mod, path, tree, mods):
        if id(node) not in inner:
            out.add(target)
    return out


def heavy_closure(mods: dict, trees: dict) -> dict[str, set[str]]:
    """Per project module, the heavy packages importing it brings in (transitively, through
    module-level imports only)."""
    direct = {m: top_level_imports(m, mods[m], trees[m], mods) for m in mods}
    memo: dict[str, set[str]] = {}

    def heavy(m: str, seen: frozenset) -> set[str]:
        if m in memo:
            return memo[m]
        found = set()
        for t in direct.get(m, ()):
            head = t.split(".")[0]
            if head in HEAVY:
                found.add(head)
            elif t in mods and t not in seen:
                found |= heavy(t, seen | {t})
        memo[m] = found
        return found

    return {m: heavy(m, frozenset({m})) for m in mods}


def inside_functions(tree: ast.AST) -> list[ast.AST]:
    found = []

    def visit(node, in_fn):
        for child in ast.iter_child_nodes(node):
            fn = in_fn or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
            if in_fn and isinstance(child, ast.Import | ast.ImportFrom):
                found.append(child)
            visit(child, fn)

    visit(tree, False)
    return found


def sccs(graph: dict[str, set[str]]) -> list[list[str]]:
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10000)

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in list(graph):
        if v not in index:
            strong(v)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--list", action="store_true", help="name every finding")
    args = ap.parse_args()
    mods = modules()
    lines = files = 0
    big_files, big_functions, deferred, other_inner, private = [], [], 0, [], []
    graph: dict[str, set[str]] = defaultdict(set)
    trees = {m: ast.parse(p.read_text()) for m, p in mods.items()}
    brings = heavy_closure(mods, trees)
    for mod, path in mods.items():
        text = path.read_text()
        tree = trees[mod]
        n = len(text.splitlines())
        lines, files = lines + n, files + 1
        rel = path.relative_to(ROOT)
        if n > BIG_FILE:
            big_files.append((n, str(rel)))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                size = node.end_lineno - node.lineno + 1
                if size > BIG_FUNCTION:
                    big_functions.append((size, f"{rel}:{node.lineno} {node.name}"))
        for node in inside_functions(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            target = resolve(mod, path, node) if isinstance(node, ast.ImportFrom) else ""
            heads = {t.split(".")[0] for t in [*names, target] if t}
            for t in [*names, target]:
                heads |= brings.get(t, set())
            if heads & HEAVY:
                deferred += 1
            else:
                what = ", ".join(names) or target
                other_inner.append(f"{rel}:{node.lineno} {what}")
        for target, name, node in imports(mod, path, tree, mods):
            if target in mods and target != mod:
                # an __init__ re-exporting its own submodule is not an edge back
                if not (path.name == "__init__.py" and target.startswith(mod + ".")):
                    graph[mod].add(target)
                if name.startswith("_") and not name.startswith("__"):
                    private.append(f"{rel}:{node.lineno} {target}.{name}")
    cycles = sccs(graph)
    ruff = subprocess.run(
        [
            sys.executable,
            "-m",
            "ruff",
            "check",
            "--select",
            "C901",
            "--output-format",
            "concise",
            "--exit-zero",
            *[p for p in PACKAGES if (ROOT / p).exists()],
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    c901 = sum(1 for ln in ruff.stdout.splitlines() if "C901" in ln)
    rows = [
        ("library lines / files", f"{lines / 1000:.1f}k / {files}"),
        (f"files over {BIG_FILE} lines", len(big_files)),
        (f"functions over {BIG_FUNCTION} lines", len(big_functions)),
        ("C901 complexity hits", c901),
        ("imports inside functions (heavy, deferred)", deferred),
        ("imports inside functions (other)", len(other_inner)),
        ("import cycles", len(cycles)),
        ("private names imported across modules", len(private)),
    ]
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    if args.list:
        for title, items in (
            ("files over the bound", [f"{n} {p}" for n, p in sorted(big_files, reverse=True)]),
            (
                "functions over the bound",
                [f"{n} {p}" for n, p in sorted(big_functions, reverse=True)],
            ),
            ("other imports inside functions", other_inner),
            ("import cycles", [" -> ".join(c) for c in cycles]),
            ("private cross-module imports", private),
        ):
            print(f"\n## {title} ({len(items)})")
            for item in items:
                print(f"  {item}")


if __name__ == "__main__":
    main()
