"""Elastic moduli from unloading branches (thesis 4.2, eqs 4.5-4.7, Figs 4.9-4.10).

Only unloading is elastic (eq 4.2: the plastic strains stay constant), so the
moduli are slopes of the unloading branches, which are found automatically:

- uniaxial strain (oedometer) test: sigma_z = M eps_z (eq 4.5), M the
  constrained modulus of eq 4.6;
- triaxial test at constant cell pressure: sigma_piston = sigma_axial -
  sigma_cell = E eps_axial (eq 4.7);
- nu from E and M by inverting eq 4.6 (:func:`poisson_from_E_M`).

Stresses and strains are compression-positive (as in the thesis's plots).

CSV formats (more columns may follow; an optional ``sample`` column holds
the specimen id when one file carries several specimens)::

    oedometer:  axial_strain,axial_stress_MPa
    triaxial:   axial_strain,axial_stress_MPa,cell_pressure_MPa

A branch starts where the stress has risen to a running maximum and then
dropped by more than ``reversal`` (default 10 %) of the file's stress range;
it ends at the following running minimum. Each branch gives one slope (least
squares); with several branches the modulus is their mean with a Student-t
interval (specimen-to-specimen scatter, as in the thesis's 10 oedometer
samples and 3 triaxial tests), with one branch the regression's covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granucol.constitutive.elastic import ElasticParameters, poisson_from_young_constrained
from granucol.errors import InputError
from granucol.identification.stats import Estimate, mean_estimate
from granucol.identification.tables import Column, Table, read_table

OEDOMETER_COLUMNS = (
    Column("axial_strain"),
    Column("axial_stress", "MPa"),
    Column("sample", "", required=False),
)
TRIAXIAL_COLUMNS = (
    Column("axial_strain"),
    Column("axial_stress", "MPa"),
    Column("cell_pressure", "MPa"),
    Column("sample", "", required=False),
)

MIN_BRANCH_POINTS = 3


def find_unloading_branches(
    stress: np.ndarray, reversal: float = 0.1, min_points: int = MIN_BRANCH_POINTS
) -> list[tuple[int, int]]:
    """Index ranges ``[start, stop)`` of the unloading branches of a load path.

    Hysteresis on the stress: a reversal is recognised only when the stress
    moves against the current direction by more than ``reversal`` times the
    stress range, so measurement noise does not split a branch.
    """
    s = np.asarray(stress, dtype=float)
    if s.size < min_points:
        return []
    tol = reversal * float(s.max() - s.min())
    if tol <= 0:
        return []
    branches: list[tuple[int, int]] = []
    loading = True
    i_ext = 0  # index of the running extreme
    for i in range(1, s.size):
        if loading:
            if s[i] >= s[i_ext]:
                i_ext = i
            elif s[i_ext] - s[i] > tol:
                start, loading, i_ext = i_ext, False, i
        else:
            if s[i] <= s[i_ext]:
                i_ext = i
            elif s[i] - s[i_ext] > tol:
                branches.append((start, i_ext + 1))
                loading, i_ext = True, i
    if not loading:
        branches.append((start, i_ext + 1))
    return [(a, b) for a, b in branches if b - a >= min_points]


@dataclass(frozen=True)
class Branch:
    sample: float | None
    start: int
    stop: int
    slope: float
    intercept: float
    stderr: float


def _slope(strain: np.ndarray, stress: np.ndarray) -> tuple[float, float, float]:
    """stress = a + m strain by least squares: (m, a, stderr of m)."""
    v = np.column_stack([np.ones_like(strain), strain])
    coef, *_ = np.linalg.lstsq(v, stress, rcond=None)
    resid = stress - v @ coef
    dof = max(strain.size - 2, 1)
    cov = float(resid @ resid) / dof * np.linalg.pinv(v.T @ v)
    return float(coef[1]), float(coef[0]), float(np.sqrt(cov[1, 1]))


@dataclass(frozen=True)
class ModulusFit:
    """A modulus (MPa) from the unloading branches of one file."""

    name: str  # "M" or "E"
    modulus: Estimate
    branches: list[Branch]
    strain: np.ndarray
    stress: np.ndarray  # the stress whose slope is the modulus (axial or piston), MPa
    sample: np.ndarray | None

    def to_dict(self) -> dict[str, Any]:
        return {
            self.name: self.modulus.value,
            "branches": [
                {
                    "sample": b.sample,
                    "rows": [b.start + 1, b.stop],
                    "slope": b.slope,
                    "stderr": b.stderr,
                }
                for b in self.branches
            ],
            "n_branches": len(self.branches),
            "units": {self.name: "MPa"},
            "uncertainty": {self.name: self.modulus.to_dict()},
        }


def fit_unloading_modulus(
    table: Table,
    strain: np.ndarray,
    stress: np.ndarray,
    name: str,
    reversal: float = 0.1,
) -> ModulusFit:
    """Slopes of every unloading branch (per sample) and their combination."""
    sample = table["sample"] if "sample" in table else None
    groups = [np.arange(len(table))] if sample is None else [
        np.flatnonzero(sample == sid) for sid in dict.fromkeys(sample.tolist())
    ]
    branches: list[Branch] = []
    for rows in groups:
        for a, b in find_unloading_branches(stress[rows], reversal):
            idx = rows[a:b]
            if np.ptp(strain[idx]) <= 0:
                continue
            m, c, se = _slope(strain[idx], stress[idx])
            sid = None if sample is None else float(sample[idx[0]])
            branches.append(Branch(sid, int(idx[0]), int(idx[-1]) + 1, m, c, se))
    if not branches:
        raise table.error(
            f"no unloading branch found: the stress never drops by more than {reversal:.0%} of "
            f"its range over at least {MIN_BRANCH_POINTS} rows (the {name} fit uses unloading "
            "only, eq 4.2)"
        )
    slopes = np.array([b.slope for b in branches])
    if np.any(slopes <= 0):
        bad = branches[int(np.argmin(slopes))]
        raise table.error(
            f"{table.row_label(bad.start)}: the unloading branch has a non-positive slope "
            f"({bad.slope:.3g} MPa); are strains compression-positive?"
        )
    if len(branches) == 1:
        b = branches[0]
        dof = b.stop - b.start - 2
        modulus = Estimate.normal(b.slope, b.stderr, "covariance", dof=dof)
    else:
        modulus = mean_estimate(slopes, "unloading branches")
    return ModulusFit(name, modulus, branches, strain, stress, sample)


def fit_oedometer(table: Table, reversal: float = 0.1) -> ModulusFit:
    """Constrained modulus M: slope of sigma_z against eps_z on unloading (eq 4.5)."""
    return fit_unloading_modulus(
        table, table["axial_strain"], table["axial_stress_MPa"], "M", reversal
    )


def fit_triaxial(table: Table, reversal: float = 0.1) -> ModulusFit:
    """Young's modulus E: slope of the piston stress against eps_axial on unloading (eq 4.7)."""
    piston = table["axial_stress_MPa"] - table["cell_pressure_MPa"]
    return fit_unloading_modulus(table, table["axial_strain"], piston, "E", reversal)


