"""Names of a package imported on first use (PEP 562), so that commands start fast.

``granucol --help`` imports every command module, and each of them names the analyses
it calls; a package whose ``__init__`` imported its submodules at once would make every
command pay for scipy, xarray or Dask. A package instead lists which submodule holds
each of its public names::

    __getattr__, __dir__ = lazy_names(__name__, {"fields": ["solve"], ...})

and ``package.solve`` (or ``from package import solve``) imports ``package.fields``
the first time it is asked for. The names stay importable exactly as before.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable, Mapping
from typing import Any


def lazy_names(
    package: str, names: Mapping[str, Iterable[str]]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``names`` maps a submodule to its names."""
    where = {name: f"{package}.{module}" for module, listed in names.items() for name in listed}

    def __getattr__(name: str) -> Any:
        if name in names:  # a submodule, as after the eager imports
            return importlib.import_module(f"{package}.{name}")
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)  # later look-ups skip this function
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(where) | set(names))

    return __getattr__, __dir__
