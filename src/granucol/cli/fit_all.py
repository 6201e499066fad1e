"""``granucol fit all DIR``: every standard lab file of a folder, optionally a case file."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from granucol.cases import bundled_cases
from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    check_writable_file,
    option_names,
    resolve_case,
    writing,
)
from granucol.cli.fit import (
    FIT_FLAGS,
    BootstrapOption,
    CalibrateOption,
    MatchingOption,
    VolumeOption,
    _bootstrap,
    _finish,
    _matching,
    _volume,
    fit_app,
)
from granucol.errors import InputError

if TYPE_CHECKING:
    from granucol.cases import Case

WriteCaseOption = Annotated[
    Path | None, typer.Option("--write-case", help="Write the fitted material as a case "
                              "file (TOML) that every command accepts.")
]
CapFromOption = Annotated[
    str, typer.Option("--cap-from", help="W, D for the case file: flowmeter (eq 4.14, the "
                      "thesis's route) or oedometer (needs --calibrate-cap).")
]

#: the figures of each fit, by the fit's name in LabFit.fits
FIGURES = {
    "friction": {"fig4_2_radial_stress.png": "friction_radial",
                 "fig4_3_wall_shear.png": "friction_shear",
                 "fig4_4_mu.png": "friction_mu"},
    "oedometer": {"fig4_9_oedometer.png": "oedometer"},
    "triaxial": {"fig4_10_triaxial.png": "triaxial"},
    "failure": {"fig4_12_mohr_circles.png": "mohr_circles"},
    "flowmeter": {"fig4_13_hardening.png": "hardening"},
}


@fit_app.command("all")
def fit_all_command(
    folder: Annotated[Path, typer.Argument(help="Folder with the standard lab file names.")],
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    write_case: WriteCaseOption = None,
    volume: VolumeOption = None,
    matching: MatchingOption = None,
    bootstrap: BootstrapOption = 200,
    calibrate_cap: CalibrateOption = False,
    cap_from: CapFromOption = "flowmeter",
) -> None:
    """Fit every lab file in DIR; optionally write a case file with the fitted keys."""
    from granucol.identification.lab import fit_folder

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    if write_case is not None:
        if write_case.suffix != ".toml":
            raise InputError(f"must end in .toml, got {write_case.name!r}", field="--write-case")
        check_writable_file(write_case, "--write-case")
    if cap_from == "oedometer" and not calibrate_cap:
        raise InputError("--cap-from oedometer needs --calibrate-cap", field="--cap-from")
    with option_names(FIT_FLAGS):
        lab = fit_folder(folder, c.column.radius, _volume(volume), _matching(matching, c),
                         _bootstrap(bootstrap), calibrate=c if calibrate_cap else None,
                         cap_from=cap_from, base=c)
    if matching is not None:
        lab.dp_matching = lab.fits["failure"].matching if "failure" in lab.fits else matching
    payload: dict[str, Any] = {"folder": str(folder), **lab.to_dict()}
    figures = _figures(lab, c)
    lines = [f"fitted {', '.join(lab.fits)} from {folder}", *_key_lines(payload)]
    if lab.cap_calibration is not None:
        lines.append(_cap_line(lab))
    if lab.k0_nc is not None:
        lines.append(lab.k0_nc.line())
    if write_case is not None:
        base = case if case in bundled_cases() and not Path(case).exists() else str(
            Path(case).resolve())
        _write_case(write_case, lab, base)
        payload["case_file"] = str(write_case)
        payload["base"] = base
        lines.append(f"case file: {write_case} (base {base})")
    _finish(outputs, "fit_all", payload, figures, as_json, lines)


def _figures(lab: Any, c: Case) -> dict[str, Any]:
    """Figure makers of every fit in ``lab``, each labelled with its data file."""
    from granucol.identification.hardening import HardeningFit
    from granucol.identification.lab import FILES
    from granucol.plots import identification as plots

    figures = {fname: partial(plots.drawn_from, lab.folder / FILES[name],
                              getattr(plots, plot), lab.fits[name])
               for name, plots_of_fit in FIGURES.items() if name in lab.fits
               for fname, plot in plots_of_fit.items()}
    if lab.cap_calibration is not None:
        cc, oed = lab.cap_calibration, lab.fits["oedometer"]
        flow = lab.fits.get("flowmeter")
        ref = (flow.W.value, flow.D.value) if isinstance(flow, HardeningFit) else (
            c.material.cap.W, c.material.cap.D)
        figures["fig4_9_cap_calibration.png"] = lambda: plots.drawn_from(
            lab.folder / FILES["oedometer"], plots.cap_calibration, cc, ref, oed)
    return figures


def _key_lines(payload: dict[str, Any]) -> list[str]:
    units = payload.get("case_key_units", {})
    return [(f"{key} = {value:.6g}" if isinstance(value, float) else f"{key} = {value}")
            + (f" {units[key]}" if units.get(key) else "")
            for key, value in payload["case_keys"].items()]


def _cap_line(lab: Any) -> str:
    cc, cmp_ = lab.cap_calibration, lab.cap_comparison or {}
    return (f"cap from the oedometer curve: W = {cc.W.value:.4g}, D = {cc.D.value:.4g}"
            f" 1/MPa; the {cmp_.get('reference')} cap needs "
            f"{cmp_.get('strain_ratio_flowmeter_over_measured', 0):.3g} times the "
            "measured axial strain")


def _write_case(path: Path, lab: Any, base: str) -> None:
    """The case file, validated and atomic; after every fit succeeded."""
    from granucol.identification.lab import write_case

    with writing(path, "--write-case"), option_names({"path": "--write-case"}):
        write_case(path, lab, base)
