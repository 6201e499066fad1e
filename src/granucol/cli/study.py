"""``granucol study sweep|montecarlo|sobol``: studies on Dask."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from granucol import studies
from granucol.cli import app
from granucol.cli.common import (
    CaseOption,
    JsonOption,
    OutOption,
    SetOption,
    console,
    emit,
    progress,
    resolve_case,
)
from granucol.errors import InputError
from granucol.io import write_csv, write_netcdf

study_app = typer.Typer(help="Sweeps, Monte Carlo and Sobol' sensitivity on Dask.",
                        no_args_is_help=True)
app.add_typer(study_app, name="study")

MethodOption = Annotated[
    str, typer.Option("--method", help="janssen | fourier-bessel | fem")
]
SchedulerOption = Annotated[
    str | None,
    typer.Option("--scheduler", help="Address of a Dask scheduler; 'inline' runs in-process "
                 "without Dask; default: a LocalCluster sized to the machine."),
]
WorkersOption = Annotated[
    int | None, typer.Option("--workers", help="Workers of the LocalCluster (default: cores).")
]
FreshOption = Annotated[
    bool, typer.Option("--fresh", help="Ignore finished samples stored in --out (no resume).")
]
SamplesOption = Annotated[
    int | None, typer.Option("--samples", help="Number of samples (default: case).")
]
SeedOption = Annotated[int | None, typer.Option("--seed", help="Seed (default: case).")]

DEFAULT_OUT = Path("granucol-study")


def _check_common(method: str, workers: int | None) -> None:
    studies.method_function(method)
    if workers is not None and workers < 1:
        raise InputError(f"must be >= 1, got {workers}", field="--workers")


def _execute(kind, method, case, samples, out, scheduler, workers, fresh, as_json, seed,
             extra=None):
    folder = out or DEFAULT_OUT
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder} exists and is not a folder", field="--out")
    store = folder / f"samples-{kind}-{method}"
    if fresh and store.exists():
        for p in store.glob("*.json"):
            p.unlink()
    with progress(disable=as_json) as bar:
        task = bar.add_task(f"{kind} ({method})", total=len(samples))
        result = studies.run_study(
            kind, method, case, samples, store=store, scheduler=scheduler, workers=workers,
            seed=seed, extra=extra,
            on_progress=lambda done, total: bar.update(task, completed=done),
        )
    return folder, result


def _finish(folder: Path, result: studies.StudyResult, payload: dict, as_json: bool,
            lines: list[str]) -> None:
    dataset_path = folder / f"study_{result.kind}_{result.method}.nc"
    write_netcdf(dataset_path, result.to_dataset())
    table = {k: [r.get(k) if r.get(k) is not None else float("nan") for r in result.rows()]
             for k in result.rows()[0] if k != "error"} if result.rows() else {}
    numeric = {k: v for k, v in table.items() if all(isinstance(x, int | float) for x in v)}
    if numeric:
        write_csv(folder / f"study_{result.kind}_{result.method}.csv",
                  {k.replace(".", "_"): v for k, v in numeric.items()})
    payload = {"results": result.rows(), "dataset": str(dataset_path), **payload}

    def render() -> None:
        con = console()
        failed = sum(1 for o in result.outputs if not o.get("ok"))
        con.print(f"{result.kind} with {result.method}: {len(result.samples)} samples"
                  + (f", {failed} failed" if failed else ""))
        for line in lines:
            con.print("  " + line)
        con.print(f"  dataset: {dataset_path}")

    emit(payload, as_json, render)


@study_app.command("sweep")
def sweep_command(
    case: CaseOption = "alumina-pmma",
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
    c = resolve_case(case, set_)
    _check_common(method, workers)
    grid = studies.parse_vary(vary or [])
    for key, values in grid.items():  # validate every value before any work
        for v in values:
            c.with_overrides({key: v})
    s = studies.check_seed(c.uncertainty.seed if seed is None else seed)
    samples = studies.sweep_samples(grid, seed=s)
    folder, result = _execute("sweep", method, c, samples, out, scheduler, workers, fresh,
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
    c = resolve_case(case, set_)
    _check_common(method, workers)
    if not 0 < probability < 1:
        raise InputError(f"must lie in (0, 1), got {probability:g}", field="--probability")
    if not 0 < confidence < 1:
        raise InputError(f"must lie in (0, 1), got {confidence:g}", field="--confidence")
    s = studies.check_seed(c.uncertainty.seed if seed is None else seed)
    sample_list = studies.montecarlo_samples(c, samples, s)
    folder, result = _execute("montecarlo", method, c, sample_list, out, scheduler, workers,
                              fresh, as_json, s)
    force = result.column("force")
    stats = {name: studies.summary(result.column(name)) for name in result.output_names}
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
    c = resolve_case(case, set_)
    _check_common(method, workers)
    s = studies.check_seed(c.uncertainty.seed if seed is None else seed)
    problem, sample_list = studies.sobol_samples(c, samples, s)
    folder, result = _execute("sobol", method, c, sample_list, out, scheduler, workers, fresh,
                              as_json, s, extra={"problem": problem})
    indices = studies.sobol_indices(problem, result.column("force"), seed=s)
    lines = [f"{k}: S1 = {v['S1']:.3f} +- {v['S1_conf']:.3f}, ST = {v['ST']:.3f} +- "
             f"{v['ST_conf']:.3f}" for k, v in indices.items()]
    _finish(folder, result, {"sobol": indices, "problem": problem}, as_json, lines)
