"""docs/reproduction.md is the regression suite: its numbers are tied to the code here.

For every row of :data:`reproduction_rows.ROWS` two tests run:

- ``test_doc_prints``: the table line (found by a substring occurring in one line only, under
  the right ``##`` section) still prints each number, so the doc cannot drift silently;
- ``test_recomputes``: each number is recomputed through the CLI in-process
  (``granucol.cli.run([..., "--json"])``) or the public API, and the computed value rounded to
  the printed digits is the printed number. Round-off-level numbers (force-balance errors of
  1e-14 and below, which depend on BLAS and platform) are checked as bounds (at most ten times
  the printed value); the Appendix-B cap's numbers, whose last digits move with the BLAS kernel
  through its loose regula falsi, within the tolerance that algorithm promises (10 CONV).
  Where a row has a physical check (closed form of eq 6.7, sigma_r = K sigma_z, Mohr-Coulomb
  failure ratio, p / K for the elastic volumetric strain, Vieta for the second root of eq 4.6,
  weight-volume relations, force balance of the FE column, linearity in the support stress,
  CoV = std / mean ...), it runs with the comparison.

Rows whose computation takes more than ~5 s on the 2-core development machine are marked
``slow`` (FEM long column and its variants, uniaxial strain with penalty contact, FEM
mobilization, studies). Numbers the code no longer reproduces are strict ``xfail`` with the
measured value in the reason (the doc or the code must be fixed, then the xfail removed).

Table lines covered per section (56 lines, 197 printed numbers): Janssen 5, Fourier-Bessel 10,
constitutive 9, identification 14, FEM 8, FEM mobilization 6 (with the Fourier-Bessel K(z)
mobilization line and the force-controlled row, cap and elastic), studies 4. Measured on the
2-core development machine, serial: the default part 8 s, the slow part 51 s (both halves of
the force-controlled row included): ``pytest -q -n 0 tests/test_reproduction.py``, and the
same with ``-m slow``.

Excluded rows, and why:

- figures and timings: Fig 2.9 curves (its printed numbers are covered), Figs 6.4-6.9 surfaces
  and the FE side-by-side plots, Figs 6.11-6.14 plots, the Fourier-Bessel vectorization
  benchmark, the FEM mobilization benchmark (its time, and its counts, which `python
  benchmarks/bench_mobilization.py` prints), the Dask speed-up benchmark, the full report (time,
  figure count, size);
- rows whose command is a dedicated test that already asserts the claim (tolerances, not
  printed values): eq 2.16 gamma R / 2 (tests/test_janssen.py), u_r(R, z) round-off
  (tests/test_fourier_bessel.py), the FE mesh-convergence and convergence-rate rows
  (`pytest -m slow tests/fem/test_fem_long_column.py`, minutes), the Newton residual sequence
  (tests/fem/test_fem_newton.py; the iteration counts of the same row are covered), the sliding
  block (tests/fem/test_fem_friction.py), Fig 6.21 exponential in L
  (tests/test_mobilization_fem.py);
- none for its cost: the force-controlled mobilization row, 6.3.1, is a slow row with both
  halves (its elastic run takes 13 s, 1,259 Newton iterations);
- thesis values the doc marks as not reproduced (errata: FEM cap 0.0380 / 0.0234 / 0.0087,
  "40 times", p_axial ~ 0.07, void ratio 1.56 ...) are not ours to recompute.
"""

from __future__ import annotations

import re
from decimal import Decimal

import pytest

from reproduction_rows import DOC, ROWS, SECTIONS, Row, agrees


def _lines_by_section() -> list[tuple[str, str]]:
    section, lines = "", []
    for line in DOC.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            section = line[3:]
        lines.append((section, line))
    return lines


LINES = _lines_by_section()


def _params(rows, marks_for):
    return [pytest.param(row, id=row.id, marks=marks_for(row)) for row in rows]


def _recompute_marks(row: Row):
    marks = [pytest.mark.slow] if row.slow else []
    if row.mismatch:
        marks.append(pytest.mark.xfail(strict=True, reason=row.mismatch))
    return marks


def number_pattern(printed: str) -> re.Pattern[str]:
    """The printed number as a whole token (0.15 does not match 0.151 or 10.15)."""
    return re.compile(r"(?<![\d.])" + re.escape(printed) + r"(?![\d])")


@pytest.mark.parametrize("row", _params(ROWS, lambda row: []))
def test_doc_prints(row: Row):
    hits = [(section, line) for section, line in LINES if row.line in line]
    assert len(hits) == 1, f"{row.line!r} must identify one line of {DOC.name}, found {len(hits)}"
    section, line = hits[0]
    assert section.startswith(SECTIONS[row.section]), (section, row.section)
    for value in row.values:
        assert number_pattern(value.printed).search(line), f"{value.printed} not in: {line}"


@pytest.mark.parametrize("row", _params(ROWS, _recompute_marks))
def test_recomputes(row: Row):
    failures = []
    for value in row.values:
        try:
            computed = value.get()
        except Exception as error:  # report every value of the row, not the first failure only
            failures.append(f"printed {value.printed}: {type(error).__name__}: {error}")
            continue
        if not value.holds(computed):
            failures.append(f"printed {value.printed}, computed {computed!r}")
    assert not failures, "; ".join(failures)
    if row.physics is not None:
        row.physics()


@pytest.mark.parametrize(("printed", "value", "expected"), [
    ("0.038779", 0.03877901348, True), ("0.0388", 0.03877901348, True),
    ("0.0387", 0.03877901348, False), ("0.03", 0.0339, True), ("0.03", 0.0351, False),
    ("4.2e-6", 4.197e-6, True), ("4.2e-6", 4.095e-6, False), ("294", 294.12, True),
    ("-0.01463", -0.0146295, True), ("0.2000", 0.20010, False), ("1280", 1280, True),
])
def test_agrees_rounds_to_the_printed_digits(printed, value, expected):
    assert agrees(printed, value) is expected
    assert Decimal(printed)  # every printed number parses


def test_every_section_is_covered():
    assert {row.section for row in ROWS} == set(SECTIONS)
    assert len({row.id for row in ROWS}) == len(ROWS)
