"""``granucol mobilize``: the mobilization force by Janssen and by FEM, studies and fits."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Annotated

import typer

from granucol.cli.application import app
from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    option_names,
    print_written,
    progress,
    quantity_option,
    resolve_case,
    study_progress,
    wall_regime,
    warn,
)
from granucol.errors import InputError

mobilize_app = typer.Typer(
    help="The mobilization force of a column held by wall friction.",
    invoke_without_command=True,
)
app.add_typer(mobilize_app, name="mobilize")

METHODS = ("janssen", "fem", "both", "fourier-bessel")
ControlOption = Annotated[
    str, typer.Option("--control", help="FEM: displacement (platen) or force (bisection).")
]
ContactOption = Annotated[str, typer.Option("--contact", help="FEM wall contact: exact|penalty.")]
ToleranceOption = Annotated[
    float, typer.Option("--tolerance", help="FEM: relative width of the onset bracket.")
]


def _range(text: str | None, name: str, dimension: str) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = [p for p in text.split(",") if p.strip()]
    # each part first, so that "--k-range a" says that 'a' is not a number
    values = [float(quantity_option(p, dimension, name)) for p in parts[:4]]  # type: ignore[arg-type]
    if len(parts) != 2:
        raise InputError(f"expected LOW,HIGH (two numbers, decimal points), got {text!r}",
                         field=name)
    low, high = values
    if low > high:
        raise InputError(f"LOW must not exceed HIGH, got {text!r}", field=name)
    if dimension == "angle" and not (0.0 <= low and high < 90.0):
        raise InputError(f"angles must lie in [0, 90) deg, got {text!r}", field=name)
    if dimension != "angle" and low < 0:
        raise InputError(f"must be >= 0, got {text!r}", field=name)
    return (low, high)


#: parameters of mobilization.janssen_mobilization and janssen.mobilization_bounds
RANGE_FLAGS = {"mu_range": "--mu-range", "k_range": "--k-range", "K_range": "--k-range",
               "phi_range": "--phi-range", "phi_range_rad": "--phi-range"}


#: parameters of mobilization.fem_mobilization (and of the load history it hands over to)
FEM_FLAGS = {"control": "--control", "contact": "--contact", "tolerance": "--tolerance"}


def _check_fem_options(control: str, contact: str, tolerance: float) -> None:
    if control not in ("displacement", "force"):
        raise InputError(f"must be displacement or force, got {control!r}", field="--control")
    if contact not in ("exact", "penalty"):
        raise InputError(f"must be exact or penalty, got {contact!r}", field="--contact")
    if not 0 < tolerance < 0.1:
        raise InputError(f"must lie in (0, 0.1), got {tolerance:g}", field="--tolerance")


def run_fem(c, control: str, contact: str, tolerance: float, as_json: bool):
    from granucol import mobilization

    with progress(disable=as_json) as bar:
        task = bar.add_task("FEM mobilization", total=None)

        def on_step(step) -> None:
            bar.update(task, advance=1,
                       description=f"FEM mobilization: F = {step.loaded_force:.4g} N, "
                                   f"slip {100 * step.slip_fraction:.0f} %")

        with option_names(FEM_FLAGS):  # the library names its parameters
            return mobilization.fem_mobilization(c, control=control, contact=contact,
                                                 tolerance=tolerance, on_step=on_step)


@mobilize_app.callback()
def mobilize_command(
    ctx: typer.Context,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    method: Annotated[
        str, typer.Option("--method", help="janssen | fem | both | fourier-bessel")
    ] = "both",
    control: ControlOption = "displacement",
    contact: ContactOption = "exact",
    tolerance: ToleranceOption = 1e-4,
    mu_range: Annotated[
        str | None, typer.Option("--mu-range", help="LOW,HIGH wall friction for bounds.")
    ] = None,
    k_range: Annotated[
        str | None, typer.Option("--k-range", help="LOW,HIGH lateral stress ratio for bounds.")
    ] = None,
    phi_range: Annotated[
        str | None, typer.Option("--phi-range", help="LOW,HIGH friction angle (with a K rule).")
    ] = None,
) -> None:
    """Mobilization stress and force: Janssen (eq 6.7 generalized) and FEM (Figs 6.16-6.21)."""
    from granucol import mobilization
    from granucol.constitutive.k0_nc import calibration_fields
    from granucol.io import hold_folder

    if ctx.invoked_subcommand is not None:
        return
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    if method not in METHODS:
        raise InputError(f"must be one of {', '.join(METHODS)}, got {method!r}",
                         field="--method")
    _check_fem_options(control, contact, tolerance)
    ranges = _bounds_ranges(method, mu_range, k_range, phi_range)
    # the run holds --out: a second run into the same folder exits 2 naming this one
    with hold_folder(out) if out is not None else contextlib.nullcontext():
        results: dict = {}
        if method in ("janssen", "both"):
            with option_names(RANGE_FLAGS):  # the library names its parameters
                results["janssen"] = mobilization.janssen_mobilization(c, **ranges).to_dict()
        if method == "fourier-bessel":
            results["fourier-bessel"] = mobilization.fourier_bessel_mobilization(c).to_dict()
        fem_result = None
        if method in ("fem", "both"):
            fem_result = run_fem(c, control, contact, tolerance, as_json)
            results["fem"] = {**fem_result.to_dict(), **calibration_fields(c)}  # k0_nc's R
            if getattr(fem_result, "held", True) is False:  # a load history: a physical answer
                warn(f"{fem_result.message}; sigma_load = 0")
        regime = wall_regime(c)  # mu > tan(phi): warns on stderr; the JSON says which regime
        for r in results.values():
            r.update(regime)
        payload = results if method == "both" else next(iter(results.values()))

        if outputs.enabled:
            _write_outputs(outputs, c, results, fem_result)
    emit(payload, as_json, lambda: _render(c, results, outputs))


def _bounds_ranges(method: str, mu_range: str | None, k_range: str | None,
                   phi_range: str | None) -> dict[str, tuple[float, float] | None]:
    """The --mu-range, --k-range and --phi-range bounds (a Janssen result only)."""
    ranges = {"mu_range": _range(mu_range, "--mu-range", "dimensionless"),
              "k_range": _range(k_range, "--k-range", "dimensionless"),
              "phi_range": _range(phi_range, "--phi-range", "angle")}
    if method not in ("janssen", "both") and any(ranges.values()):
        raise InputError("bounds are a Janssen result: use --method janssen or both",
                         field="--mu-range" if mu_range else ("--k-range" if k_range
                                                               else "--phi-range"))
    return ranges


def _render(c, results: dict, outputs: Outputs) -> None:
    """The single run's lines on the terminal (without --json)."""
    con = console()
    con.print(f"Mobilization of '{c.name}' (pushed {c.loading.direction}): "
              f"L = {c.column.length:g} mm, R = {c.column.radius:g} mm, "
              f"support {c.loading.support:g} MPa")
    for name, r in results.items():
        extra = ""
        if name == "fem":
            extra = (f"  [{r['material']}, mesh {r['mesh'][0]} x {r['mesh'][1]}, "
                     f"{r['control']} control, force balance {r['force_balance_error']:.1e},"
                     f" {r['steps']} increments, {r['newton_iterations']} Newton iterations, "
                     f"{r['seconds']:.1f} s]")
        con.print(f"  {name:>14}: sigma_load = {r['sigma_load']:.6g} MPa, "
                  f"F_mob = {r['force']:.6g} N{extra}")
        if r.get("held") is False and r.get("reason"):  # Janssen with a free bottom
            con.print(f"  {'':>14}  not held: {r['reason']}")
        for row in r.get("history", []):  # a load history (granucol.mobilization.history)
            con.print(f"  {row['stage']:>14}: top {row['top_stress']:.4g} MPa, bottom "
                      f"{row['bottom_reaction']:.4g} N, wall normal "
                      f"{row['wall_normal_force']:.4g} N, friction "
                      f"{row['wall_friction_force']:.4g} N"
                      + ("" if row["held"] else "  (not held)"))
        if "bounds" in r:
            b = r["bounds"]
            con.print(f"  {'bounds':>14}: {b['sigma_load_min']:.6g} .. "
                      f"{b['sigma_load_max']:.6g} MPa ({b['force_min']:.6g} .. "
                      f"{b['force_max']:.6g} N)")
    print_written(outputs)


