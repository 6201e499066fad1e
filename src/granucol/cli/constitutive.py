"""``granucol point hydrostatic|triaxial|oedometer|path``: the material-point driver.

Tensors are tension-positive (rr, zz, tt, rz; engineering shear strain), stresses in MPa.
One JSON entry per increment, the initial state first.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from granucol.choices import MATERIAL_MODELS, one_of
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
    print_written,
    quantity_option,
    resolve_case,
)
from granucol.errors import InputError

point_app = typer.Typer(
    help="Material-point tests (thesis 5.4): stress paths of one integration point.",
    no_args_is_help=True,
)
app.add_typer(point_app, name="point")

ModelOption = Annotated[
    str | None,
    typer.Option(
        "--model",
        help=f"{one_of(MATERIAL_MODELS, ' | ')} (same as --set material.model=...).",
    ),
]
IncrementsOption = Annotated[
    int, typer.Option("--increments", help="Increments per leg of the path.")
]
PressureOption = Annotated[
    str | None,
    typer.Option(
        "--pressure",
        help="hydrostatic: peak pressure (0.1 MPa); triaxial: cell pressure (0.05 MPa); "
        "oedometer: peak axial stress (0.1 MPa). Units allowed.",
    ),
]

MODELS = MATERIAL_MODELS
#: the most increments of one leg (``--increments``) or one segment of a path file
MAX_INCREMENTS = 100_000
#: the largest path file read (about 50 000 segments): a bigger one, or /dev/zero, exits 2
MAX_PATH_FILE_BYTES = 4 << 20


def _bounded(file: Path) -> None:
    """Refuse a path file over :data:`MAX_PATH_FILE_BYTES` after reading at most that much."""
    try:
        with open(file, "rb") as handle:
            size = len(handle.read(MAX_PATH_FILE_BYTES + 1))
    except OSError:
        return  # read_path_csv names the file and the reason
    if size > MAX_PATH_FILE_BYTES:
        raise InputError(
            f"{file} is larger than {MAX_PATH_FILE_BYTES >> 20} MiB, the limit for a path file",
            field="FILE",
        )


def _setup(case: str, sets: list[str] | None, model: str | None, increments: int):
    if model is not None and model not in MODELS:
        raise InputError(f"must be one of {', '.join(MODELS)}, got {model!r}", field="--model")
    all_sets = list(sets or [])
    if model is not None:
        all_sets.append(f"material.model={model}")
    c = resolve_case(case, all_sets)
    if increments < 1:
        raise InputError(f"must be >= 1, got {increments}", field="--increments")
    if increments > MAX_INCREMENTS:
        raise InputError(f"must be <= {MAX_INCREMENTS}, got {increments}", field="--increments")
    from granucol.constitutive import from_case

    return c, from_case(c)


def _pressure(text: str | None, default: float) -> float:
    value = quantity_option(text, "stress", "--pressure")
    if value is None:
        return default
    if not value > 0:
        raise InputError(f"must be > 0, got {value:g} MPa", field="--pressure")
    return float(value)


def _finish(
    command: str,
    c: Any,
    material: Any,
    result: Any,
    outputs: Outputs,
    as_json: bool,
    extra: dict[str, Any],
) -> None:
    from granucol.constitutive.k0_nc import calibration_fields
    from granucol.io import save_figure, write_csv, write_json

    extra = {**extra, **calibration_fields(c, material.name)}
    payload: dict[str, Any] = {
        "command": command,
        "case": c.name,
        "model": material.name,
        **extra,
        **result.to_dict(),
        "components": ["rr", "zz", "tt", "rz"],
        "units": {"stress": "MPa", "strain": "-", "X": "MPa (I1 at the cap tip)"},
        "sign_convention": "tension-positive",
        "newton_iterations": result.newton_iterations,
    }
    if outputs.enabled:
        from granucol.plots import constitutive as cplots

        title = f"{command}: {material.name} ({c.name})"
        figs = {
            f"point_{command}_meridional.png": cplots.meridional(result, material, title),
            f"point_{command}_volumetric.png": cplots.volumetric(result, title),
        }
        if command in ("triaxial", "oedometer", "path"):
            figs[f"point_{command}_axial.png"] = cplots.stress_strain(result, title)
        columns = {
            "increment": range(result.stress.shape[0]),
            **{
                f"sigma_{n}_MPa": result.stress[:, i]
                for i, n in enumerate(("rr", "zz", "tt", "rz"))
            },
            **{f"eps_{n}": result.strain[:, i] for i, n in enumerate(("rr", "zz", "tt", "rz"))},
            "I1_MPa": result.I1,
            "sqrtJ2_MPa": result.sqrtJ2,
            "eps_v": result.eps_v,
            "eps_v_plastic": result.eps_v_plastic,
            "regime_code": result.regime_code,
        }
        if result.X is not None:
            columns["X_MPa"] = result.X
        outputs.write(f"point_{command}.csv", lambda p: write_csv(p, columns))
        outputs.write(f"point_{command}.json", lambda p: write_json(p, payload))
        import matplotlib.pyplot as plt

        for name, fig in figs.items():
            outputs.write(name, lambda p, fig=fig: save_figure(p, fig))
            plt.close(fig)

    def render() -> None:
        con = console()
        con.print(f"{command} on '{c.name}' with {material!r} (tension positive, MPa)")
        _print_notes(con, extra)
        con.print(
            f"{'inc':>5} {'sigma_rr':>11} {'sigma_zz':>11} {'eps_zz':>10} {'I1':>10} "
            f"{'sqrtJ2':>10} {'eps_v':>10} {'eps_v_p':>10}  regime"
        )
        n = result.stress.shape[0]
        step = max(1, n // 15)
        rows = sorted(set(range(0, n, step)) | {n - 1})
        for i in rows:
            con.print(
                f"{i:5d} {result.stress[i, 0]:11.5g} {result.stress[i, 1]:11.5g} "
                f"{result.strain[i, 1]:10.4g} {result.I1[i]:10.4g} {result.sqrtJ2[i]:10.4g} "
                f"{result.eps_v[i]:10.4g} {result.eps_v_plastic[i]:10.4g}  {result.regime[i]}"
            )
        print_written(outputs)

    emit(payload, as_json, render)


def _print_notes(con: Any, extra: dict[str, Any]) -> None:
    """The calibrated cap (material.k0_nc) and the oedometer's ratios, where there are."""
    cal = extra.get("k0_nc_calibration")
    if cal is not None:
        con.print(
            f"cap R = {cal['value']:.6g} solved for material.k0_nc = {cal['k0_nc']:g} "
            f"([material.cap] R = {cal['case_value']:g} not used); nu = "
            f"{cal['nu_ur']:g} is nu_ur"
        )
    ratios = extra.get("oedometric_ratios")
    if ratios is not None:
        con.print(
            f"loading ratio sigma_r/sigma_z = {ratios['loading_ratio']:.4f} at the peak "
            f"(nu/(1-nu) = {ratios['elastic_ratio']:.4f}); locked in at sigma_z = 0: "
            f"sigma_r/p_max = {ratios['locked_in_ratio']:.4f} (closed form "
            f"{ratios['locked_in_closed_form']:.4f})"
        )


