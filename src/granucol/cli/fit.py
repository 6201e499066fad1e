"""``granucol fit ...``: material parameters from laboratory files (thesis chapter 4)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from granucol.choices import DP_MATCHINGS, one_of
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
)
from granucol.errors import InputError

fit_app = typer.Typer(
    help="Fit material parameters to lab data (CSV formats: docs/identification.md).",
    no_args_is_help=True,
)
app.add_typer(fit_app, name="fit")

#: parameters of granucol.identification shown as the options that set them
FIT_FLAGS = {"phi_deg": "--phi", "cohesion": "--cohesion", "matching": "--matching",
             "volume": "--volume", "cap_from": "--cap-from", "calibrate": "--calibrate-cap",
             "folder": "DIR"}

FileArg = Annotated[Path, typer.Argument(help="CSV file (format: docs/identification.md).")]
MatchingOption = Annotated[
    str | None,
    typer.Option("--matching", help=f"Drucker-Prager matching: {one_of(DP_MATCHINGS)} "
                 "(default: the case's material.dp_matching)."),
]
ReversalOption = Annotated[
    float,
    typer.Option("--reversal", help="Stress drop (fraction of the range) that starts an "
                 "unloading branch."),
]


def _finish(
    outputs: Outputs,
    stem: str,
    payload: dict[str, Any],
    figures: dict[str, Callable[[], Any]],
    as_json: bool,
    lines: list[str],
) -> None:
    """Write JSON and figures (last), then print."""
    from granucol.io import save_figure, write_json

    if outputs.enabled:
        # every figure is drawn before the first file is written: a plotting error leaves
        # no partial output (the plot functions select the Agg backend)
        from granucol.plots.identification import data_source

        with data_source(payload.get("file")):  # synthetic example data are labelled so
            drawn = {name: make() for name, make in figures.items()}
        outputs.write(f"{stem}.json", lambda p: write_json(p, payload))
        for name, fig in drawn.items():
            outputs.write(name, lambda p, fig=fig: save_figure(p, fig))
        if drawn:
            import matplotlib.pyplot as plt

            for fig in drawn.values():
                plt.close(fig)
        payload = {**payload, "written": [str(p) for p in outputs.written]}

    def render() -> None:
        con = console()
        for line in lines:
            con.print(line, markup=False)
        print_written(outputs)

    emit(payload, as_json, render)


def _pm(est: Any, fmt: str = ".4g") -> str:
    if est.method == "exact":
        return f"{est.value:{fmt}}"
    lo, hi = est.ci95
    return f"{est.value:{fmt}} (95 %: {lo:{fmt}} .. {hi:{fmt}}, {est.method})"


def _matching(value: str | None, case) -> str:
    from granucol.identification.failure import MATCHINGS

    m = value or case.material.dp_matching
    if m not in MATCHINGS:
        raise InputError(f"must be one of {', '.join(MATCHINGS)}, got {m!r}", field="--matching")
    return m


@fit_app.command("friction")
def fit_friction_command(
    file: FileArg,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    sensor_diameter: Annotated[
        str | None, typer.Option("--sensor-diameter", help="Sensor diameter (default 9.5 mm).")
    ] = None,
    layer_height: Annotated[
        str | None, typer.Option("--layer-height", help="Layer height h (default 50 mm).")
    ] = None,
    degree: Annotated[int, typer.Option("--degree", help="Regression degree (eq 4.1.2).")] = 2,
) -> None:
    """Wall friction mu from the in-situ friction test (eq 4.1, Figs 4.2-4.4)."""
    from granucol.identification.friction import load_friction
    from granucol.identification.k0_nc import step_for_case
    from granucol.plots import identification as plots

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    if not 1 <= degree <= 4:
        raise InputError(f"must be 1..4, got {degree}", field="--degree")
    d = quantity_option(sensor_diameter, "length", "--sensor-diameter")
    h = quantity_option(layer_height, "length", "--layer-height")
    for value, name in ((d, "--sensor-diameter"), (h, "--layer-height")):
        if value is not None and not value > 0:
            raise InputError(f"must be > 0, got {value:g} mm", field=name)
    fit = load_friction(file, c.column.radius, sensor_diameter=d, layer_height=h, degree=degree)
    step = step_for_case(fit.K, c)  # K0_nc = K with the case's E, nu (nu_ur), phi, W, D
    payload = {"file": str(file), "tube_radius_mm": c.column.radius, **fit.to_dict(),
               "k0_nc": step.to_dict()}
    _finish(outputs, "friction", payload, {
        "fig4_2_radial_stress.png": lambda: plots.friction_radial(fit),
        "fig4_3_wall_shear.png": lambda: plots.friction_shear(fit),
        "fig4_4_mu.png": lambda: plots.friction_mu(fit),
    }, as_json, [f"wall friction mu = {_pm(fit.mu)}",
                 f"({fit.axial_stress.size} sensor readings, {fit.test_axial_stress.size} tests)",
                 step.line()])


CalibrateOption = Annotated[
    bool,
    typer.Option("--calibrate-cap", help="Also fit the cap's W, D to the oedometer loading "
                 "curve by running the material-point driver inside the fit."),
]
FitROption = Annotated[
    bool, typer.Option("--fit-R", help="With --calibrate-cap: fit the cap eccentricity R too.")
]


@fit_app.command("oedometer")
def fit_oedometer_command(
    file: FileArg,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    reversal: ReversalOption = 0.1,
    calibrate_cap: CalibrateOption = False,
    fit_R: FitROption = False,
    flowmeter: Annotated[
        Path | None, typer.Option("--flowmeter", help="With --calibrate-cap: a flowmeter CSV "
                                  "whose W, D are compared (default: the case's W, D).")
    ] = None,
    volume: Annotated[
        str | None, typer.Option("--volume", help="Specimen volume of --flowmeter.")
    ] = None,
) -> None:
    """Constrained modulus M from the unloading branches of uniaxial strain tests (eq 4.5)."""
    from granucol.identification.elastic import load_oedometer
    from granucol.plots import identification as plots

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    _check_reversal(reversal)
    if (fit_R or flowmeter is not None) and not calibrate_cap:
        raise InputError("needs --calibrate-cap", field="--fit-R" if fit_R else "--flowmeter")
    fit = load_oedometer(file, reversal)
    payload = {"file": str(file), **fit.to_dict()}
    lines = [f"constrained modulus M = {_pm(fit.modulus)} MPa "
             f"({len(fit.branches)} unloading branches)"]
    figures = {"fig4_9_oedometer.png": lambda: plots.oedometer(fit)}
    if calibrate_cap:
        from granucol.identification.cap import ElasticPlastic

        flow = None
        if flowmeter is not None:
            from granucol.identification.hardening import load_flowmeter

            with option_names(FIT_FLAGS):
                h = load_flowmeter(flowmeter, _volume(volume), 200)
            flow = (h.W.value, h.D.value, str(flowmeter))
        else:
            flow = (c.material.cap.W, c.material.cap.D, f"case {c.name}")
        extra = _calibrate(file, ElasticPlastic.from_case(c), c.material.cap.R, fit_R, flow,
                           fit, figures, lines)
        payload.update(extra)
    _finish(outputs, "oedometer", payload, figures, as_json, lines)


def _calibrate(file, fixed, R0, fit_R, flow, fit, figures, lines) -> dict[str, Any]:
    """Cap calibration on the oedometer loading curve and its comparison with ``flow``."""
    from granucol.identification.cap import calibrate_cap, compare_with_flowmeter
    from granucol.identification.elastic import OEDOMETER_COLUMNS
    from granucol.identification.tables import read_table
    from granucol.plots import identification as plots

    table = read_table(file, OEDOMETER_COLUMNS, min_rows=4)
    W0, D0, source = flow
    calib = calibrate_cap(table, fixed, start=(W0, D0, R0), fit_R=fit_R)
    comparison = {"reference": source, **compare_with_flowmeter(calib, W0, D0)}
    figures["fig4_9_cap_calibration.png"] = lambda: plots.cap_calibration(calib, (W0, D0), fit)
    lines += [
        f"cap from the oedometer curve (driver): W = {_pm(calib.W)}, D = {_pm(calib.D)} 1/MPa"
        + (f", R = {_pm(calib.R)}" if fit_R else f" (R = {calib.R.value:g} fixed)"),
        f"with W = {W0:.4g}, D = {D0:.4g} ({source}) the cap needs an axial strain of "
        f"{comparison['flowmeter_cap_axial_strain_at_peak']:.4g} to reach "
        f"{comparison['peak_axial_stress_MPa']:.4g} MPa; measured "
        f"{comparison['measured_axial_strain_at_peak']:.4g} (ratio "
        f"{comparison['strain_ratio_flowmeter_over_measured']:.3g})",
    ]
    return {"cap_calibration": calib.to_dict(), "cap_comparison": comparison}


@fit_app.command("triaxial")
def fit_triaxial_command(
    file: FileArg,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    reversal: ReversalOption = 0.1,
) -> None:
    """Young's modulus E from the unloading branches of triaxial tests (eq 4.7)."""
    from granucol.identification.elastic import load_triaxial
    from granucol.plots import identification as plots

    resolve_case(case, set_)
    outputs = Outputs(out)
    _check_reversal(reversal)
    fit = load_triaxial(file, reversal)
    payload = {"file": str(file), **fit.to_dict()}
    _finish(outputs, "triaxial", payload, {"fig4_10_triaxial.png": lambda: plots.triaxial(fit)},
            as_json, [f"Young's modulus E = {_pm(fit.modulus)} MPa "
                      f"({len(fit.branches)} unloading branches)"])