def load_oedometer(path: str | Path, reversal: float = 0.1) -> ModulusFit:
    return fit_oedometer(read_table(path, OEDOMETER_COLUMNS, min_rows=MIN_BRANCH_POINTS), reversal)


def load_triaxial(path: str | Path, reversal: float = 0.1) -> ModulusFit:
    return fit_triaxial(read_table(path, TRIAXIAL_COLUMNS, min_rows=MIN_BRANCH_POINTS), reversal)


# ------------------------------------------------------------------ Poisson


def constrained_modulus(E: float, nu: float) -> float:
    """Eq 4.6: M = E (1 - nu) / ((1 + nu)(1 - 2 nu)) (:class:`ElasticParameters`)."""
    return ElasticParameters(E, nu).M


def poisson_from_E_M(E: float, M: float) -> float:
    """Invert eq 4.6 for nu in [0, 0.5).

    M (1 + nu)(1 - 2 nu) = E (1 - nu) is the quadratic
    2 M nu^2 + (M - E) nu - (M - E) = 0. M >= E for every admissible nu
    (M/E has its minimum 1 at nu = 0); for M > E the roots have opposite
    signs, and the non-negative one is returned (the other lies in (-1, 0)).
    """
    if not (E > 0 and M > 0):
        raise InputError(f"E and M must be > 0, got E = {E:g}, M = {M:g} MPa")
    if M < E:
        raise InputError(
            f"M = {M:g} MPa < E = {E:g} MPa: no Poisson's ratio satisfies eq 4.6 (M >= E always)"
        )
    return poisson_from_young_constrained(E, M)


def poisson_estimate(E: Estimate, M: Estimate) -> Estimate:
    """nu from E and M with the delta method (E and M measured independently)."""
    nu = poisson_from_E_M(E.value, M.value)
    h = 1e-6
    dE = (poisson_from_E_M(E.value * (1 + h), M.value) - nu) / (E.value * h)
    dM = (poisson_from_E_M(E.value, M.value * (1 + h)) - nu) / (M.value * h)
    se = math.hypot(dE * E.stderr, dM * M.stderr)
    return Estimate.normal(nu, se, "delta method", lower=0.0, upper=0.5)
