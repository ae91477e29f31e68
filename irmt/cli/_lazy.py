"""A command declared in one module and run by another, imported only when it runs.

A topic module (``irmt.cli.plan``) declares its commands: the signatures (options, help texts)
Typer builds ``--help`` and the parser from, and nothing else, so ``irmt plan --help`` stays
fast. Each body lives in ``irmt.cli.actions.<topic>``, which imports what it needs at its top;
:func:`runs` makes the declared signature call that body with the parsed options.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["runs"]

F = TypeVar("F", bound=Callable[..., Any])


def runs(target: str) -> Callable[[F], F]:
    """Decorate a command's declared signature so that it runs ``target``
    (``"module:function"``), imported on the command's first call, with the same keyword
    arguments; the signature, annotations and docstring (Typer's help) stay the declared ones."""
    module, _, name = target.partition(":")

    def declare(signature: F) -> F:
        @functools.wraps(signature)
        def command(**options: Any) -> Any:
            return getattr(importlib.import_module(module), name)(**options)

        return command  # type: ignore[return-value]

    return declare
