"""``granucol janssen``, ``granucol mobilize`` and ``granucol design-spring``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from granucol import janssen, mobilization
from granucol.cli import app
from granucol.cli.common import (
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    quantity_option,
    resolve_case,
)
from granucol.errors import InputError
from granucol.io import save_figure, write_csv, write_json, write_netcdf

PointsOption = Annotated[int, typer.Option("--points", help="Number of depth points.")]


def _points(points: int) -> int:
    if points < 2:
        raise InputError(f"must be >= 2, got {points}", field="--points")
    if points > 1_000_000:
        raise InputError(f"must be <= 1000000, got {points}", field="--points")
    return points


@app.command("janssen")
def janssen_command(
    case: CaseOption = "alumina-pmma",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    depth: Annotated[
        str | None, typer.Option("--depth", help="Deepest point, units allowed (default: L).")
    ] = None,
    points: PointsOption = 101,
) -> None:
    """Janssen stresses along the depth (eqs 2.12-2.14, Fig 2.9)."""
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    z_max = quantity_option(depth, "length", "--depth")
    if z_max is None:
        z_max = c.column.length
    if not z_max > 0:
        raise InputError(f"must be > 0, got {z_max:g} mm", field="--depth")
    z = np.linspace(0.0, z_max, _points(points))
    ds = janssen.profile(c, z)
    payload = {
        "z": z,
        "sigma_z": ds["sigma_z"].values,
        "sigma_r": ds["sigma_r"].values,
        "tau_w": ds["tau_w"].values,
        "K": ds.attrs["K"],
        "mu": c.wall.mu,
        "units": {"z": "mm", "stress": "MPa"},
        "sign_convention": "compression-positive",
    }

    if outputs.enabled:
        _write_janssen_outputs(outputs, c, ds)

    def render() -> None:
        con = console()
        con.print(f"Janssen column '{c.name}': K = {ds.attrs['K']:.4f}, mu = {c.wall.mu:g}, "
                  f"R = {c.column.radius:g} mm, sigma_0 = {c.loading.surcharge:g} MPa")
        con.print(f"{'z [mm]':>10} {'sigma_z':>12} {'sigma_r':>12} {'tau_w':>12}  [MPa]")
        step = max(1, len(z) // 10)
        for i in list(range(0, len(z), step)) + ([len(z) - 1] if (len(z) - 1) % step else []):
            con.print(f"{z[i]:10.3f} {payload['sigma_z'][i]:12.6g} {payload['sigma_r'][i]:12.6g} "
                      f"{payload['tau_w'][i]:12.6g}")
        _print_written(outputs)

    emit(payload, as_json, render)


def _write_janssen_outputs(outputs: Outputs, c, ds) -> None:
    from granucol.plots import janssen as jplots

    outputs.write("janssen_profile.csv", lambda p: write_csv(p, {
        "z_mm": ds["z"].values, "sigma_z_MPa": ds["sigma_z"].values,
        "sigma_r_MPa": ds["sigma_r"].values, "tau_w_MPa": ds["tau_w"].values}))
    outputs.write("janssen_profile.nc", lambda p: write_netcdf(p, ds))
    outputs.write("fig2_9_janssen_stresses.png",
                  lambda p: save_figure(p, jplots.stress_profile(ds)))


def _print_written(outputs: Outputs) -> None:
    if outputs.written:
        console().print("wrote: " + ", ".join(str(p) for p in outputs.written))


def _range(text: str | None, name: str, dimension: str) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = [p for p in text.split(",") if p.strip()]
    if len(parts) != 2:
        raise InputError(f"expected LOW,HIGH, got {text!r}", field=name)
    values = tuple(quantity_option(p, dimension, name) for p in parts)
    return (float(values[0]), float(values[1]))  # type: ignore[arg-type]


def janssen_studies(c, supports=None, lengths=None):
    """Janssen lines of Figs 6.20 (vs support) and 6.21 (vs length)."""
    column = janssen.column_from_case(c)
    supports = np.linspace(0.0, max(0.012, 1.2 * c.loading.support), 13) if supports is None \
        else np.asarray(supports)
    lengths = np.linspace(0.0, max(225.0, c.column.length), 46) if lengths is None \
        else np.asarray(lengths)
    vs_support = np.array([column.mobilization_stress(s, c.column.length, c.loading.direction)
                           for s in supports])
    vs_length = np.array([column.mobilization_stress(c.loading.support, L, c.loading.direction)
                          for L in lengths])
    return supports, vs_support, lengths, vs_length


mobilize_app = typer.Typer(
    help="The mobilization force of a column held by wall friction.",
    invoke_without_command=True,
)
app.add_typer(mobilize_app, name="mobilize")


@mobilize_app.callback()
def mobilize_command(
    ctx: typer.Context,
    case: CaseOption = "alumina-pmma",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    method: Annotated[str, typer.Option("--method", help="janssen (fem and both: issue 6).")] = (
        "janssen"
    ),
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
    """Mobilization stress and force (eq 6.7, generalized to a column with weight)."""
    if ctx.invoked_subcommand is not None:
        return
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    if method not in ("janssen",):
        raise InputError(f"must be 'janssen' (fem/both not available yet), got {method!r}",
                         field="--method")
    result = mobilization.janssen_mobilization(
        c,
        mu_range=_range(mu_range, "--mu-range", "dimensionless"),
        k_range=_range(k_range, "--k-range", "dimensionless"),
        phi_range=_range(phi_range, "--phi-range", "angle"),
    )
    if outputs.enabled:
        _write_mobilization_outputs(outputs, c, result)

    def render() -> None:
        con = console()
        con.print(f"Mobilization ({result['method']}, pushed {c.loading.direction}) of "
                  f"'{c.name}': L = {c.column.length:g} mm, support {c.loading.support:g} MPa")
        con.print(f"  sigma_load = {result['sigma_load']:.6g} MPa   "
                  f"F_mob = {result['force']:.6g} N   (K = {result['K']:.4f}, "
                  f"mu = {result['mu']:g})")
        if "bounds" in result:
            b = result["bounds"]
            con.print(f"  bounds: {b['sigma_load_min']:.6g} .. {b['sigma_load_max']:.6g} MPa "
                      f"({b['force_min']:.6g} .. {b['force_max']:.6g} N)")
        _print_written(outputs)

    emit(result, as_json, render)


def _write_mobilization_outputs(outputs: Outputs, c, result: dict) -> None:
    from granucol.plots import janssen as jplots

    supports, vs_support, lengths, vs_length = janssen_studies(c)
    outputs.write("mobilization.json", lambda p: write_json(p, result))
    outputs.write("mobilization_vs_support.csv", lambda p: write_csv(
        p, {"support_MPa": supports, "sigma_load_janssen_MPa": vs_support}))
    outputs.write("mobilization_vs_length.csv", lambda p: write_csv(
        p, {"length_mm": lengths, "sigma_load_janssen_MPa": vs_length}))
    outputs.write("fig6_20_mobilization_vs_support.png", lambda p: save_figure(
        p, jplots.mobilization_lines(supports, vs_support, "bottom support stress [MPa]",
                                     f"Mobilization stress, L = {c.column.length:g} mm")))
    outputs.write("fig6_21_mobilization_vs_length.png", lambda p: save_figure(
        p, jplots.mobilization_lines(lengths, vs_length, "column length L [mm]",
                                     f"Mobilization stress, support {c.loading.support:g} MPa")))
    ds = janssen.profile(c)
    outputs.write("fig2_9_janssen_stresses.png",
                  lambda p: save_figure(p, jplots.stress_profile(ds)))


@mobilize_app.command("fit")
def mobilize_fit_command(
    measurements: Annotated[Path, typer.Argument(help="CSV of measured mobilization tests.")],
    case: CaseOption = "alumina-pmma",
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
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    data = mobilization.read_measurements(measurements, c.column.radius)
    fit = mobilization.fit_measurements(c, data, fit_support)
    payload = {"file": str(measurements), "direction": c.loading.direction, **fit.to_dict(),
               "case_mu_K": c.wall.mu * janssen.column_from_case(c).K}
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
        outputs.write("mobilization_fit.png", lambda p: save_figure(p, figure))

    def render() -> None:
        con = console()
        e = fit.mu_K
        con.print(f"{fit.n} tests from {measurements}: effective mu K = {e.value:.4f} "
                  f"(95 % CI {e.ci95[0]:.4f} .. {e.ci95[1]:.4f}); case mu K = "
                  f"{payload['case_mu_K']:.4f}")
        if fit.support is not None:
            s = fit.support
            con.print(f"  support stress {s.value:.4g} MPa (95 % CI {s.ci95[0]:.4g} .. "
                      f"{s.ci95[1]:.4g})")
        con.print(f"  measured / case prediction = {fit.ratio_to_case:.3g}; log-residual std "
                  f"{fit.log_residual_std:.3g}")
        _print_written(outputs)

    emit(payload, as_json, render)


@app.command("design-spring")
def design_spring_command(
    case: CaseOption = "alumina-pmma",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    min_stress: Annotated[
        str, typer.Option("--min-stress", help="Least axial stress to keep everywhere (units).")
    ] = "0.010 MPa",
    safety_factor: Annotated[
        float, typer.Option("--safety-factor", help="Factor (>= 1) on the required force.")
    ] = 1.0,
    spring_force: Annotated[
        str | None,
        typer.Option("--spring-force", help="Inverse: force of a given spring (units allowed)."),
    ] = None,
) -> None:
    """Spring for a packed bed: smallest top force keeping sigma_z >= --min-stress over L."""
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    sigma_min = quantity_option(min_stress, "stress", "--min-stress")
    assert sigma_min is not None
    if not math.isfinite(safety_factor):
        raise InputError("must be finite", field="--safety-factor")
    column = janssen.column_from_case(c)
    design = column.spring_design(sigma_min, c.column.length, safety_factor)
    payload: dict = {
        "min_stress": design.min_stress,
        "safety_factor": design.safety_factor,
        "top_stress": design.top_stress,
        "force": design.force,
        "top_stress_required": design.top_stress_required,
        "force_required": design.force_required,
        "length": design.length,
        "K": column.K,
        "mu": c.wall.mu,
        "units": {"stress": "MPa", "force": "N", "length": "mm"},
    }
    if spring_force is not None:
        force = quantity_option(spring_force, "force", "--spring-force")
        assert force is not None
        if force < 0:
            raise InputError(f"must be >= 0, got {force:g} N", field="--spring-force")
        payload["spring_force"] = force
        payload["compressed_length"] = column.compressed_length(
            force / safety_factor / column.area, sigma_min)
    if outputs.enabled:
        z = np.linspace(0.0, c.column.length, 201)
        s = column.sigma_z(z, design.top_stress)
        outputs.write("spring_design.json", lambda p: write_json(p, payload))
        outputs.write("spring_design_profile.csv",
                      lambda p: write_csv(p, {"z_mm": z, "sigma_z_MPa": s}))

    def render() -> None:
        con = console()
        con.print(f"Spring for '{c.name}' (L = {c.column.length:g} mm, R = {c.column.radius:g} mm)"
                  f": keep sigma_z >= {sigma_min:g} MPa")
        con.print(f"  required top stress {design.top_stress_required:.6g} MPa "
                  f"= {design.force_required:.6g} N")
        con.print(f"  with safety factor {safety_factor:g}: {design.top_stress:.6g} MPa "
                  f"= {design.force:.6g} N")
        if "compressed_length" in payload:
            con.print(f"  a {payload['spring_force']:g} N spring keeps "
                      f"{payload['compressed_length']:.6g} mm compressed")
        _print_written(outputs)

    emit(payload, as_json, render)