def _check_reversal(reversal: float) -> None:
    if not 0.0 < reversal < 1.0:
        raise InputError(f"must lie in (0, 1), got {reversal:g}", field="--reversal")


@fit_app.command("failure")
def fit_failure_command(
    file: FileArg,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    matching: MatchingOption = None,
) -> None:
    """Mohr-Coulomb phi, c from a triaxial failure series, and Drucker-Prager alpha, k."""
    from granucol.identification.failure import load_failure
    from granucol.plots import identification as plots

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    with option_names(FIT_FLAGS):
        fit = load_failure(file, _matching(matching, c))
    payload = {"file": str(file), **fit.to_dict()}
    figures = {"fig4_12_mohr_circles.png": lambda: plots.mohr_circles(fit)}
    _finish(outputs, "failure", payload, figures, as_json,
            [f"phi = {_pm(fit.phi_deg)} deg", f"c = {_pm(fit.cohesion)} MPa",
             f"Drucker-Prager ({fit.matching}): alpha = {_pm(fit.alpha)}, "
             f"k = {fit.k.value:.4g} MPa"])


VolumeOption = Annotated[
    str | None,
    typer.Option("--volume", help="Specimen volume, units allowed (e.g. 196cm^3); default: the "
                 "file's '# specimen_volume:' line."),
]
BootstrapOption = Annotated[
    int, typer.Option("--bootstrap", help="Bootstrap replicates for the uncertainty of W, D.")
]


