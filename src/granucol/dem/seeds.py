"""The scatter between packings: the same DEM test on several seeds, mean and spread.

One packing gives one number: the 95 % interval of a Janssen fit describes the scatter of
that packing's stages around its own curve, not the scatter between fillings, which is what
the thesis saw between runs on one day. ``--seeds N`` (or ``dem.seeds``) runs the test on
the packings of the seeds ``dem.seed``, ``dem.seed + 1``, ..., ``dem.seed + N - 1`` (one
after the other) and reports, for each number, the values, their mean, the sample standard
deviation (n - 1), the relative spread std / mean, the range and the 95 % interval of the
mean (Student t, n - 1 degrees of freedom).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: the numbers of ``dem mobilize`` whose scatter is reported
MOBILIZE_KEYS = (
    "force",
    "force_onset",
    "sigma_load",
    "wall_radial_stress_rise",
    "K_before",
    "particles",
)
#: the numbers of ``dem janssen`` whose scatter is reported
JANSSEN_KEYS = ("mu_K", "K", "wall_friction", "mu_K_wall", "janssen_length", "particles")


def _number(value) -> float:
    return math.nan if value is None else float(value)


def mobilize_summary(payload: dict) -> dict[str, float]:
    """The scattered numbers of one ``dem mobilize`` JSON (a reduced column's force)."""
    force = (
        payload["force"] if payload["force"] is not None else payload.get("reduced_column_force")
    )
    before = payload.get("wall_stress_profile", {}).get("before", {})
    return {
        "force": _number(force),
        "force_onset": _number(payload.get("force_onset")),
        "sigma_load": _number(payload["sigma_load"]),
        "wall_radial_stress_rise": _number(payload.get("wall_radial_stress_rise")),
        "K_before": _number(before.get("K")),
        "particles": float(payload["particles"]),
        "seed": float(payload["seed"]),
    }


def janssen_summary(payload: dict) -> dict[str, float]:
    """The scattered numbers of one ``dem janssen`` JSON."""
    out = {k: _number(payload.get(k)) for k in JANSSEN_KEYS}
    out["seed"] = float(payload["seed"])
    return out


def seed_cases(case, n: int) -> list:
    """The case with ``dem.seed``, ``dem.seed + 1``, ... (n of them)."""
    return [case.with_overrides({"dem.seed": case.dem.seed + k}) for k in range(n)]


def spread(values) -> dict:
    """Values, mean, sample standard deviation, relative spread, range, 95 % interval of
    the mean (NaN values left out)."""
    from scipy import stats

    v = np.array([x for x in values if math.isfinite(x)], float)
    n = len(v)
    mean = float(v.mean()) if n else math.nan
    std = float(v.std(ddof=1)) if n > 1 else math.nan
    half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else math.nan
    return {
        "values": [float(x) for x in values],
        "mean": mean,
        "std": std,
        "relative_spread": std / abs(mean) if n > 1 and mean else math.nan,
        "min": float(v.min()) if n else math.nan,
        "max": float(v.max()) if n else math.nan,
        "ci95_of_mean": [mean - half, mean + half],
    }


def scatter(summaries: list[dict], keys) -> dict:
    """The spread of each of ``keys`` over the packings' summaries."""
    return {
        "seeds": [int(s["seed"]) for s in summaries],
        "n": len(summaries),
        **{k: spread([s[k] for s in summaries]) for k in keys},
    }


def over_seeds(
    case, n: int, first: dict, run_one: Callable[[object], dict], keys, store=None
) -> dict:
    """:func:`scatter` over ``n`` seeds: ``first`` the summary of the case's own seed (run
    already), ``run_one(case)`` the summary of another seed's run. With ``store`` (a
    :class:`granucol.dem.checkpoint.Stages`) each finished seed's summary is kept, and
    read instead of run on ``--resume``."""
    summaries = [first]
    for other in seed_cases(case, n)[1:]:
        name = f"seed-{other.dem.seed}"
        summary = store.record(name) if store is not None else None
        if summary is None:
            summary = run_one(other)
            if store is not None:
                store.save_record(name, summary)
        summaries.append(summary)
    return scatter(summaries, keys)
