"""Studies at scale: sweeps, Monte Carlo and Sobol sensitivity, run on Dask.

Any analysis is a function ``Case -> dict of scalars`` registered in
:data:`METHODS`; a study is a list of samples, each a set of dotted-key
overrides of one base case with a recorded seed. Each sample is evaluated by
the pure, top-level function :func:`evaluate_sample`, so results are
reproducible and the same study runs inline, on an in-process
``LocalCluster`` sized to the machine, or on any Dask cluster given by its
scheduler address. With a ``store`` folder every finished sample is written
atomically under a key hashed from its inputs, and a rerun of an interrupted
study skips the samples already there.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from granucol.cases import Case, dimension_of, validate_case
from granucol.errors import ConvergenceError, InputError
from granucol.io import write_json
from granucol.units import to_internal

# ------------------------------------------------------------------ methods


def _janssen(case: Case) -> dict[str, float]:
    from granucol.mobilization import janssen_mobilization

    result = janssen_mobilization(case)
    return {"sigma_load": result["sigma_load"], "force": result["force"]}


def _fem(case: Case) -> dict[str, float]:
    from granucol import mobilization

    fem = getattr(mobilization, "fem_mobilization", None)
    if fem is None:
        raise InputError("the FEM mobilization is not available in this version", field="--method")
    result = fem(case)
    return {"sigma_load": result.sigma_load, "force": result.force,
            "force_balance_error": result.force_balance_error,
            "newton_iterations": float(result.newton_iterations)}


def _fourier_bessel(case: Case) -> dict[str, float]:
    from granucol import mobilization

    fb = getattr(mobilization, "fourier_bessel_mobilization", None)
    if fb is None:
        raise InputError("the Fourier-Bessel method is not available in this version",
                         field="--method")
    result = fb(case)
    return {"sigma_load": result["sigma_load"], "force": result["force"]}


METHODS: dict[str, Callable[[Case], dict[str, float]]] = {
    "janssen": _janssen,
    "fourier-bessel": _fourier_bessel,
    "fem": _fem,
}


def method_function(name: str) -> Callable[[Case], dict[str, float]]:
    if name not in METHODS:
        raise InputError(f"must be one of {', '.join(METHODS)}, got {name!r}", field="--method")
    return METHODS[name]


# ------------------------------------------------------------------ samples


@dataclass(frozen=True)
class Sample:
    """One evaluation: overrides of the base case in internal units and a seed."""

    index: int
    overrides: dict[str, Any]
    seed: int

    def key(self, method: str, base: Mapping[str, Any]) -> str:
        blob = json.dumps({"method": method, "base": base, "overrides": self.overrides,
                           "seed": self.seed}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:24]


MAX_SEED = 2**63 - 1
MAX_SAMPLES = 10_000_000


def check_seed(seed: int, field: str = "--seed") -> int:
    if isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"must be an integer in [0, 2^63 - 1], got {seed}", field=field)
    return int(seed)


def check_samples(n: int, field: str = "--samples") -> int:
    if not 2 <= n <= MAX_SAMPLES:
        raise InputError(f"must lie in [2, {MAX_SAMPLES}], got {n}", field=field)
    return int(n)


def _sample_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence(check_seed(seed), spawn_key=(index,))
               .generate_state(1)[0]) & MAX_SEED


def parse_vary(items: Iterable[str]) -> dict[str, list[float | str]]:
    """``key=v1,v2,...`` (units allowed) -> {key: [values in internal units]}."""
    out: dict[str, list[float | str]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise InputError(f"expected key=v1,v2,..., got {item!r}", field="--vary")
        dimension = dimension_of(key)
        parsed: list[float | str] = []
        for text in (v.strip() for v in values.split(",")):
            if not text:
                raise InputError(f"empty value in {item!r}", field=key)
            try:
                parsed.append(to_internal(text, dimension or "dimensionless"))
            except InputError:
                if dimension is not None:
                    raise
                parsed.append(text)  # a rule or a name, e.g. janssen.K=elastic,jaky
        if key in out:
            raise InputError("given twice", field=key)
        out[key] = parsed
    if not out:
        raise InputError("give at least one --vary key=v1,v2,...", field="--vary")
    return out


def sweep_samples(vary: Mapping[str, Sequence[Any]], seed: int = 0) -> list[Sample]:
    """The full grid (product) of the varied values."""
    keys = list(vary)
    grids = np.meshgrid(*[np.arange(len(vary[k])) for k in keys], indexing="ij")
    combos = np.stack([g.ravel() for g in grids], axis=1) if keys else np.zeros((1, 0), int)
    return [
        Sample(i, {k: vary[k][j] for k, j in zip(keys, row, strict=True)}, _sample_seed(seed, i))
        for i, row in enumerate(combos)
    ]


@dataclass(frozen=True)
class Marginal:
    key: str
    distribution: str
    a: float  # mean or low (internal units)
    b: float  # std or high

    def ppf(self, u: np.ndarray) -> np.ndarray:
        if self.distribution == "uniform":
            return self.a + (self.b - self.a) * u
        if self.distribution == "normal":
            return stats.norm.ppf(u, loc=self.a, scale=self.b)
        s2 = math.log1p((self.b / self.a) ** 2)  # lognormal from the variable's mean and std
        return stats.lognorm.ppf(u, s=math.sqrt(s2), scale=self.a * math.exp(-s2 / 2))

    def salib(self) -> tuple[list[float], str]:
        if self.distribution == "uniform":
            return [self.a, self.b], "unif"
        if self.distribution == "normal":
            return [self.a, self.b], "norm"
        s2 = math.log1p((self.b / self.a) ** 2)
        return [math.log(self.a) - s2 / 2, math.sqrt(s2)], "lognorm"


def marginals(case: Case) -> list[Marginal]:
    """The declared distributions in internal units, validated."""
    params = case.uncertainty.parameters
    if not params:
        raise InputError("the case declares no [uncertainty.parameters]",
                         field="uncertainty.parameters")
    out = []
    for key, dist in params.items():
        field_name = f"uncertainty.parameters.{key}"
        dimension = dimension_of(key) or "dimensionless"
        case.get(key)  # the key must exist
        names = ("low", "high") if dist.distribution == "uniform" else ("mean", "std")
        try:
            a, b = (to_internal(getattr(dist, n), dimension) for n in names)
        except InputError as exc:
            raise InputError(exc.message, field=field_name) from None
        if dist.distribution == "uniform" and not b > a:
            raise InputError("high must exceed low", field=field_name)
        if dist.distribution != "uniform" and not b > 0:
            raise InputError("std must be > 0", field=field_name)
        if dist.distribution == "lognormal" and not a > 0:
            raise InputError("a lognormal mean must be > 0", field=field_name)
        out.append(Marginal(key, dist.distribution, a, b))
    return out


def correlation_matrix(case: Case, keys: Sequence[str]) -> np.ndarray:
    corr = np.eye(len(keys))
    for c in case.uncertainty.correlation:
        a, b = c.between
        if a not in keys or b not in keys or a == b:
            raise InputError(f"{a!r} and {b!r} must be two declared parameters",
                             field="uncertainty.correlation")
        i, j = keys.index(a), keys.index(b)
        corr[i, j] = corr[j, i] = c.rho
    try:
        np.linalg.cholesky(corr)
    except np.linalg.LinAlgError:
        raise InputError("the correlation matrix is not positive definite",
                         field="uncertainty.correlation") from None
    return corr


def montecarlo_samples(case: Case, n: int | None = None, seed: int | None = None) -> list[Sample]:
    """Samples of the declared distributions; correlations by a Gaussian copula."""
    n = check_samples(case.uncertainty.samples if n is None else n)
    seed = check_seed(case.uncertainty.seed if seed is None else seed)
    margs = marginals(case)
    keys = [m.key for m in margs]
    chol = np.linalg.cholesky(correlation_matrix(case, keys))
    rng = np.random.default_rng(seed)
    normals = rng.standard_normal((n, len(keys))) @ chol.T
    uniforms = stats.norm.cdf(normals)
    columns = [m.ppf(uniforms[:, i]) for i, m in enumerate(margs)]
    return [
        Sample(i, {k: float(columns[j][i]) for j, k in enumerate(keys)}, _sample_seed(seed, i))
        for i in range(n)
    ]


def sobol_problem(case: Case) -> dict[str, Any]:
    margs = marginals(case)
    bounds, dists = zip(*(m.salib() for m in margs), strict=True)
    return {"num_vars": len(margs), "names": [m.key for m in margs], "bounds": list(bounds),
            "dists": list(dists)}


def sobol_samples(case: Case, n: int | None = None, seed: int | None = None):
    """Sobol' (Saltelli) design of SALib: N (D + 2) samples for first and total indices."""
    from SALib.sample import sobol as sobol_sample

    n = check_samples(case.uncertainty.samples if n is None else n)
    seed = check_seed(case.uncertainty.seed if seed is None else seed)
    if n & (n - 1):
        raise InputError(f"must be a power of 2 (>= 2) for Sobol' sequences, got {n}",
                         field="--samples")
    problem = sobol_problem(case)
    design = sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    names = problem["names"]
    samples = [Sample(i, {k: float(v) for k, v in zip(names, row, strict=True)},
                      _sample_seed(seed, i)) for i, row in enumerate(design)]
    return problem, samples


