"""``granucol dem triaxial``: the friction angle of the case's grains, and the particle
friction that gives the case's ``material.phi`` (``--calibrate``)."""

from __future__ import annotations

from typing import Annotated

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    print_written,
    progress,
    quantity_option,
    resolve_case,
)
from granucol.errors import InputError


def _settings(
    grains: int,
    confining: str | None,
    inertial: float,
    max_strain: float,
    preparation: float | None,
):
    from granucol.dem.triaxial_test import CONFINING, TriaxialSettings

    if not 50 <= grains <= 20_000:
        raise InputError(f"must lie in [50, 20000], got {grains}", field="--grains")
    p0 = quantity_option(confining, "stress", "--confining")
    p0 = CONFINING if p0 is None else p0
    if not 1e-6 <= p0 <= 100.0:
        raise InputError(f"must lie in [1e-6, 100] MPa, got {p0:g}", field="--confining")
    if not 1e-5 <= inertial <= 1e-2:
        raise InputError(f"must lie in [1e-5, 1e-2], got {inertial:g}", field="--inertial-number")
    if not 0.01 <= max_strain <= 0.6:
        raise InputError(f"must lie in [0.01, 0.6], got {max_strain:g}", field="--max-strain")
    if preparation is not None and not 0 <= preparation <= 2:
        raise InputError(f"must lie in [0, 2], got {preparation:g}", field="--preparation-friction")
    return TriaxialSettings(
        grains=grains,
        confining=p0,
        inertial=inertial,
        max_strain=max_strain,
        preparation_friction=preparation,
    )


class _Bar:
    def __init__(self, bar, label: str):
        self.bar, self.label = bar, label
        self.task = bar.add_task(label, total=None)

    def __call__(self, info: dict) -> None:
        text = (
            f"isotropic, p = {info['p']:.3g} MPa, solid fraction {info['solid_fraction']:.3f}"
            if info["stage"] == "isotropic"
            else f"axial strain {info['strain']:.3f}, phi = {info['phi']:.1f} deg"
        )
        self.bar.update(self.task, advance=1, description=f"{self.label}: {text}")


def triaxial_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    grains: Annotated[int, typer.Option("--grains", help="Grains in the periodic cube.")] = 500,
    confining: Annotated[
        str | None,
        typer.Option("--confining", help="Confining stress, e.g. '0.05 MPa' (default 0.05 MPa)."),
    ] = None,
    inertial: Annotated[
        float, typer.Option("--inertial-number", help="Inertial number of the axial compression.")
    ] = 1e-3,
    max_strain: Annotated[
        float, typer.Option("--max-strain", help="Axial (true) strain the test runs to.")
    ] = 0.25,
    preparation: Annotated[
        float | None,
        typer.Option(
            "--preparation-friction",
            help="Particle friction during the isotropic compression "
            "(default: the test's; 0 gives the densest sample).",
        ),
    ] = None,
    calibrate: Annotated[
        bool,
        typer.Option(
            "--calibrate",
            help="Find the particle friction in [0.1, 1] whose phi_peak equals "
            "material.phi (regula falsi on a few tests).",
        ),
    ] = False,
    calibrate_rolling: Annotated[
        bool,
        typer.Option(
            "--calibrate-rolling",
            help="Find the rolling resistance dem.rolling_friction in [0, 0.6] (at the "
            "case's particle friction) whose phi_peak equals material.phi: what spheres "
            "need where the particle friction alone cannot reach it.",
        ),
    ] = False,
    tolerance: Annotated[
        float, typer.Option("--tolerance", help="Calibration tolerance on phi_peak (deg).")
    ] = 0.5,
) -> None:
    """DEM triaxial test of the case's grains: isotropic compression to the confining stress,
    then axial compression at constant lateral stress; phi_peak and phi_cs."""
    from granucol.dem.engine import load_lammps
    from granucol.io import write_json

    c = resolve_case(case, set_)
    settings = _settings(grains, confining, inertial, max_strain, preparation)
    if not 0.01 <= tolerance <= 5:
        raise InputError(f"must lie in [0.01, 5] deg, got {tolerance:g}", field="--tolerance")
    if calibrate and calibrate_rolling:
        raise InputError("give --calibrate or --calibrate-rolling, not both",
                         field="--calibrate-rolling")
    knob = "rolling_friction" if calibrate_rolling else "particle_friction"
    calibrate = calibrate or calibrate_rolling
    load_lammps()  # exit 2 with the install line before --out is touched
    outputs = Outputs(out)
    with progress(disable=as_json) as bar:
        on_block = _Bar(bar, "DEM triaxial")
        if calibrate:
            from granucol.dem.triaxial_calibration import calibrate as run_calibration

            payload = run_calibration(c, settings, tolerance=tolerance, on_block=on_block,
                                      knob=knob).to_dict()
        else:
            from granucol.dem.triaxial_test import triaxial_case

            payload = triaxial_case(c, settings, on_block=on_block).to_dict()
    name = "dem-triaxial-calibration.json" if calibrate else "dem-triaxial.json"
    if outputs.enabled:
        outputs.write(name, lambda path: write_json(path, payload))
    render = _render_calibration if calibrate else _render_test
    emit(payload, as_json, lambda: render(payload, c.name, outputs))