def _write_outputs(outputs: Outputs, c, results: dict, fem_result) -> None:
    from granucol import figure_data, janssen, mobilization
    from granucol.io import save_figure, write_csv, write_json
    from granucol.plots import janssen as jplots
    from granucol.plots import mobilization as mplots

    figures = {}
    supports, vs_support, lengths, vs_length = mobilization.janssen_curves(c)
    figures["fig6_20_mobilization_vs_support.png"] = jplots.mobilization_lines(
        supports, vs_support, "bottom support stress [MPa]",
        f"Mobilization stress, L = {c.column.length:g} mm")
    figures["fig6_21_mobilization_vs_length.png"] = jplots.mobilization_lines(
        lengths, vs_length, "column length L [mm]",
        f"Mobilization stress, support {c.loading.support:g} MPa")
    figures["fig2_9_janssen_stresses.png"] = jplots.stress_profile(janssen.profile(c))
    if fem_result is not None and getattr(fem_result, "held", True):
        figures.update(mplots.fem_figures(fem_result, figure_data.janssen_reference(c)))
    outputs.write("mobilization.json", lambda p: write_json(p, results))
    outputs.write("mobilization_vs_support.csv", lambda p: write_csv(
        p, {"support_MPa": supports, "sigma_load_janssen_MPa": vs_support}))
    outputs.write("mobilization_vs_length.csv", lambda p: write_csv(
        p, {"length_mm": lengths, "sigma_load_janssen_MPa": vs_length}))
    if fem_result is not None:
        curve = fem_result.curve()
        outputs.write("mobilization_fem_curve.csv", lambda p: write_csv(p, {
            "top_displacement_mm": curve["top_displacement"],
            "bottom_displacement_mm": curve["bottom_displacement"],
            "top_force_N": curve["top_force"], "bottom_force_N": curve["bottom_force"],
            "loading_force_N": curve["loading_force"]}))
    try:
        for name, figure in figures.items():
            outputs.write(name, lambda p, f=figure: save_figure(p, f))
    finally:
        _close(figures.values())


