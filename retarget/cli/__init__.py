"""The ``irmt`` command line: one Typer app, one module per topic.

Each topic module exposes ``register(app: typer.Typer) -> None``; heavy imports (torch, meshcat,
matplotlib) happen inside the commands, so ``irmt --help`` stays fast.

Exit codes, the same for every command (:data:`EXIT_CODES`), set here once for all of them:

- 0: done;
- 1: it ran but the goal was not met (a plan not reached, a task failed); the outputs say why;
- 2: bad input: an irmt error (``RobotError``, ``PlanningError``, ``PredictionError``), a file
  that cannot be read or written (``OSError``), a JSON or text-encoding error, a usage error.
  The message names the input and the fix; no traceback;
- 3: an internal error (a bug): a short message asking for a bug report, the traceback written
  to a log file whose path is printed (``$IRMT_LOG_DIR``, default the system temp folder);
- 130: interrupted (Ctrl-C).
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import tempfile
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import typer
from typer._click import exceptions as _click_exceptions
from typer.core import TyperGroup

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_CODES",
    "EXIT_INTERNAL",
    "EXIT_NOT_MET",
    "EXIT_OK",
    "app",
    "main",
    "run",
]

EXIT_OK = 0
EXIT_NOT_MET = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130
EXIT_CODES = {
    EXIT_OK: "done",
    EXIT_NOT_MET: "ran, goal not met (plan not reached, task failed)",
    EXIT_BAD_INPUT: "bad input (the irmt error message, no traceback)",
    EXIT_INTERNAL: "internal error (traceback in a log file; please report it)",
    EXIT_INTERRUPTED: "interrupted",
}

TOPICS = ("robots", "plan", "view", "reach", "learn", "extract", "simulate", "export", "data")

_PASS_THROUGH = (typer.Exit, typer.Abort, _click_exceptions.ClickException)


def _irmt_errors() -> tuple[type[BaseException], ...]:
    from predictor.errors import PredictionError
    from retarget.errors import PlanningError
    from robots.errors import RobotError

    return (PlanningError, PredictionError, RobotError)


def _os_message(exc: OSError) -> str:
    names = [n for n in (exc.filename, exc.filename2) if n]
    what = exc.strerror or str(exc)
    where = " → ".join(str(n) for n in names)
    if where:
        return f"{where}: {what}; check the path (an existing folder you can write, a regular file)"
    return f"{what}; check the input and output paths"


def crash_log_dir() -> Path:
    """Where tracebacks of internal errors go: ``$IRMT_LOG_DIR`` or the system temp folder."""
    return Path(os.environ.get("IRMT_LOG_DIR") or tempfile.gettempdir())


def _write_crash_log(exc: BaseException, argv: Sequence[str]) -> Path | None:
    text = (
        f"irmt internal error, {time.strftime('%Y-%m-%d %H:%M:%S %Z')}\n"
        f"command: irmt {' '.join(argv)}\npython: {sys.version.split()[0]}\n\n"
        + "".join(traceback.format_exception(exc))
    )
    try:
        folder = crash_log_dir()
        folder.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix="irmt-crash-", suffix=".log", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return Path(name)
    except OSError:
        return None


def handle_error(exc: BaseException, argv: Sequence[str] = ()) -> int:
    """Print ``exc`` the irmt way and return its exit code (2 bad input, 3 internal)."""
    from ._common import print_error

    if isinstance(exc, _irmt_errors()):
        print_error(str(exc))
        return EXIT_BAD_INPUT
    if isinstance(exc, OSError):
        print_error(_os_message(exc))
        return EXIT_BAD_INPUT
    if isinstance(exc, (json.JSONDecodeError, UnicodeError)):
        print_error(f"{type(exc).__name__}: {exc}; check the input file's format and encoding")
        return EXIT_BAD_INPUT
    log = _write_crash_log(exc, argv)
    where = f"the traceback is in {log}" if log else "the traceback could not be written"
    print_error(
        f"internal error ({type(exc).__name__}: {exc}); this is a bug in irmt, not in your input."
        f" Please report it with the command you ran; {where}",
        title="internal error",
    )
    return EXIT_INTERNAL


class IrmtGroup(TyperGroup):
    """The app's click group: maps every exception of a command to irmt's exit codes."""

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except _PASS_THROUGH:
            raise
        except KeyboardInterrupt:
            from ._common import err_console

            err_console.print("interrupted", highlight=False, markup=False)
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except Exception as exc:  # the one place every error is mapped
            raise typer.Exit(handle_error(exc, sys.argv[1:])) from None


app = typer.Typer(
    name="irmt",
    help="Execute learned human interactions (IRMT-Net) on any URDF arm.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # Plain click help: units such as [m] and [deg] print as written (rich markup would eat
    # them) and paragraphs are re-wrapped; tests/test_newcomer_help.py checks every option.
    rich_markup_mode=None,
    cls=IrmtGroup,
)

for _topic in TOPICS:
    try:
        _module = importlib.import_module(f"retarget.cli.{_topic}")
    except ModuleNotFoundError as _exc:  # a topic not written yet
        if _exc.name != f"retarget.cli.{_topic}":
            raise
        continue
    _module.register(app)


def run(argv: Sequence[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default ``sys.argv[1:]``) and return its exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        rv = app(args=args, prog_name="irmt", standalone_mode=False)
    except _click_exceptions.ClickException as exc:  # usage errors: click's own message
        exc.show()
        return EXIT_BAD_INPUT if exc.exit_code in (1, 2) else int(exc.exit_code)
    except typer.Abort:
        return EXIT_INTERRUPTED
    except typer.Exit as exc:
        return int(exc.exit_code)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except Exception as exc:  # outside a command (argument parsing)
        return handle_error(exc, args)
    return int(rv) if isinstance(rv, int) and not isinstance(rv, bool) else EXIT_OK


def main() -> None:
    """Entry point of the ``irmt`` console script (exits with :func:`run`'s code)."""
    sys.exit(run())
