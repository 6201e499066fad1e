"""Statistics of a study's outputs: summary, a quantile with its confidence interval, Sobol'.

``scipy.stats`` and SALib are imported by the functions that need them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from granucol.errors import InputError


def summary(values: np.ndarray) -> dict[str, float]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"n": 0}
    mean = float(np.mean(v))
    std = float(np.std(v, ddof=1)) if v.size > 1 else 0.0
    return {"n": int(v.size), "mean": mean, "std": std, "cov": std / mean if mean else math.nan,
            "min": float(v.min()), "p05": float(np.quantile(v, 0.05)),
            "median": float(np.median(v)), "p95": float(np.quantile(v, 0.95)),
            "max": float(v.max()), "max_over_min": float(v.max() / v.min()) if v.min() > 0
            else math.nan}


def quantile_with_ci(values: np.ndarray, probability: float, confidence: float = 0.95
                     ) -> dict[str, float]:
    """Empirical ``probability`` quantile with a distribution-free (order-statistic) CI.

    The ranks l < u of the sorted sample are chosen so that
    P(X_(l) <= q_p <= X_(u)) >= confidence from the binomial distribution.
    """
    from scipy import stats

    if not 0 < probability < 1:
        raise InputError(f"must lie in (0, 1), got {probability:g}", field="probability")
    if not 0 < confidence < 1:
        raise InputError(f"must lie in (0, 1), got {confidence:g}", field="confidence")
    v = np.sort(values[np.isfinite(values)])
    n = v.size
    if n < 2:
        raise InputError("too few successful samples for a quantile", field="values")
    q = float(np.quantile(v, probability))
    alpha = 1.0 - confidence
    lo_rank = int(stats.binom.ppf(alpha / 2, n, probability))
    hi_rank = int(stats.binom.ppf(1 - alpha / 2, n, probability)) + 1
    lo = float(v[max(lo_rank - 1, 0)])
    hi = float(v[min(hi_rank - 1, n - 1)]) if hi_rank <= n else math.inf
    return {"probability": probability, "confidence": confidence, "value": q,
            "ci_low": lo, "ci_high": hi, "n": int(n)}


def sobol_indices(problem: Mapping[str, Any], values: np.ndarray, seed: int = 0
                  ) -> dict[str, dict[str, float]]:
    """First-order and total Sobol' indices with their confidence half-widths (SALib)."""
    from SALib.analyze import sobol as sobol_analyze

    finite = np.isfinite(values)
    if not finite.all():
        raise InputError(f"{int((~finite).sum())} Sobol' samples failed; narrow the "
                         "distributions", field="uncertainty.parameters")
    res = sobol_analyze.analyze(dict(problem), values, calc_second_order=False, seed=seed,
                                print_to_console=False)
    return {name: {"S1": float(res["S1"][i]), "S1_conf": float(res["S1_conf"][i]),
                   "ST": float(res["ST"][i]), "ST_conf": float(res["ST_conf"][i])}
            for i, name in enumerate(problem["names"])}