def _close(figures) -> None:
    """Close written figures: pyplot keeps every open one (a session running many commands
    in-process, such as the tests, would accumulate them)."""
    from granucol.plots import pyplot

    for figure in figures:
        pyplot().close(figure)


@mobilize_app.command("study")
def mobilize_study_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    vary: Annotated[
        list[str] | None,
        typer.Option("--vary", help="key=v1,v2,... (repeatable; the grid is the product)."),
    ] = None,
    method: Annotated[str, typer.Option("--method", help="fem | janssen")] = "fem",
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Dask scheduler address, 'inline', 'processes' "
                     "or 'distributed' (see granucol study sweep --help)."),
    ] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="Computing processes.")] = None,
    measurements: Annotated[
        Path | None,
        typer.Option("--measurements", help="CSV of measured tests to overlay (see docs)."),
    ] = None,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Ignore finished samples stored in --out (no resume).")
    ] = False,
) -> None:
    """Mobilization over a grid of case keys (Figs 6.20, 6.21), FEM with the Janssen lines."""
    from granucol import mobilization, studies
    from granucol.cli.study import check_folder, option_names, warn
    from granucol.io import hold_folder

    c = resolve_case(case, set_)
    with option_names():
        studies.method_function(method)
    if method not in ("fem", "janssen"):
        raise InputError(f"must be fem or janssen, got {method!r}", field="--method")
    if workers is not None and workers < 1:
        raise InputError(f"must be >= 1, got {workers}", field="--workers")
    with option_names():
        grid = studies.parse_vary(vary or ["loading.support=0.002,0.006,0.010"])
    for key, values in grid.items():
        for v in values:
            c.with_overrides({key: v})
    folder = check_folder(out or Path("granucol-mobilization-study"))
    data = (mobilization.read_measurements(measurements, c.column.radius)
            if measurements is not None else None)
    samples = studies.sweep_samples(grid, seed=c.uncertainty.seed)
    with hold_folder(folder):  # a second run into this folder exits 2 naming this one
        with progress(disable=as_json, forks=True) as bar, option_names():
            task = bar.add_task(f"mobilization study ({method})", total=len(samples))
            result = studies.run_study(
                "sweep", method, c, samples, store=folder / f"samples-mobilize-{method}",
                scheduler=scheduler, workers=workers, seed=c.uncertainty.seed,
                extra={"vary": grid}, fresh=fresh, on_warning=warn,
                on_progress=study_progress(bar, task))
        _finish_mobilize_study(c, method, grid, result, data, folder, as_json)


