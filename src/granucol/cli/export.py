"""``granucol fem export PROBLEM``: the problem as an ABAQUS or CalculiX input deck."""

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
    option_names,
    print_each_written,
    quantity_option,
    resolve_case,
)
from granucol.errors import InputError

#: the CalculiX deck's settings, shared with ``granucol verify calculix``
WedgeCorrectionOption = Annotated[
    bool, typer.Option("--wedge-correction/--no-wedge-correction",
                       help="CalculiX: write the radii as r / cos(1 deg), so that its "
                       "2-degree wedge, whose faces are chords, solves the column of radius R.")
]
PenaltyOption = Annotated[
    float, typer.Option("--penalty", help="CalculiX normal penalty, in units of E / h_wall.")
]
ContactOption = Annotated[
    str, typer.Option("--contact", help="CalculiX contact pair: node-to-surface or "
                      "surface-to-surface (converges on the mobilization's granucol path).")
]


def check_contact(kind: str) -> str:
    from granucol.export.tube import CONTACT_KINDS

    if kind not in CONTACT_KINDS:
        raise InputError(f"must be {' or '.join(CONTACT_KINDS)}, got {kind!r}", field="--contact")
    return kind


#: the parameters of granucol.export (and the granucol.fem.problems it calls) -> the options
EXPORT_FLAGS = {"model": "--model", "length": "--length", "displacement": "--displacement",
                "steps": "--steps", "path": "--path", "dialect": "--dialect",
                "contact": "--penalty"}


def _check_options(problem: str, format_: str, dialect: str, steps: int | None, penalty: float,
                   contact_kind: str) -> None:  # fmt: skip
    from granucol.export import DIALECTS, PROBLEMS

    if problem not in PROBLEMS:
        raise InputError(f"must be one of {', '.join(PROBLEMS)}, got {problem!r}",
                         field="PROBLEM")
    if format_ != "inp":
        raise InputError(f"must be inp, got {format_!r}", field="--format")
    if dialect not in DIALECTS:
        raise InputError(f"must be abaqus or calculix, got {dialect!r}", field="--dialect")
    if steps is not None and steps < 1:
        raise InputError(f"must be >= 1, got {steps}", field="--steps")
    if not penalty > 0:
        raise InputError(f"must be > 0, got {penalty:g}", field="--penalty")
    check_contact(contact_kind)


def export_command(
    problem: Annotated[str, typer.Argument(help="long-column, uniaxial-strain or mobilization.")],
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    format_: Annotated[str, typer.Option("--format", help="Deck format: inp.")] = "inp",
    dialect: Annotated[
        str, typer.Option("--dialect", help="abaqus (analytical rigid wall, hard contact, "
                          "cap/Drucker-Prager cards) or calculix (fixed wall layer, penalty).")
    ] = "abaqus",
    model: Annotated[
        str | None, typer.Option("--model", help="Material model (default: material.model).")
    ] = None,
    length: Annotated[
        str | None, typer.Option("--length", help="Column length of long-column/uniaxial-strain.")
    ] = None,
    displacement: Annotated[
        str | None, typer.Option("--displacement", help="Platen travel (uniaxial-strain, "
                                 "mobilization; default: the thesis's / 3 x the shortening).")
    ] = None,
    steps: Annotated[int | None, typer.Option("--steps", help="Increments of the step.")] = None,
    path: Annotated[
        str | None, typer.Option("--path", help="Mobilization loading: granucol (support held, "
                                 "platen pushed) or proportional (all ramped; CalculiX default).")
    ] = None,
    wedge_correction: WedgeCorrectionOption = True,
    penalty: PenaltyOption = 1.0e4,
    contact_kind: ContactOption = "node-to-surface",
    substitute_elastic: Annotated[
        bool, typer.Option("--substitute-elastic", help="CalculiX: write a cap or "
                           "Drucker-Prager material as its elastic part (else refused, exit 2).")
    ] = False,
) -> None:
    """Write the FE problem as one input deck (PROBLEM.inp) that ABAQUS or CalculiX runs.

    Refused (exit 2): a material CalculiX lacks (cap, Drucker-Prager) unless
    --substitute-elastic; a mobilization with a load history (history.preload,
    history.bottom=free), which the one-step deck does not write.
    """
    from granucol.export import ContactSettings, export_problem

    _check_options(problem, format_, dialect, steps, penalty, contact_kind)
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    L = quantity_option(length, "length", "--length")
    d = quantity_option(displacement, "length", "--displacement")
    contact = ContactSettings(normal_factor=penalty, wedge_correction=wedge_correction,
                              kind=contact_kind)
    with option_names(EXPORT_FLAGS):
        deck = export_problem(c, problem, dialect, model=model, length=L, displacement=d,
                              steps=steps, path=path, contact=contact,
                              substitute_elastic=substitute_elastic)
    name = f"{problem}.inp"
    outputs.write(name, lambda p: p.write_text(deck.text))
    payload = {
        "problem": problem, "dialect": dialect, "format": format_, "case": c.name,
        "nodes": deck.n_nodes, "elements": deck.n_elements, "notes": deck.notes,
        **deck.info, "written": [str(p) for p in outputs.written],
    }  # fmt: skip

    def render() -> None:
        con = console()
        if not outputs.enabled:
            con.print(deck.text, end="")
            return
        con.print(f"{problem} ({dialect}): {deck.n_nodes} nodes, {deck.n_elements} CAX4")
        for note in deck.notes:
            con.print(f"  note: {note}")
        print_each_written(con, outputs)

    emit(payload, as_json, render)


def _register() -> None:
    from granucol.cli.fem import fem_app

    fem_app.command("export")(export_command)


_register()
