"""The compiled (numba) loops of granucol, loaded where they are wanted.

Each compiled module has a numpy reference that the tests hold it to; :func:`compiled`
returns the module, or None for the reference where numba is not installed or the
environment says ``GRANUCOL_NUMBA=0`` (also ``false``, ``no``, ``off``). The import (numba,
and the machine code from its cache) happens at the first call that asks, not with granucol.
"""

from __future__ import annotations

import importlib
import os
import sys
from types import ModuleType

#: the environment variable that switches every compiled loop off
NUMBA_VARIABLE = "GRANUCOL_NUMBA"


#: the compiled modules :func:`compiled` imported (it is asked at every material update and
#: Newton matrix: 25 us a call without this); a failed import is not kept
_FOUND: dict[str, ModuleType] = {}


def compiled(module: str) -> ModuleType | None:
    """The compiled module ``module`` (a dotted name), or None for the numpy reference."""
    if os.environ.get(NUMBA_VARIABLE, "1").strip().lower() in ("0", "false", "no", "off"):
        return None
    found = _FOUND.get(module)
    # still the imported module (a test may take it out of sys.modules: import again)
    if found is not None and sys.modules.get(module) is found:
        return found
    try:
        found = importlib.import_module(module)
    except ImportError:
        return None
    _FOUND[module] = found
    return found
