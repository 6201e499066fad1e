"""The analysis report: one self-contained HTML page for a case.

It runs the reference analyses (Janssen, Fourier-Bessel with its K(z)
iterations, material-point tests, the FEM long column and uniaxial strain
test, the mobilization force, the mobilization after a load history, the
discrete element cross-check from a stored run), embeds every figure as a PNG
data URI, and
collects the table of thesis numbers against ours from the numbers it has
just computed. Sections are plain functions ``(case, quick) -> Section`` in
:mod:`granucol.report.sections`, listed with their titles in :data:`SECTIONS`;
an entry that is not a section function is an error (:class:`SectionNotFound`)
found before any analysis runs, never silently left out of the report.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from granucol.cases import Case
from granucol.errors import ConvergenceError
from granucol.report.html import render_html
from granucol.report.model import Row, Section, fmt
from granucol.report.sections.dem import dem_section
from granucol.report.sections.dem_coarse import dem_coarse_section
from granucol.report.sections.fem import fem_long_column_section, fem_uniaxial_section
from granucol.report.sections.fourier_bessel import fourier_bessel_section
from granucol.report.sections.gap import gap_section
from granucol.report.sections.history import history_section
from granucol.report.sections.janssen import janssen_section
from granucol.report.sections.material_point import material_point_section
from granucol.report.sections.mobilization import mobilization_section

SectionFunction = Callable[[Case, bool], Section]

#: (section function, title shown in the progress bar), in the order of the page
SECTIONS: list[tuple[SectionFunction, str]] = [
    (janssen_section, "Janssen's analysis"),
    (fourier_bessel_section, "Fourier-Bessel solution"),
    (material_point_section, "Material-point tests"),
    (fem_long_column_section, "FEM long elastic column"),
    (fem_uniaxial_section, "FEM uniaxial strain test"),
    (mobilization_section, "Mobilization force by FEM"),
    (history_section, "Mobilization after a load history"),
    (gap_section, "Why the experiments are 3-5 x the models"),
    (dem_section, "Discrete element cross-check"),
    (dem_coarse_section, "DEM coarse graining"),
]


class SectionNotFound(LookupError):
    """An entry of :data:`SECTIONS` is not a section function: the installation is broken."""


def _checked(entry: object) -> tuple[SectionFunction, str]:
    func, title = entry if isinstance(entry, tuple) and len(entry) == 2 else (entry, "?")
    if not callable(func):
        raise SectionNotFound(f"report section {func!r} ({title}) cannot be found: not a "
                              "function")
    return func, str(title)


def run_sections(case: Case, quick: bool = False,
                 on_section: Callable[[str], None] | None = None,
                 dem: bool = False) -> list[Section]:
    """Every section of :data:`SECTIONS` on ``case``, in order (``on_section(title)`` first).

    ``dem``: the discrete element section runs the full cross-check on the case (LAMMPS,
    minutes to an hour) instead of reading the stored run bundled with granucol.
    """
    import matplotlib

    functions = [_checked(entry) for entry in SECTIONS]  # all, before any work
    matplotlib.rcParams["figure.max_open_warning"] = 0  # figures are closed when rendered
    sections = []
    for func, title in functions:
        if on_section:
            on_section(title)
        start = time.perf_counter()
        try:
            sec = (func(case, quick, full=True) if dem and func is dem_section
                   else func(case, quick))
        except ConvergenceError as exc:  # exit 3, naming the section that stopped
            raise ConvergenceError(f"report section '{title}': {exc}") from exc
        sec.seconds = time.perf_counter() - start
        sections.append(sec)
    return sections


__all__ = ["SECTIONS", "Row", "Section", "SectionNotFound", "fmt", "render_html",
           "run_sections"]
