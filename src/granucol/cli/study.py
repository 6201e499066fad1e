"""``granucol study sweep|montecarlo|sobol``: studies here, on forked processes or on Dask."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated

import typer

from granucol import studies
from granucol.cli.application import app
from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    SetOption,
    console,
    counted,
    emit,
    progress,
    resolve_case,
    study_progress,
)
from granucol.errors import InputError

study_app = typer.Typer(help="Sweeps, Monte Carlo and Sobol' sensitivity, in parallel.",
                        no_args_is_help=True)
app.add_typer(study_app, name="study")

MethodOption = Annotated[
    str, typer.Option("--method", help="janssen | fourier-bessel | fem | dem")
]
SchedulerOption = Annotated[
    str | None,
    typer.Option("--scheduler", help="Address of a Dask scheduler; 'inline' runs in-process; "
                 "'processes' here and on forked processes, without Dask (Linux); "
                 "'distributed' here and on the workers of a Dask LocalCluster; default: "
                 "'processes' on Linux, else 'distributed', inline when the samples are "
                 "too cheap to share."),
]
WorkersOption = Annotated[
    int | None, typer.Option("--workers", help="Computing processes (default: cores).")
]
FreshOption = Annotated[
    bool, typer.Option("--fresh", help="Ignore finished samples stored in --out (no resume).")
]
SamplesOption = Annotated[
    int | None, typer.Option("--samples", help="Number of samples (default: case).")
]
SeedOption = Annotated[int | None, typer.Option("--seed", help="Seed (default: case).")]

DEFAULT_OUT = Path("granucol-study")

#: the library's parameter names (granucol.studies) -> the options of these commands
FLAGS = {"method": "--method", "seed": "--seed", "n": "--samples", "values": "--samples",
         "vary": "--vary", "store": "--out", "probability": "--probability",
         "confidence": "--confidence", "scheduler": "--scheduler", "workers": "--workers"}


@contextlib.contextmanager
def option_names() -> Iterator[None]:
    """Re-raise a library error about a Python parameter as one about its command option."""
    try:
        yield
    except InputError as exc:
        if exc.field not in FLAGS:
            raise
        raise InputError(exc.message, field=FLAGS[exc.field]) from None


def _check_common(method: str, workers: int | None) -> None:
    with option_names():
        studies.method_function(method)
    if workers is not None and workers < 1:
        raise InputError(f"must be >= 1, got {workers}", field="--workers")


def warn(message: str) -> None:
    """A warning for people on stderr (never on the --json stdout)."""
    sys.stderr.write("warning: " + " ".join(message.split()) + "\n")


def check_folder(folder: Path) -> Path:
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder} exists and is not a folder", field="--out")
    return folder


def _execute(kind, method, case, samples, folder, scheduler, workers, fresh, as_json, seed,
             extra=None):
    store = folder / f"samples-{kind}-{method}"
    with progress(disable=as_json, forks=True) as bar, option_names():
        task = bar.add_task(f"{kind} ({method})", total=len(samples))
        result = studies.run_study(
            kind, method, case, samples, store=store, scheduler=scheduler, workers=workers,
            seed=seed, extra=extra, fresh=fresh, on_warning=warn,
            on_progress=study_progress(bar, task),
        )
    return result



def executor_line(result: studies.StudyResult) -> str:
    """Where the samples ran: inline (this process), on forked processes or on Dask."""
    where = {"inline": "inline", "processes": "here and on forked processes"}.get(
        result.executor, "on Dask")
    reason = getattr(result, "executor_reason", "")
    return f"samples computed {where} (executor: {result.executor})" + (
        f": {reason}" if reason else "")


def _seed(c, seed: int | None) -> int:
    """``--seed``, or the case's ``uncertainty.seed``: an error names the one given."""
    if seed is None:
        return studies.check_seed(c.uncertainty.seed, field="uncertainty.seed")
    with option_names():
        return studies.check_seed(seed)


def _describe(sample: studies.Sample) -> str:
    def value(key: str, v) -> str:
        if not isinstance(v, int | float):
            return f"{key} = {v}"
        units = studies.key_units(key)
        return f"{key} = {v:g}" + ("" if units == "1" else f" {units}")

    values = ", ".join(value(k, v) for k, v in sample.overrides.items())
    return f"sample {sample.index}" + (f" ({values})" if values else "")


def failure_lines(result: studies.StudyResult, limit: int = 20) -> list[str]:
    """One line per failed sample with its reason (the first ``limit``)."""
    failures = result.failures()
    lines = [f"{_describe(s)} failed: {error}" for s, error in failures[:limit]]
    if len(failures) > limit:
        lines.append(f"... and {counted(len(failures) - limit, 'more failed sample')} (see the "
                     "CSV)")
    return lines


def _finish(folder: Path, result: studies.StudyResult, payload: dict, as_json: bool,
            lines: list[str]) -> None:
    from granucol.io import write_netcdf

    stem = f"study_{result.kind}_{result.method}"
    dataset_path, csv_path = folder / f"{stem}.nc", folder / f"{stem}.csv"
    dataset = result.to_dataset()  # everything is computed before the first file is written
    payload = {"results": result.rows(), "dataset": str(dataset_path), "csv": str(csv_path),
               "executor": result.executor,
               "executor_reason": getattr(result, "executor_reason", ""), **payload}
    write_netcdf(dataset_path, dataset)
    studies.write_csv_table(csv_path, result)

    def render() -> None:
        con = console()
        failed = len(result.failures())
        con.print(f"{result.kind} with {result.method}: {counted(len(result.samples), 'sample')}"
                  + (f", {failed} failed" if failed else ""))
        for line in failure_lines(result):
            con.print("  " + line)
        for line in lines:
            con.print("  " + line)
        con.print(f"  dataset: {dataset_path}, table: {csv_path}")
        con.print(f"  {executor_line(result)}")

    emit(payload, as_json, render)


