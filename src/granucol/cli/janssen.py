"""``granucol janssen``, ``granucol mobilize`` and ``granucol design-spring``."""

from __future__ import annotations

import math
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
    quantity_option,
    resolve_case,
    wall_regime,
    warn,
)
from granucol.errors import InputError

# numpy, the analyses and granucol.io are imported in the commands: ``granucol --help``
# registers every command and must not pay for them

PointsOption = Annotated[int, typer.Option("--points", help="Number of depth points.")]


def _points(points: int) -> int:
    if points < 2:
        raise InputError(f"must be >= 2, got {points}", field="--points")
    if points > 1_000_000:
        raise InputError(f"must be <= 1000000, got {points}", field="--points")
    return points


@app.command("janssen")
def janssen_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    depth: Annotated[
        str | None, typer.Option("--depth", help="Deepest point, units allowed (default: L).")
    ] = None,
    points: PointsOption = 101,
) -> None:
    """Janssen stresses along the depth (eqs 2.12-2.14, Fig 2.9)."""
    import numpy as np

    from granucol import janssen

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    z_max = quantity_option(depth, "length", "--depth")
    if z_max is None:
        z_max = c.column.length
    if not z_max > 0:
        raise InputError(f"must be > 0, got {z_max:g} mm", field="--depth")
    z = np.linspace(0.0, z_max, _points(points))
    values = janssen.profile_values(c, z)  # the Dataset (xarray) only for --out
    payload = {
        "z": z,
        "sigma_z": values["sigma_z"],
        "sigma_r": values["sigma_r"],
        "tau_w": values["tau_w"],
        "K": values["K"],
        "mu": c.wall.mu,
        **wall_regime(c),
        "units": {"z": "mm", "stress": "MPa"},
        "sign_convention": "compression-positive",
    }

    if outputs.enabled:
        _write_janssen_outputs(outputs, c, janssen.profile(c, z))

    def render() -> None:
        con = console()
        con.print(f"Janssen column '{c.name}': K = {values['K']:.4f}, mu = {c.wall.mu:g}, "
                  f"R = {c.column.radius:g} mm, sigma_0 = {c.loading.surcharge:g} MPa")
        con.print(f"{'z [mm]':>10} {'sigma_z':>12} {'sigma_r':>12} {'tau_w':>12}  [MPa]")
        step = max(1, len(z) // 10)
        for i in list(range(0, len(z), step)) + ([len(z) - 1] if (len(z) - 1) % step else []):
            con.print(f"{z[i]:10.3f} {payload['sigma_z'][i]:12.6g} {payload['sigma_r'][i]:12.6g} "
                      f"{payload['tau_w'][i]:12.6g}")
        print_written(outputs)

    emit(payload, as_json, render)


def _write_janssen_outputs(outputs: Outputs, c, ds) -> None:
    from granucol.io import save_figure, write_csv, write_netcdf
    from granucol.plots import janssen as jplots

    outputs.write("janssen_profile.csv", lambda p: write_csv(p, {
        "z_mm": ds["z"].values, "sigma_z_MPa": ds["sigma_z"].values,
        "sigma_r_MPa": ds["sigma_r"].values, "tau_w_MPa": ds["tau_w"].values}))
    outputs.write("janssen_profile.nc", lambda p: write_netcdf(p, ds))
    outputs.write("fig2_9_janssen_stresses.png",
                  lambda p: save_figure(p, jplots.stress_profile(ds)))


def _short_spring(force: float, design, compressed: float) -> list[str]:
    """The warning for a ``--spring-force`` below the required force (or below the force
    with the safety factor): the length it keeps at ``--min-stress`` is shorter than L."""
    if force >= design.force:
        return []
    kept = (f"it keeps sigma_z >= {design.min_stress:g} MPa over {compressed:.6g} mm of "
            f"L = {design.length:g} mm")
    if force < design.force_required:
        return [f"--spring-force {force:g} N is below the required {design.force_required:.6g} N"
                f" ({kept})"]
    return [f"--spring-force {force:g} N is below the {design.force:.6g} N of safety factor "
            f"{design.safety_factor:g} (required {design.force_required:.6g} N; with the factor "
            f"{kept})"]


@app.command("design-spring")
def design_spring_command(
    case: CaseOption = DEFAULT_CASE,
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
    import numpy as np

    from granucol import janssen
    from granucol.io import write_csv, write_json

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    sigma_min = quantity_option(min_stress, "stress", "--min-stress")
    assert sigma_min is not None
    if not math.isfinite(safety_factor):
        raise InputError("must be finite", field="--safety-factor")
    column = janssen.column_from_case(c)
    with option_names({"min_stress": "--min-stress", "safety_factor": "--safety-factor"}):
        design = column.spring_design(sigma_min, c.column.length, safety_factor)
    warnings: list[str] = []  # also on stderr, each as it arises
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
        **wall_regime(c, warnings),
        "units": {"stress": "MPa", "force": "N", "length": "mm"},
    }
    if spring_force is not None:
        force = quantity_option(spring_force, "force", "--spring-force")
        assert force is not None
        if not (force >= 0 and math.isfinite(force)):
            raise InputError(f"must be finite and >= 0, got {force:g} N", field="--spring-force")
        payload["spring_force"] = force
        payload["compressed_length"] = column.compressed_length(
            force / safety_factor / column.area, sigma_min)
        for message in _short_spring(force, design, payload["compressed_length"]):
            warn(message)
            warnings.append(message)
    payload["warnings"] = warnings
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
            kept = payload["compressed_length"]
            short = " (short of L)" if kept < design.length else ""
            con.print(f"  a {payload['spring_force']:g} N spring keeps {kept:.6g} mm "
                      f"compressed{short}")
        print_written(outputs)

    emit(payload, as_json, render)