def _finish_mobilize_study(c, method, grid, result, data, folder, as_json) -> None:
    """The Janssen lines, the dataset, the table and the figures of a mobilization study."""
    import numpy as np

    from granucol import mobilization, studies
    from granucol.cli.study import executor_line, failure_lines
    from granucol.io import save_figure, write_netcdf

    samples = result.samples

    janssen_rows = []
    for s in samples:
        try:
            janssen_rows.append(
                mobilization.janssen_mobilization(c.with_overrides(s.overrides)).sigma_load)
        except InputError:  # e.g. an overflowing exponent: no Janssen value for this sample
            janssen_rows.append(math.nan)
    # compute everything first; the files are written at the end, each atomically
    ds = result.to_dataset()
    ds["sigma_load_janssen"] = ("sample", np.asarray(janssen_rows, dtype=float),
                                {"units": "MPa"})
    from granucol.plots import mobilization as mplots

    figures = {}
    for key in grid:
        measured = None
        if data is not None and key == "column.length":
            measured = (data.length, data.sigma_load)
        elif data is not None and key == "loading.support" and data.support is not None:
            measured = (data.support, data.sigma_load)
        figures[f"mobilization_study_{key.replace('.', '_')}.png"] = mplots.study_lines(
            ds, key, grid, measured, measured_label=None if data is None else data.label)
    rows = result.rows()
    for row, j in zip(rows, janssen_rows, strict=True):
        row["sigma_load_janssen"] = j if math.isfinite(j) else None
    dataset_path = folder / f"mobilization_study_{method}.nc"
    csv_path = folder / f"mobilization_study_{method}.csv"
    payload = {"results": rows, "dataset": str(dataset_path), "csv": str(csv_path),
               "executor": result.executor,
               "executor_reason": getattr(result, "executor_reason", "")}
    write_netcdf(dataset_path, ds)
    studies.write_csv_table(csv_path, result, {"sigma_load_janssen": janssen_rows})
    try:
        for name, figure in figures.items():
            save_figure(folder / name, figure)
    finally:
        _close(figures.values())

    def render() -> None:
        con = console()
        failed = result.failures()
        con.print(f"mobilization study ({method}) of '{c.name}': {len(rows)} samples"
                  + (f", {len(failed)} failed" if failed else ""))
        for s, row in zip(samples, rows, strict=True):
            values = ", ".join(f"{k} = {v:g}" if isinstance(v, int | float) else f"{k} = {v}"
                               for k, v in s.overrides.items())
            value, j = row.get("sigma_load"), row["sigma_load_janssen"]
            text = (f"sigma_load = {value:.5g} MPa" if row["ok"] and value is not None
                    else "failed")
            con.print(f"  {values}: {text} (Janssen "
                      f"{'undefined' if j is None else format(j, '.5g')})")
        for line in failure_lines(result):
            con.print("  " + line)
        con.print(f"  dataset: {dataset_path}, table: {csv_path}")
        con.print(f"  {executor_line(result)}")

    emit(payload, as_json, render)


@mobilize_app.command("fit")
def mobilize_fit_command(
    measurements: Annotated[Path, typer.Argument(help="CSV of measured mobilization tests.")],
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    fit_support: Annotated[
        bool | None,
        typer.Option("--fit-support/--known-support",
                     help="Fit one common support stress (default: only when the file has none)."),
    ] = None,
) -> None:
    """Fit the effective mu K (and support) to measured mobilization stresses."""
    import numpy as np

    from granucol import janssen, mobilization
    from granucol.io import save_figure, write_json

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    data = mobilization.read_measurements(measurements, c.column.radius)
    with option_names({"fit_support": "--known-support"}):
        fit = mobilization.fit_measurements(c, data, fit_support)
    payload = {"file": str(measurements), "direction": c.loading.direction, **fit.to_dict(),
               "case_mu_K": c.wall.mu * janssen.column_from_case(c).K,
               "synthetic": data.synthetic}
    if outputs.enabled:
        from granucol.plots import mobilization as mplots

        lengths = np.linspace(0.0, 1.1 * float(data.length.max()), 100)
        column = janssen.column_from_case(c)
        support = fit.support.value if fit.support is not None else float(
            np.median(data.support))
        case_curve = [column.mobilization_stress(support, x, c.loading.direction)
                      for x in lengths]
        fitted = janssen.JanssenColumn(c.column.radius, fit.mu_K.value, 1.0,
                                       c.material.unit_weight)
        fit_curve = [fitted.mobilization_stress(support, x, c.loading.direction)
                     for x in lengths]
        figure = mplots.measurements_vs_length(data, fit, case_curve, fit_curve, lengths,
                                               support)
        outputs.write("mobilization_fit.json", lambda p: write_json(p, payload))
        try:
            outputs.write("mobilization_fit.png", lambda p: save_figure(p, figure))
        finally:
            _close([figure])

    def render() -> None:
        con = console()
        e = fit.mu_K
        con.print(f"{fit.n} {'synthetic ' if data.synthetic else ''}tests from "
                  f"{measurements}: effective mu K = {e.value:.4f} "
                  f"(95 % CI {e.ci95[0]:.4f} .. {e.ci95[1]:.4f}); case mu K = "
                  f"{payload['case_mu_K']:.4f}")
        if fit.support is not None:
            s = fit.support
            con.print(f"  support stress {s.value:.4g} MPa (95 % CI {s.ci95[0]:.4g} .. "
                      f"{s.ci95[1]:.4g})")
        con.print(f"  {data.label} / case prediction = {fit.ratio_to_case:.3g}; "
                  "log-residual std "
                  f"{fit.log_residual_std:.3g}")
        print_written(outputs)

    emit(payload, as_json, render)