# ------------------------------------------------------------------ evaluation


def evaluate_sample(method: str, base: Mapping[str, Any], overrides: Mapping[str, Any],
                    seed: int) -> dict[str, Any]:
    """Pure function of its inputs: the outputs of ``method`` on the overridden case.

    ``seed`` is recorded with the sample (and is part of its resume key); the
    analyses themselves are deterministic. An input that the analysis rejects
    (e.g. a sampled nu >= 0.5) or a calculation that does not converge is
    recorded as a failed sample with its message instead of stopping the study.
    """
    try:
        case = validate_case(base).with_overrides(dict(overrides))
        outputs = method_function(method)(case)
        return {"ok": True, "outputs": {k: float(v) for k, v in outputs.items()}}
    except InputError as exc:
        if exc.field == "--method":
            raise
        return {"ok": False, "error": str(exc)}
    except ConvergenceError as exc:  # one sample that does not converge must not end a study
        return {"ok": False, "error": f"no convergence: {exc}"}


@dataclass
class StudyResult:
    kind: str
    method: str
    samples: list[Sample]
    outputs: list[dict[str, Any]]
    base: dict[str, Any]
    seed: int
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def output_names(self) -> list[str]:
        names: list[str] = []
        for o in self.outputs:
            for k in o.get("outputs", {}):
                if k not in names:
                    names.append(k)
        return names

    def column(self, name: str) -> np.ndarray:
        return np.array([o["outputs"][name] if o.get("ok") else np.nan for o in self.outputs])

    def rows(self) -> list[dict[str, Any]]:
        rows = []
        for s, o in zip(self.samples, self.outputs, strict=True):
            row = dict(s.overrides)
            for name in self.output_names:
                row[name] = o["outputs"].get(name) if o.get("ok") else None
            if not o.get("ok"):
                row["error"] = o.get("error")
            rows.append(row)
        return rows

    def to_dataset(self):
        import xarray as xr

        from granucol import __version__

        index = np.arange(len(self.samples))
        data_vars = {name: ("sample", self.column(name)) for name in self.output_names}
        data_vars["ok"] = ("sample", np.array([bool(o.get("ok")) for o in self.outputs]))
        coords: dict[str, Any] = {"sample": index,
                                  "seed": ("sample", np.array([s.seed for s in self.samples],
                                                              dtype=np.int64))}
        for key in (self.samples[0].overrides if self.samples else {}):
            values = [s.overrides[key] for s in self.samples]
            dimension = dimension_of(key)
            attrs = {"units": _UNITS.get(dimension or "", "1")}
            if all(isinstance(v, int | float) for v in values):
                coords[key] = ("sample", np.asarray(values, dtype=float), attrs)
            else:
                coords[key] = ("sample", np.asarray([str(v) for v in values]), attrs)
        ds = xr.Dataset(data_vars, coords=coords)
        for name in self.output_names:
            ds[name].attrs["units"] = "N" if name.startswith("force") else "MPa"
        ds.attrs.update({
            "kind": self.kind, "method": self.method, "seed": self.seed,
            "granucol_version": __version__,
            "case": json.dumps(self.base, sort_keys=True, default=str),
            "sign_convention": "compression-positive",
            **{k: json.dumps(v, default=str) if not isinstance(v, str | int | float) else v
               for k, v in self.extra.items()},
        })
        return ds


