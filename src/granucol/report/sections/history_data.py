"""The data of the report section "Mobilization after a load history".

:func:`section_data` runs the FE history for elastic and cap columns over a range of
preloads, with the support model and with a free bottom, and returns plain arrays for the
report (no plotting here): sigma_load against the preload, the residual wall stresses
along the depth after the release (FE and Janssen), the load-displacement curves of the
whole history, and the comparison with the support-stress model of the thesis.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from granucol.errors import ConvergenceError

__all__ = ["section_data"]


def _run(case):
    from granucol.mobilization import fem_mobilization

    try:
        return fem_mobilization(case)
    except ConvergenceError as exc:
        return exc


def _preload_rows(m, preloads, rel: float, failures: list) -> dict[str, list]:
    """sigma_load with the support model and with a free bottom after each preload."""
    model = m.material.model
    rows: dict[str, list] = {k: [] for k in ("preload", "support", "free", "held_free",
                                              "slides_free", "locked_in_wall_normal_force",
                                              "plastic_strain")}
    for p in preloads:
        over = {"history.preload": p, "history.release": rel}
        sup = _run(m.with_overrides({**over, "history.bottom": "support"}))
        free = _run(m.with_overrides({**over, "history.bottom": "free"}))
        for name, r in (("support", sup), ("free", free)):
            if isinstance(r, Exception):
                failures.append({"model": model, "preload": p, "bottom": name,
                                 "message": str(r)})
        rows["preload"].append(p)
        rows["support"].append(math.nan if isinstance(sup, Exception) else sup.sigma_load)
        rows["free"].append(math.nan if isinstance(free, Exception) else free.sigma_load)
        rows["held_free"].append(None if isinstance(free, Exception) else free.held)
        rows["slides_free"].append(not isinstance(free, Exception)
                                   and free.slides_at_zero_force)
        ok = sup if not isinstance(sup, Exception) else free
        rows["locked_in_wall_normal_force"].append(
            math.nan if isinstance(ok, Exception) else ok.locked_in_wall_normal_force)
        rows["plastic_strain"].append(
            math.nan if isinstance(ok, Exception) else ok.plastic_strain_after_release)
    return rows


def section_data(case=None, preloads=(0.0125, 0.025, 0.05, 0.1), release: float | None = None,
                 models=("elastic", "cap"), mesh: tuple[int, int] | None = (8, 16),
                 curve_preload: float = 0.05, K_unload: float | None = None) -> dict[str, Any]:
    """Everything the section draws and tabulates (MPa, N, mm; compression-positive).

    ``case``: the base case (default: the reference case); ``release``: the released
    fraction (default: the case's ``history.release``); ``mesh``: (nr, nz), None for the
    case's mesh (75 x 25 by default: slow). Returns a dict with

    - ``sigma_load_vs_preload[model]``: ``preload``, ``support`` (sigma_load with the
      support model after the history), ``free`` (free bottom; 0 when not held),
      ``held_free``, ``slides_free`` (the free-bottom column slides at zero force),
      ``locked_in_wall_normal_force`` (after the release),
      ``plastic_strain`` (max |eps_v_p| after the release);
    - ``support_model[model]``: sigma_load of today's support-stress analysis (no
      history), the Janssen value (eq 6.7) and their ratio; ``measured_gap``: the thesis's
      measured / predicted range (3, 5);
    - ``residual_wall[model]``: z, sigma_r, tau along the wall after the release at
      ``curve_preload``; ``residual_janssen``: the Janssen residual profile (z, sigma_z,
      sigma_r, tau, z_star);
    - ``curves[model]``: the load-displacement of the whole history at ``curve_preload``
      (stage, top and bottom forces and displacements, wall forces per increment).

    A run that does not converge is recorded as NaN with its message in ``failures``.
    """
    from granucol.cases import load_case
    from granucol.mobilization import janssen_mobilization
    from granucol.mobilization.history.janssen import janssen_history

    base = case if case is not None else load_case()
    if mesh is not None:
        base = base.with_overrides({"mesh.nr": mesh[0], "mesh.nz": mesh[1]})
    rel = base.history.release if release is None else release
    out: dict[str, Any] = {"preloads": list(preloads), "release": rel,
                           "case": base.name, "mesh": None if mesh is None else list(mesh),
                           "sigma_load_vs_preload": {}, "support_model": {},
                           "residual_wall": {}, "curves": {}, "failures": [],
                           "measured_gap": (3.0, 5.0)}
    janssen = janssen_mobilization(base).sigma_load
    for model in models:
        m = base.with_overrides({"material.model": model})
        today = _run(m.with_overrides({"history.preload": 0.0, "history.bottom": "support"}))
        today_value = today.sigma_load if not isinstance(today, Exception) else math.nan
        out["support_model"][model] = {"sigma_load": today_value, "janssen": janssen,
                                       "ratio_to_janssen": today_value / janssen}
        rows = _preload_rows(m, preloads, rel, out["failures"])
        out["sigma_load_vs_preload"][model] = rows
        shown = m.with_overrides({"history.preload": curve_preload, "history.release": rel,
                                  "history.bottom": "support"})
        r = _run(shown)
        if not isinstance(r, Exception):
            out["residual_wall"][model] = {k: np.asarray(v) for k, v in r.residual_wall.items()
                                           if k in ("z", "sigma_r", "tau")}
            out["curves"][model] = r.history_curve()
    j = janssen_history(base.with_overrides({"history.preload": curve_preload,
                                             "history.release": rel}), K_unload=K_unload)
    out["residual_janssen"] = {"z": j.z, "sigma_z": j.sigma_residual,
                               "sigma_r": j.sigma_r_residual, "tau": j.tau_residual,
                               "z_star": j.z_star,
                               "locked_in_wall_normal_force": j.locked_in_wall_normal_force}
    return out
