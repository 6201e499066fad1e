"""Studies at scale: sweeps, Monte Carlo and Sobol sensitivity, inline, on forked processes
or on Dask.

Any analysis is a :class:`StudyMethod` ``Case -> outputs`` registered in
:data:`METHODS`, which declares its outputs with their units; a study is a list of
samples, each a set of dotted-key overrides of one base case with a recorded seed. Each
sample is evaluated by the pure, top-level function :func:`evaluate_sample`, so results
are reproducible and the same study runs inline, on processes forked from this one (the
default on Linux), on an in-process ``LocalCluster`` sized to the machine, or on any Dask
cluster given by its scheduler address. With a ``store``
folder every finished sample is written atomically under a key hashed from its inputs,
and a rerun of an interrupted study skips the samples already there. The key includes
the granucol version, so a new version never reuses numbers of an older one; a damaged
record is recomputed with a warning.

Modules: :mod:`~granucol.studies.methods` (the registry), :mod:`~granucol.studies.samples`
(samples, seeds, sweeps), :mod:`~granucol.studies.designs` (Monte Carlo, Sobol'),
:mod:`~granucol.studies.running`, :mod:`~granucol.studies.executors` (inline, Dask) and
:mod:`~granucol.studies.processes` (forked processes),
:mod:`~granucol.studies.store`, :mod:`~granucol.studies.results` (rows, dataset, CSV),
:mod:`~granucol.studies.statistics`. Importing the package imports neither scipy.stats,
SALib, xarray nor Dask.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from granucol._lazy import lazy_names

if TYPE_CHECKING:
    from granucol.studies.designs import (
        Marginal,
        correlation_matrix,
        marginals,
        montecarlo_samples,
        sobol_problem,
        sobol_samples,
    )
    from granucol.studies.executors import INLINE_BELOW_S, default_workers
    from granucol.studies.methods import (
        METHODS,
        OUTPUT_UNITS,
        StudyMethod,
        check_method,
        method_function,
        packing_seed,
        seed_key,
    )
    from granucol.studies.results import (
        KEY_UNITS,
        StudyResult,
        csv_header,
        key_units,
        write_csv_table,
    )
    from granucol.studies.running import evaluate_sample, run_study
    from granucol.studies.samples import (
        MAX_SAMPLES,
        MAX_SEED,
        Sample,
        check_samples,
        check_seed,
        parse_vary,
        sample_seed,
        sweep_samples,
    )
    from granucol.studies.statistics import quantile_with_ci, sobol_indices, summary
    from granucol.studies.store import read_record

# each name is imported from its submodule on first use (granucol._lazy)
__getattr__, __dir__ = lazy_names(__name__, {
    "designs": [
        "Marginal", "correlation_matrix", "marginals", "montecarlo_samples", "sobol_problem",
        "sobol_samples",
    ],
    "executors": ["INLINE_BELOW_S", "default_workers"],
    "methods": [
        "METHODS", "OUTPUT_UNITS", "StudyMethod", "check_method", "method_function",
        "packing_seed", "seed_key",
    ],
    "results": ["KEY_UNITS", "StudyResult", "csv_header", "key_units", "write_csv_table"],
    "running": ["evaluate_sample", "run_study"],
    "samples": [
        "MAX_SAMPLES", "MAX_SEED", "Sample", "check_samples", "check_seed", "parse_vary",
        "sample_seed", "sweep_samples",
    ],
    "statistics": ["quantile_with_ci", "sobol_indices", "summary"],
    "store": ["read_record"],
})

__all__ = [
    "INLINE_BELOW_S", "KEY_UNITS", "MAX_SAMPLES", "MAX_SEED", "METHODS", "OUTPUT_UNITS",
    "Marginal", "Sample", "StudyMethod", "StudyResult", "check_method", "check_samples",
    "check_seed", "packing_seed", "seed_key",
    "correlation_matrix", "csv_header", "default_workers", "evaluate_sample", "key_units",
    "marginals", "method_function", "montecarlo_samples", "parse_vary", "quantile_with_ci",
    "read_record", "run_study", "sample_seed", "sobol_indices", "sobol_problem",
    "sobol_samples", "summary", "sweep_samples", "write_csv_table",
]