@point_app.command("hydrostatic")
def hydrostatic_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    model: ModelOption = None,
    increments: IncrementsOption = 50,
    pressure: PressureOption = None,
) -> None:
    """Isotropic consolidation: load to p, unload to zero, reload (Figs 5.7, 5.8)."""
    from granucol.constitutive import driver

    c, material = _setup(case, set_, model, increments)
    outputs = Outputs(out)
    p = _pressure(pressure, 0.1)
    result = driver.hydrostatic(material, p, increments)
    _finish(
        "hydrostatic",
        c,
        material,
        result,
        outputs,
        as_json,
        {"pressure": p, "increments": increments},
    )


@point_app.command("triaxial")
def triaxial_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    model: ModelOption = None,
    increments: IncrementsOption = 50,
    pressure: PressureOption = None,
) -> None:
    """Consolidate to the cell pressure, then shear axially to failure and beyond (Fig 5.10)."""
    from granucol.constitutive import driver

    c, material = _setup(case, set_, model, increments)
    outputs = Outputs(out)
    p = _pressure(pressure, 0.05)
    result = driver.triaxial(material, p, increments)
    extra: dict[str, Any] = {"pressure": p, "increments": increments}
    alpha = getattr(material, "alpha", None)
    if alpha is not None:
        extra["failure_stress_axial"] = driver.triaxial_failure_stress(
            p, alpha, getattr(material, "k", 0.0)
        )
        extra["failure_stress_note"] = (
            "compression-positive axial stress where the path meets the cone (analytic)"
        )
    _finish("triaxial", c, material, result, outputs, as_json, extra)


@point_app.command("oedometer")
def oedometer_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    model: ModelOption = None,
    increments: IncrementsOption = 50,
    pressure: PressureOption = None,
) -> None:
    """Uniaxial strain: axial stress to sigma and back to zero (Fig 4.9)."""
    from granucol.constitutive import driver
    from granucol.constitutive.oedometric import ratios_of

    c, material = _setup(case, set_, model, increments)
    outputs = Outputs(out)
    p = _pressure(pressure, 0.1)
    result = driver.oedometer(material, p, increments)
    ratios = ratios_of(result, material, increments).to_dict()
    _finish(
        "oedometer",
        c,
        material,
        result,
        outputs,
        as_json,
        {"pressure": p, "increments": increments, "oedometric_ratios": ratios},
    )