def _volume(volume: str | None) -> float | None:
    v = quantity_option(volume, "volume", "--volume")
    if v is not None and not v > 0:
        raise InputError(f"must be > 0, got {v:g} mm^3", field="--volume")
    return v


def _bootstrap(n: int) -> int:
    if not 20 <= n <= 100_000:
        raise InputError(f"must be 20..100000, got {n}", field="--bootstrap")
    return n


@fit_app.command("flowmeter")
def fit_flowmeter_command(
    file: FileArg,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    volume: VolumeOption = None,
    bootstrap: BootstrapOption = 200,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the bootstrap.")] = 0,
) -> None:
    """Cap hardening W, D (eq 4.14) from the integrated air flow of a flowmeter test."""
    from granucol.identification.hardening import load_flowmeter
    from granucol.plots import identification as plots

    resolve_case(case, set_)
    outputs = Outputs(out)
    with option_names(FIT_FLAGS):
        fit = load_flowmeter(file, _volume(volume), _bootstrap(bootstrap), seed)
    payload = {"file": str(file), **fit.to_dict()}
    _finish(outputs, "flowmeter", payload, {"fig4_13_hardening.png": lambda: plots.hardening(fit)},
            as_json, [f"W = {_pm(fit.W)}", f"D = {_pm(fit.D)} 1/MPa",
                      f"final eps_v^p = {fit.eps_vp[-1]:.4g} at {fit.cell_pressure.max():.4g} MPa"])


