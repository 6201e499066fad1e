"""``granucol cases`` and ``granucol case show NAME``."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from granucol.cases import bundled_cases, load_case
from granucol.cli.application import app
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
    resolve_case,
)

case_app = command_group("case", "Inspect case files.")


@app.command("cases")
def cases_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """List the bundled cases."""
    from granucol.io import write_json

    resolve_case(case, set_)  # validates --case/--set like every command
    outputs = Outputs(out)
    rows = []
    for name in bundled_cases():
        c = load_case(name)
        rows.append({"name": name, "description": c.description})
    payload = {"cases": rows}

    def render() -> None:
        con = console()
        for row in rows:
            con.print(f"{row['name']:<20} {row['description']}")

    outputs.write("cases.json", lambda p: write_json(p, payload))
    emit(payload, as_json, render)


@case_app.command("show")
def case_show(
    name: Annotated[str | None, typer.Argument(help="Case name or path (default: --case).")] = None,
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """Print a case as a TOML case file (every value with its unit) that --case accepts."""
    from granucol.io import write_json

    resolved = resolve_case(name or case, set_)
    outputs = Outputs(out)
    display = resolved.to_display()
    payload = {"case": display, "internal": resolved.model_dump()}
    text = resolved.to_toml()
    from granucol.constitutive.k0_nc import case_calibration

    calibration = case_calibration(resolved)
    if calibration is not None:  # the R the cap models get (a comment: the TOML reads back)
        payload["k0_nc_calibration"] = calibration.to_dict()
        text += (f"# material.k0_nc = {calibration.k0_nc:g}: the cap models solve "
                 f"{calibration.parameter} = {calibration.value:.6g} for it (the "
                 f"[material.cap] R = {calibration.case_value:g} is not used)\n")

    def render() -> None:
        sys.stdout.write(text)  # not through rich: the text must stay exactly TOML

    outputs.write(f"{resolved.name}.json", lambda p: write_json(p, payload))
    emit(payload, as_json, render)