@study_app.command("sweep")
def sweep_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    method: MethodOption = "janssen",
    vary: Annotated[
        list[str] | None,
        typer.Option("--vary", help="key=v1,v2,... (repeatable; the grid is the product)."),
    ] = None,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    fresh: FreshOption = False,
    seed: SeedOption = None,
) -> None:
    """Evaluate a method over the product grid of the varied keys."""
    from granucol.io import hold_folder

    c = resolve_case(case, set_)
    _check_common(method, workers)
    with option_names():
        grid = studies.parse_vary(vary or [])
        for key, values in grid.items():  # validate every value before any work
            for v in values:
                c.with_overrides({key: v})
        s = _seed(c, seed)
        samples = studies.sweep_samples(grid, seed=s)
    folder = check_folder(out or DEFAULT_OUT)
    with hold_folder(folder):  # a second run into this folder exits 2 naming this one
        result = _execute("sweep", method, c, samples, folder, scheduler, workers, fresh,
                          as_json, s, extra={"vary": grid})
        _finish(folder, result, {}, as_json, [])


@study_app.command("montecarlo")
def montecarlo_command(
    case: CaseOption = "alumina-pmma-scatter",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    method: MethodOption = "janssen",
    samples: SamplesOption = None,
    seed: SeedOption = None,
    probability: Annotated[
        float, typer.Option("--probability", help="Reliability of the spring design.")
    ] = 0.95,
    confidence: Annotated[
        float, typer.Option("--confidence", help="Confidence level of the interval.")
    ] = 0.95,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    fresh: FreshOption = False,
) -> None:
    """Monte Carlo over the case's [uncertainty] distributions; reliability-based spring force."""
    from granucol.io import hold_folder

    c = resolve_case(case, set_)
    _check_common(method, workers)
    if not 0 < probability < 1:
        raise InputError(f"must lie in (0, 1), got {probability:g}", field="--probability")
    if not 0 < confidence < 1:
        raise InputError(f"must lie in (0, 1), got {confidence:g}", field="--confidence")
    s = _seed(c, seed)
    with option_names():
        sample_list = studies.montecarlo_samples(c, samples, s,
                                                 seed_key=studies.seed_key(method))
    folder = check_folder(out or DEFAULT_OUT)
    with hold_folder(folder):
        result = _execute("montecarlo", method, c, sample_list, folder, scheduler, workers,
                          fresh, as_json, s)
        _finish_montecarlo(folder, result, probability, confidence, as_json)


def _finish_montecarlo(folder: Path, result: studies.StudyResult, probability: float,
                       confidence: float, as_json: bool) -> None:
    force = result.column("force")
    stats = {name: studies.summary(result.column(name)) for name in result.output_names}
    with option_names():
        reliability = studies.quantile_with_ci(force, probability, confidence)
    payload = {"summary": stats, "spring_force": reliability}
    lines = [f"force: mean {stats['force']['mean']:.4g} N, CoV {stats['force']['cov']:.1%}, "
             f"max/min {stats['force']['max_over_min']:.3g}",
             f"spring force for P(compressed) = {probability:.0%}: {reliability['value']:.4g} N "
             f"({confidence:.0%} CI {reliability['ci_low']:.4g} .. {reliability['ci_high']:.4g})"]
    _finish(folder, result, payload, as_json, lines)


@study_app.command("sobol")
def sobol_command(
    case: CaseOption = "alumina-pmma-scatter",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    method: MethodOption = "janssen",
    samples: SamplesOption = None,
    seed: SeedOption = None,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    fresh: FreshOption = False,
) -> None:
    """Sobol' first-order and total indices of the mobilization force (SALib)."""
    from granucol.io import hold_folder

    c = resolve_case(case, set_)
    _check_common(method, workers)
    s = _seed(c, seed)
    with option_names():
        problem, sample_list = studies.sobol_samples(c, samples, s)
    folder = check_folder(out or DEFAULT_OUT)
    with hold_folder(folder):
        result = _execute("sobol", method, c, sample_list, folder, scheduler, workers, fresh,
                          as_json, s, extra={"problem": problem})
        _finish_sobol(folder, result, problem, s, as_json)


def _finish_sobol(folder: Path, result: studies.StudyResult, problem: dict, s: int,
                  as_json: bool) -> None:
    sample_list = result.samples
    failures = result.failures()
    if failures:  # Saltelli's estimators need every sample; say which failed and why
        first, reason = failures[0]
        raise InputError(f"{len(failures)} of {len(sample_list)} Sobol' samples failed (first: "
                         f"{_describe(first)}: {reason}); narrow the distributions",
                         field="uncertainty.parameters")
    indices = studies.sobol_indices(problem, result.column("force"), seed=s)
    lines = [f"{k}: S1 = {v['S1']:.3f} +- {v['S1_conf']:.3f}, ST = {v['ST']:.3f} +- "
             f"{v['ST_conf']:.3f}" for k, v in indices.items()]
    _finish(folder, result, {"sobol": indices, "problem": problem}, as_json, lines)
