"""The compiled (numba) loops of granucol, loaded where they are wanted.

Each compiled module has a numpy reference that the tests hold it to; :func:`compiled`
returns the module, or None for the reference where numba is not installed or the
environment says ``GRANUCOL_NUMBA=0`` (also ``false``, ``no``, ``off``). The import (numba,
and the machine code from its cache) happens at the first call that asks, not with granucol.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

#: the environment variable that switches every compiled loop off
NUMBA_VARIABLE = "GRANUCOL_NUMBA"


def compiled(module: str) -> ModuleType | None:
    """The compiled module ``module`` (a dotted name), or None for the numpy reference."""
    if os.environ.get(NUMBA_VARIABLE, "1").strip().lower() in ("0", "false", "no", "off"):
        return None
    try:
        return importlib.import_module(module)
    except ImportError:
        return None
