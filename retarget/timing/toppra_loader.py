"""toppra, imported without the modules it loads at import but irmt never uses.

Importing this module imports toppra (about 0.01 to 0.05 s) with :data:`_DEFERRED` stood in
while it loads, quiets toppra's per-solve logging and caches its solver list. ``toppra`` here
is the real package; every other module of irmt takes toppra from here, so that its first
import is always this one.
"""

from __future__ import annotations

import importlib
import logging
import sys
import types
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["toppra"]

#: Modules toppra imports at load but irmt never uses: ``matplotlib.pyplot`` (its ``plot_*``
#: helpers, 0.3 s), ``scipy.interpolate`` (its own spline classes; irmt's path is
#: :class:`retarget.timing.spline.CubicSplinePath`) and ``scipy.sparse`` (the ECOS wrapper), with
#: their parents: about 0.55 s of the CLI's start-up in all. Value: whether ``from m import
#: name`` gets a lazy stand-in for ``name`` (True) or the name must exist at import (False).
_DEFERRED = {
    "matplotlib": False,
    "matplotlib.pyplot": False,
    "scipy": False,
    "scipy.interpolate": True,
    "scipy.sparse": False,
}


class _LazyName:
    """Stands for ``module.attr`` (a class or function toppra imported by name): the real
    object is imported and used on the first call or attribute access."""

    __slots__ = ("_attr", "_module", "_obj")

    def __init__(self, module: str, attr: str):
        self._module = module
        self._attr = attr
        self._obj = None

    def _resolve(self):
        if self._obj is None:
            self._obj = getattr(importlib.import_module(self._module), self._attr)
        return self._obj

    def __call__(self, *args, **kwargs):
        return self._resolve()(*args, **kwargs)

    def __getattr__(self, name: str):
        return getattr(self._resolve(), name)

    def __repr__(self) -> str:
        return f"<lazy {self._module}.{self._attr}>"


class _OnFirstUse(types.ModuleType):
    """A stand-in for a module of :data:`_DEFERRED` while toppra loads; afterwards its
    attributes come from the real module (imported on first use)."""

    lazy_names = False

    def __getattr__(self, attr: str):
        if attr.startswith("__"):
            raise AttributeError(attr)
        if sys.modules.get(self.__name__) is self:  # toppra is loading
            if self.lazy_names:
                return _LazyName(self.__name__, attr)
            raise AttributeError(attr)
        return getattr(importlib.import_module(self.__name__), attr)


@contextmanager
def _deferred_modules() -> Iterator[None]:
    """Within the block, the modules of :data:`_DEFERRED` that nobody imported yet are
    stand-ins in ``sys.modules`` (none if toppra is loaded already).

    ``import m`` binds the stand-in, whose attributes later come from the real module, and
    ``from m import name`` binds a :class:`_LazyName`. The stand-ins leave ``sys.modules``
    right after, so everyone else gets the real modules, and toppra's own API
    (``toppra.SplineInterpolator``, the ``plot_*`` helpers, the ECOS wrapper) still works: it
    imports what it needs when called.
    """
    stand_ins = {}
    if "toppra" not in sys.modules:
        for name, lazy in _DEFERRED.items():
            if name in sys.modules:
                continue  # loaded already (a real parent with a stood-in child works too)
            mod = _OnFirstUse(name)
            mod.lazy_names = lazy
            stand_ins[name] = mod
        for name in list(stand_ins):
            parent, _, child = name.rpartition(".")
            if parent in stand_ins:
                setattr(stand_ins[parent], child, stand_ins[name])  # ``import a.b as c``
    sys.modules.update(stand_ins)
    try:
        yield
    finally:
        for m, mod in stand_ins.items():
            if sys.modules.get(m) is mod:
                del sys.modules[m]


# toppra must load inside the block, after the stand-ins above are defined.
with _deferred_modules():
    import toppra
    import toppra.algorithm
    import toppra.constraint


def _cache_available_solvers(toppra) -> None:
    """Make toppra's ``solverwrapper.available_solvers`` answer from a cache: every
    ``TOPPRA(...)`` calls it (two ``importlib.util.find_spec`` look-ups, about 0.2 ms, 7
    times a phased plan) although irmt names its solver wrapper ("seidel") and never uses
    the answer. The answer is the same tuple as toppra's own, computed once."""
    sw = toppra.solverwrapper
    original = sw.available_solvers
    if getattr(original, "_irmt_cached", False):
        return
    answer = original(output_msg=False)

    def available_solvers(output_msg=True):
        return original(output_msg=True) if output_msg else answer  # it prints: as it was

    available_solvers._irmt_cached = True
    sw.available_solvers = available_solvers


# toppra logs every solve at INFO; keep our users' logs readable.
logging.getLogger("toppra").setLevel(logging.WARNING)
_cache_available_solvers(toppra)
