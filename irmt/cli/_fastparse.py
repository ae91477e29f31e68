"""Option values converted without pydantic: a start-up saving of about 0.1 s a command.

Typer 0.29 converts every option value through a pydantic ``TypeAdapter``, built on first use:
importing pydantic and building the adapters of one command costs about 0.1 s, a sixth of the
``irmt plan`` start-up budget. irmt's options are plain ``str``, ``int``, ``float``, ``bool``,
``Path`` and lists of them; :func:`install_fast_coercion` gives such options a converter that
handles the plain spellings (``"0.6"``, ``"12"``, a path) directly and hands anything else
(``"1e"``, ``"yes"``, a value below ``min``) to Typer's own converter, so results and error
messages stay Typer's. Options of other kinds keep Typer's converter.

The hook uses Typer's private ``_TyperParameter._runtime_param`` slot and
``typer._coercion.RuntimeParam``: if a Typer release renames them, the hook installs nothing
and every option goes through Typer as before (slower, not wrong).
``tests/irmt/cli/test_startup.py`` checks that both converters agree on every option of every
command.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, get_args, get_origin

__all__ = ["fast_coercion_installed", "fast_param", "install_fast_coercion"]

_INT = re.compile(r"-?[0-9]+")
_FLOAT = re.compile(r"-?(?:[0-9]+(?:\.[0-9]+)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")
_SIMPLE = (str, int, float, bool, Path)
_NO = object()  # "not a plain spelling: ask Typer"

try:  # Typer's private coercion contract (typer >= 0.25); absent: nothing is installed
    from typer._coercion import RuntimeParam as _RuntimeParam
    from typer._coercion import build_runtime_param as _build_runtime_param
    from typer._param_types import coerce_cli_path as _coerce_cli_path
except ImportError:  # pragma: no cover - another Typer
    _RuntimeParam = None  # type: ignore[assignment,misc]


def _leaf(value: Any, annotation: type, info: Any, param: Any, ctx: Any) -> Any:
    """``value`` converted to ``annotation`` when it is a plain spelling of one, else ``_NO``."""
    kind = type(value)
    if annotation is str:
        return value if kind is str else _NO
    if annotation is bool:
        return value if kind is bool else _NO
    if annotation is Path:
        if kind is str and value:
            value = Path(value)
        elif kind is not Path and not isinstance(value, Path):
            return _NO
        return _coerce_cli_path(value, info, path_type=Path, param=param, ctx=ctx)
    if annotation is int:
        if kind is int:
            number: Any = value
        elif kind is str and _INT.fullmatch(value):
            number = int(value)
        else:
            return _NO
    elif annotation is float:
        if kind is float:
            number = value
        elif kind is int:
            number = float(value)
        elif kind is str and _FLOAT.fullmatch(value):
            number = float(value)
        else:
            return _NO
    else:
        return _NO
    if (info.min is not None and number < info.min) or (info.max is not None and number > info.max):
        return _NO  # Typer's message names the bound
    return number


if _RuntimeParam is not None:

    @dataclass(frozen=True)
    class _FastRuntimeParam(_RuntimeParam):  # type: ignore[misc,valid-type]
        """Plain values converted here; everything else by Typer's converter, built then."""

        descriptor: Any = None

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            info = self.parameter_info
            ann = self.annotation
            if get_origin(ann) is list:
                item = get_args(ann)[0]
                if isinstance(value, (list, tuple)):
                    out = [_leaf(v, item, info, param, ctx) for v in value]
                    if not any(v is _NO for v in out):
                        return out
            else:
                out = _leaf(value, ann, info, param, ctx)
                if out is not _NO:
                    return out
            slow = _build_runtime_param(self.descriptor)
            return slow._coerce_value(value, param=param, ctx=ctx)


def _eligible(param: Any) -> bool:
    desc = getattr(param, "type_descriptor", None)
    if desc is None or getattr(param, "_runtime_param", _NO) is not None:
        return False
    info = desc.parameter_info
    if desc.file_annotation is not None or info.parser is not None or info.clamp:
        return False
    ann = desc.annotation
    if get_origin(ann) is list:
        args = get_args(ann)
        ann = args[0] if len(args) == 1 else None
    if ann not in _SIMPLE:
        return False
    if ann is Path:
        return info.path_type in (None, Path)
    return True


def _walk(commands: Iterable[Any]) -> Iterable[Any]:
    for cmd in commands:
        yield cmd
        yield from _walk(getattr(cmd, "commands", {}).values())


def fast_param(param: Any) -> bool:
    """Give one Typer option or argument the pydantic-free converter if its type is plain;
    returns whether it got it."""
    if _RuntimeParam is None or param is None or not _eligible(param):
        return False
    desc = param.type_descriptor
    param._runtime_param = _FastRuntimeParam(
        parameter_info=desc.parameter_info, annotation=desc.annotation, descriptor=desc
    )
    return True


def _with_fast_help(cmd: Any) -> None:
    """Make the ``--help`` option click builds on first use (a bool option) a fast one too."""
    build = getattr(cmd, "get_help_option", None)
    if build is None or getattr(build, "_irmt_fast", False):
        return

    def get_help_option(ctx: Any) -> Any:
        opt = build(ctx)
        fast_param(opt)
        return opt

    get_help_option._irmt_fast = True  # type: ignore[attr-defined]
    cmd.get_help_option = get_help_option


def install_fast_coercion(commands: Iterable[Any]) -> int:
    """Give the plain options of ``commands`` (click commands or groups, walked recursively,
    their ``--help`` included) the pydantic-free converter; returns how many options got it
    (0 on an unknown Typer)."""
    if _RuntimeParam is None:
        return 0
    n = 0
    for cmd in _walk(commands):
        _with_fast_help(cmd)
        n += sum(fast_param(param) for param in getattr(cmd, "params", ()))
    return n


def fast_coercion_installed(param: Any) -> bool:
    """Whether ``param`` (a Typer option or argument) converts through this module."""
    return _RuntimeParam is not None and isinstance(
        getattr(param, "_runtime_param", None), _FastRuntimeParam
    )