def _render_test(d: dict, case_name: str, outputs: Outputs) -> None:
    con = console()
    iso = d["isotropic"]
    con.print(
        f"DEM triaxial test of '{case_name}': {d['grains']} grains (d = "
        f"{d['diameter']:g} mm +- {100 * d['spread']:g} %), periodic cube of "
        f"{d['side_over_d']:.1f} d, particle friction {d['particle_friction']:g} "
        f"(preparation {d['preparation_friction']:g})"
    )
    con.print(
        f"  isotropic at {d['confining']:g} MPa: p = {iso['p']:.4g} MPa (from the "
        f"overlaps {iso['p_geometry']:.4g}), solid fraction {iso['solid_fraction']:.3f}, "
        f"coordination {iso['coordination_number']:.2f}"
    )
    con.print(
        f"  phi_peak = {d['phi_peak']:.2f} deg at axial strain "
        f"{d['strain_at_peak']:.3f}; phi_cs = {d['phi_cs']:.2f} deg (dilatancy "
        f"{d['dilatancy_cs']:+.3f} at the end)"
    )
    con.print(
        f"  inertial number {d['inertial_number']:.1e}, lateral stress within "
        f"{100 * d['lateral_stress_error']:.1f} %, {d['seconds']:.0f} s"
    )
    print_written(outputs)


def _render_calibration(d: dict, case_name: str, outputs: Outputs) -> None:
    con = console()
    knob = d.get("knob", "particle_friction")
    name = "particle friction" if knob == "particle_friction" else "rolling resistance"
    con.print(
        f"DEM triaxial calibration of '{case_name}' ({name}): target phi_peak = "
        f"{d['target_phi']:g} deg +- {d['tolerance']:g}"
    )
    con.print(f"{'mu_p':>8} {'mu_r':>6} {'phi_peak':>9} {'phi_cs':>8} {'fraction':>9}")
    for run in d["runs"]:
        con.print(
            f"{run['particle_friction']:8.4f} {run.get('rolling_friction', 0.0):6.3f} "
            f"{run['phi_peak']:9.2f} {run['phi_cs']:8.2f} {run['solid_fraction']:9.3f}"
        )
    best = d["closest"]
    if d["converged"]:
        con.print(f"  {name} {d[knob]:.4f} (phi_peak {best['phi_peak']:.2f} deg): "
                  f"--set dem.{knob}={d[knob]:.4g}")
    elif not d["reachable"]:
        con.print(
            f"  not reachable in [{d['bracket'][0]:g}, {d['bracket'][1]:g}]: closest "
            f"phi_peak {best['phi_peak']:.2f} deg at {best[knob]:g}"
        )
    else:
        con.print(
            f"  not converged: closest phi_peak {best['phi_peak']:.2f} deg at "
            f"{best[knob]:.4f}"
        )
    print_written(outputs)


def register(app: typer.Typer) -> None:
    app.command("triaxial")(triaxial_command)