@point_app.command("path")
def path_command(
    file: Annotated[Path, typer.Argument(help="CSV: rr,zz,tt,rz,ctrl_rr,...,[increments].")],
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    model: ModelOption = None,
    increments: IncrementsOption = 10,
) -> None:
    """A path from a CSV file: per-component targets with a control flag (e or s) each."""
    from granucol.constitutive import driver

    c, material = _setup(case, set_, model, increments)
    outputs = Outputs(out)
    _bounded(file)
    try:
        segments = driver.read_path_csv(file, increments)
    except OverflowError:  # int(float("inf")) in an increments cell
        raise InputError("an increments cell is not a finite integer", field="FILE") from None
    for i, segment in enumerate(segments, start=1):
        if segment.increments > MAX_INCREMENTS:
            raise InputError(
                f"segment {i} (data row {i}): increments must be <= "
                f"{MAX_INCREMENTS}, got {segment.increments}",
                field="FILE",
            )
    result = driver.run_path(material, segments)
    _finish(
        "path",
        c,
        material,
        result,
        outputs,
        as_json,
        {"file": str(file), "segments": len(segments)},
    )


def _nu_list(text: str) -> list[float]:
    """``--nu-ur``: comma-separated Poisson ratios in (-1, 0.5)."""
    values = []
    for part in (p.strip() for p in text.split(",")):
        try:
            nu = float(part)
        except ValueError:
            raise InputError(
                f"expected numbers separated by commas, got {part!r}", field="--nu-ur"
            ) from None
        if not -1.0 < nu < 0.5:
            raise InputError(f"each must lie in (-1, 0.5), got {part}", field="--nu-ur")
        values.append(nu)
    if not values or len(values) > 100:
        raise InputError("give 1 to 100 values", field="--nu-ur")
    return values


def _k0_nc(text: str | None, c: Any) -> float:
    """``--k0-nc``, else the case's material.k0_nc, else the case's Janssen K."""
    if text is not None:
        value = quantity_option(text, "dimensionless", "--k0-nc")
        assert value is not None
        return float(value)
    if c.material.k0_nc is not None:
        return float(c.material.k0_nc)
    from granucol import janssen

    return float(janssen.column_from_case(c).K)


@point_app.command("nu-ur")
def nu_ur_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    model: ModelOption = None,
    increments: IncrementsOption = 50,
    pressure: PressureOption = None,
    nu_ur: Annotated[
        str, typer.Option("--nu-ur", help="Unloading-reloading Poisson ratios, comma-separated.")
    ] = "0.1,0.15,0.2,0.25,0.3,0.35",
    k0_nc: Annotated[
        str | None,
        typer.Option(
            "--k0-nc",
            help="Loading ratio of the "
            "calibrated cap (default: material.k0_nc, else the case's Janssen K).",
        ),
    ] = None,
) -> None:
    """Oedometer over nu_ur: loading and locked-in ratio, case's cap and calibrated cap."""
    from granucol.constitutive.oedometric import nu_ur_study
    from granucol.io import write_json

    c, _ = _setup(case, set_, model, increments)
    outputs = Outputs(out)
    p = _pressure(pressure, 0.1)
    values = _nu_list(nu_ur)
    k0 = _k0_nc(k0_nc, c)
    try:
        c.with_overrides({"material.k0_nc": k0})
    except InputError as exc:
        raise InputError(exc.message, field="--k0-nc" if k0_nc is not None else exc.field) from None
    study = nu_ur_study(c, k0, values, p, increments)
    payload = {
        "command": "nu-ur",
        "case": c.name,
        "increments": increments,
        **study.to_dict(),
        "sign_convention": "compression-positive",
    }
    outputs.write("point_nu_ur.json", lambda path: write_json(path, payload))

    def render() -> None:
        con = console()
        ref = study.reference
        con.print(
            f"oedometer to {p:g} MPa and back, '{c.name}' ({study.model}); the case: "
            f"nu = {ref['nu']:g}, loading ratio {ref['loading_ratio']:.4f} against "
            f"nu/(1-nu) = {ref['elastic_ratio']:.4f}"
        )
        con.print(f"{'nu_ur':>6} {'K_e':>7} | case cap R = {study.case_R:<8g}     | k0_nc = {k0:g}")
        con.print(
            f"{'':>6} {'':>7} | {'K_L':>7} {'locked':>7} {'closed':>7} | {'R':>7} "
            f"{'K_L':>7} {'locked':>7} {'closed':>7}"
        )
        for row in study.rows:
            a, b = row["case_cap"], row["calibrated"]
            con.print(
                f"{row['nu_ur']:6.3g} {row['elastic_ratio']:7.4f} | "
                f"{a['loading_ratio']:7.4f} {a['locked_in_ratio']:7.4f} "
                f"{a['locked_in_closed_form']:7.4f} | {b['R']:7.4g} "
                f"{b['loading_ratio']:7.4f} {b['locked_in_ratio']:7.4f} "
                f"{b['locked_in_closed_form']:7.4f}"
            )
        con.print(
            "K_L = sigma_r/sigma_z at the peak; locked = sigma_r/p_max at sigma_z = 0; "
            "closed = K_L - K_e where positive (elastic unloading)"
        )
        print_written(outputs)

    emit(payload, as_json, render)