_UNITS = {"length": "mm", "stress": "MPa", "unit_weight": "N/mm^3", "angle": "deg",
          "inverse_stress": "1/MPa", "force": "N"}


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))


def run_study(
    kind: str,
    method: str,
    case: Case,
    samples: Sequence[Sample],
    *,
    store: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    seed: int = 0,
    extra: Mapping[str, Any] | None = None,
) -> StudyResult:
    """Evaluate every sample, resuming from ``store`` and computing only what is missing.

    ``scheduler``: None -> an in-process LocalCluster with ``workers``
    processes (default: the machine's cores); ``"inline"`` -> sequentially in
    this process; otherwise the address of an existing Dask scheduler.
    """
    method_function(method)
    base = case.model_dump()
    store_dir = Path(store) if store is not None else None
    results: list[dict[str, Any] | None] = [None] * len(samples)
    keys = [s.key(method, base) for s in samples]
    if store_dir is not None:
        for i, key in enumerate(keys):
            path = store_dir / f"{key}.json"
            if path.exists():
                try:
                    results[i] = json.loads(path.read_text(encoding="utf-8"))["result"]
                except (ValueError, KeyError):
                    results[i] = None  # a damaged record is recomputed
    todo = [i for i, r in enumerate(results) if r is None]
    done = len(samples) - len(todo)
    if on_progress:
        on_progress(done, len(samples))

    def record(i: int, result: dict[str, Any]) -> None:
        nonlocal done
        results[i] = result
        if store_dir is not None:
            write_json(store_dir / f"{keys[i]}.json", {
                "method": method, "overrides": samples[i].overrides, "seed": samples[i].seed,
                "result": result})
        done += 1
        if on_progress:
            on_progress(done, len(samples))

    if todo and scheduler == "inline":
        for i in todo:
            record(i, evaluate_sample(method, base, samples[i].overrides, samples[i].seed))
    elif todo:
        _run_dask(method, base, samples, todo, record, scheduler, workers)
    return StudyResult(kind, method, list(samples), [r or {} for r in results], base, seed,
                       dict(extra or {}))


def _run_dask(method, base, samples, todo, record, scheduler, workers) -> None:
    import logging

    from dask.distributed import Client, LocalCluster, as_completed

    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler is None:
        n = workers or default_workers()
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        cluster = None
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler: {exc}", field="--scheduler") \
                from None
    try:
        base_future = client.scatter(base, broadcast=True)
        futures = {
            client.submit(evaluate_sample, method, base_future, samples[i].overrides,
                          samples[i].seed, key=f"granucol-{method}-{i}-{samples[i].seed}",
                          pure=True): i
            for i in todo
        }
        for future in as_completed(futures):
            record(futures[future], future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ------------------------------------------------------------------ statistics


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
    if not 0 < probability < 1:
        raise InputError(f"must lie in (0, 1), got {probability:g}", field="--probability")
    v = np.sort(values[np.isfinite(values)])
    n = v.size
    if n < 2:
        raise InputError("too few successful samples for a quantile", field="--samples")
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
