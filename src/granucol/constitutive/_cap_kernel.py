"""Compiled (numba) point loops of the Drucker-Prager and cap updates: the entry point.

:func:`.plasticity.kernel_module` loads this module; the loops are in :mod:`._kernel_dp`
(the shared predictor, tangent and cone return, and :func:`update_dp`) and
:mod:`._kernel_cap` (:func:`update_cap`). The numpy functions (:mod:`.returns`,
:mod:`.cap_integration`) are the reference: each compiled function is the one-point
transcription of the one named in its docstring, with the same formulas in the same order,
so that both paths agree to round-off (the cap's local Newton iterates differently to the
same root: see :mod:`._kernel_cap`); tests/test_constitutive_kernel.py and
tests/test_constitutive_kernel_fem_states.py hold them to 1e-10. A change of the return
algorithm goes into both. Every point reports what happened to it in a
status bit field (``STATUS_*`` of :mod:`.base`; the model turns it into the signed status of
its ``Update``).

This module and the loops import numba; :mod:`.plasticity` imports them only when an update
runs, so that importing granucol does not. ``cache=True`` keeps the machine code on disk
(``__pycache__`` beside the files, or numba's user cache directory).
"""

from __future__ import annotations

# imported here, not only through the loop modules: without numba this import fails even
# where those are loaded already, and the models fall back to the numpy reference
import numba  # noqa: F401

from granucol.constitutive._kernel_cap import cap_update, update_cap
from granucol.constitutive._kernel_dp import (
    CORNER_TOL,
    CORNER_ULPS,
    MODE_CONSISTENT,
    MODE_NONE,
    MODE_PREDICTION,
    MODES,
    NEWTON_MAXIT,
    NEWTON_TOL,
    STAGNATION_TOL,
    YIELD_TOL,
    dp_update,
    update_dp,
)

__all__ = [
    "CORNER_TOL",
    "CORNER_ULPS",
    "MODES",
    "MODE_CONSISTENT",
    "MODE_NONE",
    "MODE_PREDICTION",
    "NEWTON_MAXIT",
    "NEWTON_TOL",
    "STAGNATION_TOL",
    "YIELD_TOL",
    "cap_update",
    "dp_update",
    "update_cap",
    "update_dp",
]
