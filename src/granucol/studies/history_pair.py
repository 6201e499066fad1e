"""One cell of the held-column map: the FE history and the slice model of the same case.

:func:`history_pair` is the study method ``history-map`` (:data:`granucol.studies.METHODS`):
the finite-element history and push (:func:`granucol.mobilization.fem_mobilization` with the
case's ``[history]``) and the 1-D slice model with the locked-in lateral stress
(:func:`granucol.mobilization.history.slices.slice_history`, its virgin curve at the wall and,
beside it, in the oedometer), side by side. A column that is not held is an answer
(``held_* = 0``, ``sigma_load_* = 0``); an FE run that does not converge leaves the FE
outputs NaN (``fem_converged = 0``) and keeps the slice model's.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["HISTORY_MAP_OUTPUTS", "history_pair"]

#: the outputs of :func:`history_pair` and their units ("1": dimensionless, flags 0/1)
HISTORY_MAP_OUTPUTS: dict[str, str] = {
    "sigma_load": "MPa",  # the FE's (as the study method ``fem``), NaN where it failed
    "force": "N",
    "held_fem": "1",
    "slides_fem": "1",
    "sigma_load_fem": "MPa",
    "force_fem": "N",
    "locked_in_wall_normal_force_fem": "N",
    "fem_converged": "1",
    "held_slices": "1",
    "slides_slices": "1",
    "sigma_load_slices": "MPa",
    "force_slices": "N",
    "locked_in_wall_normal_force_slices": "N",
    "K_L": "1",
    "K_e": "1",
    "locked_in_ratio": "1",
    "held_slices_oedometer": "1",
    "sigma_load_slices_oedometer": "MPa",
    "K_L_oedometer": "1",
    "fem_over_slices": "1",
    "held_agree": "1",
}


def _fem(case) -> dict[str, float]:
    from granucol.errors import ConvergenceError
    from granucol.mobilization import fem_mobilization

    nan = math.nan
    try:
        r = fem_mobilization(case)
    except ConvergenceError:
        return {
            "held_fem": nan,
            "slides_fem": nan,
            "sigma_load_fem": nan,
            "force_fem": nan,
            "locked_in_wall_normal_force_fem": nan,
            "fem_converged": 0.0,
        }
    return {
        "held_fem": float(getattr(r, "held", True)),
        "slides_fem": float(getattr(r, "slides_at_zero_force", False)),
        "sigma_load_fem": r.sigma_load,
        "force_fem": r.force,
        "locked_in_wall_normal_force_fem": float(getattr(r, "locked_in_wall_normal_force", nan)),
        "fem_converged": 1.0,
    }


def history_pair(case) -> dict[str, Any]:
    """The outputs of :data:`HISTORY_MAP_OUTPUTS` for one case (module docstring)."""
    from granucol.mobilization.history.slices import slice_history

    out = _fem(case)
    out["sigma_load"], out["force"] = out["sigma_load_fem"], out["force_fem"]
    wall = slice_history(case)
    oed = slice_history(case, loading="oedometer")
    out.update(
        {
            "held_slices": float(wall.held),
            "slides_slices": float(wall.slides_at_zero_force),
            "sigma_load_slices": wall.sigma_load,
            "force_slices": wall.force,
            "locked_in_wall_normal_force_slices": wall.locked_in_wall_normal_force,
            "K_L": wall.K_L,
            "K_e": wall.K_e,
            "locked_in_ratio": wall.locked_in_ratio,
            "held_slices_oedometer": float(oed.held),
            "sigma_load_slices_oedometer": oed.sigma_load,
            "K_L_oedometer": oed.K_L,
        }
    )
    both = out["held_fem"] == 1.0 and wall.held
    out["fem_over_slices"] = out["sigma_load_fem"] / wall.sigma_load if both else math.nan
    out["held_agree"] = (
        float(out["held_fem"] == out["held_slices"]) if out["fem_converged"] else math.nan
    )
    return out