@fit_app.command("weight-volume")
def fit_weight_volume_command(
    file: FileArg,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """Void ratio, porosity and unit weight from filling tests (eqs 2.23-2.30)."""
    from granucol.identification.weight_volume import load_weight_volume

    resolve_case(case, set_)
    outputs = Outputs(out)
    fit = load_weight_volume(file)
    payload = {"file": str(file), **fit.to_dict()}
    _finish(outputs, "weight_volume", payload, {}, as_json, [
        f"void ratio e = {_pm(fit.void_ratio)}",
        f"porosity n = {_pm(fit.porosity)}",
        f"dry density = {_pm(fit.density_g_per_cm3)} g/cm^3 "
        f"(unit weight {fit.unit_weight * 1e6:.4g} kN/m^3)",
        f"({fit.n_fills} fill{'s' if fit.n_fills != 1 else ''})",
    ])


@fit_app.command("poisson")
def fit_poisson_command(
    E: Annotated[str, typer.Option("--E", help="Young's modulus, units allowed (15MPa).")],
    M: Annotated[str, typer.Option("--M", help="Constrained modulus, units allowed (21.5MPa).")],
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """Poisson's ratio from E and M by inverting eq 4.6."""
    from granucol.identification.elastic import constrained_modulus, poisson_from_E_M

    resolve_case(case, set_)
    outputs = Outputs(out)
    e = quantity_option(E, "stress", "--E")
    m = quantity_option(M, "stress", "--M")
    assert e is not None and m is not None
    for value, name in ((e, "--E"), (m, "--M")):
        if not value > 0:
            raise InputError(f"must be > 0, got {value:g} MPa", field=name)
    try:
        nu = poisson_from_E_M(e, m)
    except InputError as exc:
        raise InputError(exc.message, field="--M") from None
    payload = {"nu": nu, "E": e, "M": m, "K_elastic": nu / (1 - nu),
               "M_check": constrained_modulus(e, nu), "units": {"E": "MPa", "M": "MPa"}}
    _finish(outputs, "poisson", payload, {}, as_json,
            [f"nu = {nu:.4f} (E = {e:g} MPa, M = {m:g} MPa; K = nu/(1-nu) = {nu / (1 - nu):.4f})"])


@fit_app.command("drucker-prager")
def fit_drucker_prager_command(
    phi: Annotated[str, typer.Option("--phi", help="Friction angle, units allowed (37deg).")],
    cohesion: Annotated[
        str, typer.Option("--cohesion", help="Cohesion, units allowed (0MPa).")
    ] = "0 MPa",
    matching: MatchingOption = None,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """Drucker-Prager alpha, k from Mohr-Coulomb phi, c (eqs 5.15-5.17)."""
    from granucol.identification.failure import drucker_prager_from_mohr_coulomb

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    phi_deg = quantity_option(phi, "angle", "--phi")
    coh = quantity_option(cohesion, "stress", "--cohesion")
    assert phi_deg is not None and coh is not None
    m = _matching(matching, c)
    with option_names(FIT_FLAGS):
        alpha, k = drucker_prager_from_mohr_coulomb(phi_deg, coh, m)

    payload = {"alpha": alpha, "k": k, "phi_deg": phi_deg, "cohesion": coh, "matching": m,
               "cone_angle_deg": math.degrees(math.atan(alpha)),
               "units": {"k": "MPa", "cohesion": "MPa"},
               "convention": "f = alpha I1 + sqrt(J2) - k, I1 tension-positive"}
    _finish(outputs, "drucker_prager", payload, {}, as_json,
            [f"alpha = {alpha:.4f}, k = {k:.4g} MPa ({m} cone; phi = {phi_deg:g} deg, "
             f"c = {coh:g} MPa)"])
