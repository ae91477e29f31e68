"""The ``irmt`` command line: one Typer app, one module per topic.

Each topic module exposes ``register(app: typer.Typer) -> None``; heavy imports (torch, meshcat,
matplotlib) happen inside the commands, so ``irmt --help`` stays fast.
"""

from __future__ import annotations

import importlib

import typer

__all__ = ["app", "main"]

TOPICS = ("robots", "plan", "view", "reach", "learn", "extract")

app = typer.Typer(
    name="irmt",
    help="Execute learned human interactions (IRMT-Net) on any URDF arm.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

for _topic in TOPICS:
    try:
        _module = importlib.import_module(f"retarget.cli.{_topic}")
    except ModuleNotFoundError as _exc:  # a topic not written yet
        if _exc.name != f"retarget.cli.{_topic}":
            raise
        continue
    _module.register(app)


def main() -> None:
    """Entry point of the ``irmt`` console script."""
    app()
