"""``granucol verify calculix``: granucol's elastic FE against CalculiX on the same meshes.

Exit codes: 0 every relative difference within ``--tolerance``; 4 one exceeds it
(the table or JSON and ``--out`` are written first, then one line on stderr naming
the worst quantity); 3 ccx did not converge; 2 bad input or no ccx.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    command_group,
    console,
    emit,
    option_names,
    print_each_written,
    resolve_case,
)
from granucol.cli.export import ContactOption, PenaltyOption, WedgeCorrectionOption, check_contact
from granucol.errors import ConvergenceError, InputError

verify_app = command_group("verify", "Compare granucol with independent solvers.")
#: exit code of ``verify calculix`` when a difference exceeds ``--tolerance``
EXIT_DIFFERENCE = 4


def _check_options(problems: tuple[str, ...], penalty: float, stick: float, tolerance: float,
                   path: str, contact_kind: str) -> None:  # fmt: skip
    from granucol.export import PATHS
    from granucol.validation.calculix import DEFAULT_MESHES

    for p in problems:
        if p not in DEFAULT_MESHES:
            raise InputError(f"must be one of {', '.join(DEFAULT_MESHES)}, got {p!r}",
                             field="--problem")
    if not (penalty > 0 and stick > 0):
        raise InputError("must be > 0", field="--penalty" if not penalty > 0 else "--stick")
    if not tolerance > 0:
        raise InputError(f"must be > 0, got {tolerance:g}", field="--tolerance")
    if path not in PATHS:
        raise InputError(f"must be {' or '.join(PATHS)}, got {path!r}", field="--path")
    check_contact(contact_kind)


def _render(heading: str, comparisons: list[dict], results: list, outputs) -> None:
    con = console()
    con.print(heading)
    width = max(len(x["quantity"]) for x in comparisons)
    con.print(f"  {'quantity':<{width}}  {'granucol':>12}  {'calculix':>12}  {'rel. diff':>9}")
    for x in comparisons:
        con.print(f"  {x['quantity']:<{width}}  {x['granucol']:>12.6g}  "
                  f"{x['calculix']:>12.6g}  {x['relative_difference']:>9.2e}")
    for r in results:
        con.print(f"  {r.problem}: mesh {r.mesh[0]} x {r.mesh[1]}, granucol "
                  f"{r.seconds_granucol:.2f} s, ccx {r.seconds_calculix:.2f} s")
    print_each_written(con, outputs)


@verify_app.command("calculix")
def calculix_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    problem: Annotated[
        list[str] | None,
        typer.Option("--problem", help="long-column, uniaxial-strain, mobilization (repeatable; "
                     "default long-column and mobilization)."),
    ] = None,
    wedge_correction: WedgeCorrectionOption = True,
    penalty: PenaltyOption = 1.0e4,
    stick: Annotated[
        float, typer.Option("--stick", help="ccx stick slope, in units of the normal penalty.")
    ] = 1.0e-2,
    tolerance: Annotated[
        float, typer.Option("--tolerance", help="Largest relative difference accepted; beyond "
                            "it the command exits with code 4 (after writing its results).")
    ] = 5.0e-4,
    contact_kind: ContactOption = "node-to-surface",
    path: Annotated[
        str, typer.Option("--path", help="Mobilization deck: proportional (all ramped) or "
                          "granucol (support held, platen pushed; use surface-to-surface).")
    ] = "proportional",
) -> None:
    """Run ccx on the elastic problems and compare (small meshes unless [mesh] sets them).

    Exit code 4 when a relative difference exceeds --tolerance (default 5e-4, the
    tests' bound), 3 when ccx does not converge, 2 for bad input or a missing ccx.
    """
    from granucol.export import ContactSettings
    from granucol.io import write_json
    from granucol.validation.calculix import ccx_executable, verify

    problems = tuple(problem or ("long-column", "mobilization"))
    _check_options(problems, penalty, stick, tolerance, path, contact_kind)
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    exe = ccx_executable()
    contact = ContactSettings(normal_factor=penalty, stick_factor=stick,
                              wedge_correction=wedge_correction, kind=contact_kind)
    try:
        with option_names({"problems": "--problem", "contact": "--penalty"}):
            results = verify(c, problems, contact, path=path)
    except RuntimeError as exc:
        if "cutback" in str(exc) or "converge" in str(exc):  # ccx's Newton gave up: exit 3
            raise ConvergenceError(f"ccx did not converge: {exc}") from None
        raise InputError(str(exc), field="ccx") from None
    comparisons = [x.to_dict() for r in results for x in r.comparisons]
    worst = max(comparisons, key=lambda x: x["relative_difference"])
    passed = worst["relative_difference"] <= tolerance
    payload = {
        "comparisons": comparisons,
        "max_relative_difference": worst["relative_difference"],
        "tolerance": tolerance,
        "passed": passed,
        "contact": contact_kind,
        "path": path,
        "wedge_correction": wedge_correction,
        "ccx": exe,
        "case": c.name,
        "problems": [
            {"problem": r.problem, "mesh": list(r.mesh), "seconds_granucol": r.seconds_granucol,
             "seconds_calculix": r.seconds_calculix, "deck": r.deck_info}
            for r in results
        ],
    }
    outputs.write("verify-calculix.json", lambda p: write_json(p, payload))

    heading = (f"granucol vs CalculiX ({exe}), case '{c.name}', wedge correction "
               f"{'on' if wedge_correction else 'off'}")
    emit(payload, as_json, lambda: _render(heading, comparisons, results, outputs))
    if not passed:
        sys.stderr.write(f"error: {worst['quantity']}: relative difference "
                         f"{worst['relative_difference']:.3g} exceeds --tolerance {tolerance:g}\n")
        raise typer.Exit(EXIT_DIFFERENCE)
