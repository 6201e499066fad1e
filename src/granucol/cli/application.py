"""The typer application every command module registers itself on."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="granucol",
    help="Granular columns in tubes: Janssen, Fourier-Bessel, FEM and the mobilization force.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
