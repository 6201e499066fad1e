"""The compiled (numba) loops of granucol, loaded where they are wanted.

:func:`compiled` returns what the environment allows: nothing (None) where numba is not
installed or the environment says ``GRANUCOL_NUMBA=0`` (also ``false``, ``no``, ``off``).
Two kinds of module:

- a module of numba functions of its own (:mod:`granucol.fem._kernel_assembly`), kept beside
  a numpy reference: :func:`compiled` returns the module;
- point functions written once in plain Python and marked with :func:`jit` (the return
  algorithms of :mod:`granucol.constitutive`): importing them imports no numba, and they run
  as they are where numba is off; :func:`compiled` returns their numba-compiled twins (a
  namespace of the marked functions the module holds, each compiled from the same code, its
  calls going to the twins of the functions it calls).

The import (numba, and the machine code from its cache) happens at the first call that asks,
not with granucol.
"""

from __future__ import annotations

import importlib
import os
import sys
import types
from collections.abc import Callable
from typing import Any

#: the environment variable that switches every compiled loop off
NUMBA_VARIABLE = "GRANUCOL_NUMBA"

#: the attribute :func:`jit` sets: numba's options beyond :data:`JIT_OPTIONS`
_MARK = "__granucol_jit__"
#: the options of every twin: machine code cached on disk (``__pycache__`` beside the source,
#: or numba's user cache directory), no GIL, and numpy's error model (a division by zero
#: gives inf or nan as plain numpy scalars do, and no ZeroDivisionError check per division)
JIT_OPTIONS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}

#: what :func:`compiled` found (it is asked at every material update and Newton matrix: 25 us
#: a call without this), with the imported module it was made from; a failed import is not kept
_FOUND: dict[str, tuple[types.ModuleType, Any]] = {}
#: the twin of each marked function, and the globals of the twins of each source module
_TWINS: dict[Callable[..., Any], Any] = {}
_GLOBALS: dict[int, dict[str, Any]] = {}


def jit(func: Callable[..., Any] | None = None, *, fastmath: bool = False):
    """Mark a point function for numba; returns the function itself (plain Python).

    ``fastmath=True``: fused multiply-adds in the twin (``fastmath={"contract"}``), the same
    values to round-off; for arithmetic only, not where a decision rests on an exact
    cancellation.
    """

    def mark(f: Callable[..., Any]) -> Callable[..., Any]:
        setattr(f, _MARK, {"fastmath": {"contract"}} if fastmath else {})
        return f

    return mark if func is None else mark(func)


def numba_enabled() -> bool:
    """False where the environment switches the compiled loops off (``GRANUCOL_NUMBA=0``)."""
    return os.environ.get(NUMBA_VARIABLE, "1").strip().lower() not in ("0", "false", "no", "off")


def compiled(module: str) -> Any:
    """The compiled form of ``module`` (a dotted name): the module itself for a numba module
    of its own, the namespace of its twins for marked point functions; None for the plain
    path (numba missing, or switched off)."""
    if not numba_enabled():
        return None
    found = _FOUND.get(module)
    # still the imported module (a test may take it out of sys.modules: import again)
    if found is not None and sys.modules.get(module) is found[0]:
        return found[1]
    try:
        source = importlib.import_module(module)
        marked = {name: f for name, f in vars(source).items() if hasattr(f, _MARK)}
        if marked:
            import numba  # noqa: F401  (the twins need it; without it the plain path runs)
        result = types.SimpleNamespace(**{n: _twin(f) for n, f in marked.items()}) \
            if marked else source
    except ImportError:
        return None
    _FOUND[module] = (source, result)
    return result


def _twin(func: Callable[..., Any]) -> Any:
    """The numba dispatcher compiled from ``func``'s code, in a copy of its globals where every
    marked function is its twin (made once; numba compiles at the first call)."""
    import numba

    if func in _TWINS:
        return _TWINS[func]
    source_globals = func.__globals__
    twin_globals = _GLOBALS.get(id(source_globals))
    fill = twin_globals is None
    if twin_globals is None:
        twin_globals = _GLOBALS[id(source_globals)] = dict(source_globals)
    clone = types.FunctionType(func.__code__, twin_globals, func.__name__, func.__defaults__,
                               func.__closure__)  # fmt: skip
    clone.__qualname__ = func.__qualname__
    clone.__doc__ = func.__doc__
    _TWINS[func] = numba.njit(**JIT_OPTIONS, **getattr(func, _MARK))(clone)
    if fill:
        for name, value in source_globals.items():
            if hasattr(value, _MARK):
                twin_globals[name] = _twin(value)
    return _TWINS[func]
