"""Cap hardening from the triaxial flowmeter test (thesis 4.3.2-4.3.3, eqs 4.12-4.14, Fig 4.13).

The cell pressure (the hydrostatic stress sigma_hyd, compression positive) is
raised at a steady rate while a flowmeter reads the air Q(t) leaving the
specimen of initial volume V0. The volume of air expelled is the pore volume
lost, so (eqs 4.12-4.13)

    eps_v^p(t) = (1 / V0) int_0^t Q dt'        (composite Simpson rule)

paired with sigma_hyd(t). Then eq 4.14, eps_v^p = W [1 - exp(-D sigma_hyd)],
is fitted by nonlinear least squares (the thesis found W = 0.28,
D = 7.25 /MPa "by trial and error"). The integral starts at the first row,
so the model is W [exp(-D p_0) - exp(-D p)] with p_0 the first cell pressure.
Only the loading part (rows up to the peak cell pressure) is used.

Uncertainty: the cumulative integral's errors are correlated, so the
covariance of the strain fit would understate them. Instead a residual
bootstrap on the flow readings: the relative residuals of Q about a smooth
(Savitzky-Golay) curve, inflated for the noise the smoothing absorbs, are
resampled, the flow re-integrated and W, D refitted
(fixed seed). A systematic flowmeter calibration error (the thesis's meter
reads +-5 %) scales W and is not included; it is beyond what the data show.

The air flow measures every change of pore volume, elastic compression of
the skeleton included; like the thesis we attribute all of it to eps_v^p.

CSV format (more columns may follow)::

    time_s,flow_rate_mL_per_min,cell_pressure_MPa

with the specimen volume from ``--volume`` or a metadata line
``# specimen_volume: 196.35 cm^3``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.optimize import least_squares
from scipy.signal import savgol_coeffs, savgol_filter

from granucol.errors import InputError
from granucol.identification.stats import Estimate
from granucol.identification.tables import Column, Table, read_table

COLUMNS = (
    Column("time", "s"),
    Column("flow_rate", "mL_per_min"),
    Column("cell_pressure", "MPa"),
)
ML_PER_MIN_TO_MM3_PER_S = 1000.0 / 60.0
MIN_POINTS = 6
#: least D (p_max - p_0) for which W and D of eq 4.14 are separately identifiable (the curve
#: must bend: 0.1 is a 5 % departure from the straight line at p_max; the thesis has 2.9)
MIN_SATURATION = 0.1


def hardening_law(p: np.ndarray | float, W: float, D: float) -> np.ndarray:
    """Eq 4.14: eps_v^p = W [1 - exp(-D p)], p the hydrostatic stress (MPa, compression)."""
    return W * (1.0 - np.exp(-D * np.asarray(p, dtype=float)))


def plastic_volumetric_strain(time: np.ndarray, flow: np.ndarray, volume: float) -> np.ndarray:
    """Eq 4.13: (1/V0) int Q dt by the composite Simpson rule; flow in mm^3/s, V0 in mm^3."""
    return cumulative_simpson(flow, x=time, initial=0.0) / volume


def _fit_W_D(p: np.ndarray, eps: np.ndarray, x0: np.ndarray) -> Any:
    p0 = p[0]

    def residuals(x: np.ndarray) -> np.ndarray:
        W, D = x
        return W * (np.exp(-D * p0) - np.exp(-D * p)) - eps

    return least_squares(residuals, x0, bounds=([1e-9, 1e-9], [np.inf, np.inf]), x_scale="jac")


def _initial_guess(p: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """Best of a few D values, W then linear."""
    best = None
    span = max(float(p.max() - p[0]), 1e-12)
    for D in np.geomspace(0.3 / span, 30.0 / span, 13):
        basis = np.exp(-D * p[0]) - np.exp(-D * p)
        W = float(basis @ eps / (basis @ basis))
        cost = float(np.sum((W * basis - eps) ** 2))
        if W > 0 and (best is None or cost < best[0]):
            best = (cost, W, D)
    if best is None:
        return np.array([max(float(eps.max()), 1e-6), 3.0 / span])
    return np.array([best[1], best[2]])


@dataclass(frozen=True)
class HardeningFit:
    W: Estimate
    D: Estimate  # per MPa
    correlation: float
    volume: float  # mm^3
    time: np.ndarray
    cell_pressure: np.ndarray
    flow_rate: np.ndarray  # mm^3/s
    eps_vp: np.ndarray
    n_bootstrap: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "W": self.W.value,
            "D": self.D.value,
            "correlation_W_D": self.correlation,
            "specimen_volume_mm3": self.volume,
            "eps_vp_final": float(self.eps_vp[-1]),
            "cell_pressure_max_MPa": float(self.cell_pressure.max()),
            "n_points": int(self.time.size),
            "n_bootstrap": self.n_bootstrap,
            "units": {"W": "", "D": "1/MPa", "specimen_volume_mm3": "mm^3"},
            "uncertainty": {"W": self.W.to_dict(), "D": self.D.to_dict()},
        }


def fit_flowmeter(
    table: Table, volume: float | None = None, n_bootstrap: int = 200, seed: int = 0
) -> HardeningFit:
    """W and D of eq 4.14 from a flowmeter record; ``volume`` in mm^3 (else metadata)."""
    if volume is None:
        volume = table.meta_quantity("specimen_volume", "volume")
    if volume is None:
        raise InputError(
            "the specimen volume is needed: give it (e.g. 196 cm^3) or a metadata line "
            "'# specimen_volume: 196 cm^3' in the file",
            field="volume",
        )
    if not volume > 0:
        raise InputError(f"must be > 0, got {volume:g} mm^3", field="volume")
    t = table["time_s"]
    q = table["flow_rate_mL_per_min"] * ML_PER_MIN_TO_MM3_PER_S
    p = table["cell_pressure_MPa"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise table.error(
            f"{table.row_label(int(bad[0]) + 1)}, column 'time_s': times must increase"
        )
    bad = np.flatnonzero(q < 0)
    if bad.size:
        raise table.error(
            f"{table.row_label(int(bad[0]))}, column 'flow_rate_mL_per_min': must be >= 0"
        )
    stop = int(np.argmax(p)) + 1  # loading part only
    t, q, p = t[:stop], q[:stop], p[:stop]
    if t.size < MIN_POINTS:
        raise table.error(
            f"too few points: {t.size} rows up to the peak cell pressure (need {MIN_POINTS})"
        )
    if not p[-1] > p[0]:
        raise table.error("the cell pressure does not rise: no loading in the record")
    eps = plastic_volumetric_strain(t, q, volume)
    if not eps[-1] > 0:
        raise table.error("no air flow recorded: the plastic volumetric strain stays 0")
    x0 = _initial_guess(p, eps)
    sol = _fit_W_D(p, eps, x0)
    W, D = (float(v) for v in sol.x)
    if D * float(p[-1] - p[0]) < MIN_SATURATION:
        # eps_v^p ~ W D (p - p0): only the product W D is determined, not W and D apart
        raise table.error(
            f"the plastic volumetric strain does not level off up to {p[-1]:g} MPa "
            f"(D (p_max - p_0) = {D * float(p[-1] - p[0]):.3g} < {MIN_SATURATION:g}): "
            "W and D of eq 4.14 cannot be told apart; load to a higher cell pressure"
        )

    # residual bootstrap on the flow readings: residuals about a smooth curve, relative to
    # the reading (the meter's error is a fraction of the reading), floored at 5 % of the peak
    window = min(21, t.size if t.size % 2 else t.size - 1)  # odd, >= 5 as t.size >= 6
    smooth = np.clip(savgol_filter(q, window, 2), 0.0, None)
    scale = np.maximum(smooth, 0.05 * float(smooth.max()) + 1e-300)
    rel = (q - smooth) / scale
    rel -= rel.mean()
    # the smoothing absorbs part of the noise: residual variance is (1 - c0) sigma^2, with c0
    # the central Savitzky-Golay weight (a projection: sum c^2 = c0); undo that shrinkage
    c0 = float(savgol_coeffs(window, 2)[window // 2])
    rel /= np.sqrt(1.0 - c0)
    rng = np.random.default_rng(seed)
    reps = np.empty((n_bootstrap, 2))
    for i in range(n_bootstrap):
        q_star = smooth + scale * rng.choice(rel, size=rel.size, replace=True)
        eps_star = plastic_volumetric_strain(t, q_star, volume)
        reps[i] = _fit_W_D(p, eps_star, sol.x).x
    W_est = Estimate.from_samples(W, reps[:, 0])
    D_est = Estimate.from_samples(D, reps[:, 1])
    corr = float(np.corrcoef(reps.T)[0, 1]) if n_bootstrap > 2 else math.nan
    return HardeningFit(W_est, D_est, corr, volume, t, p, q, eps, n_bootstrap)


def load_flowmeter(
    path: str | Path, volume: float | None = None, n_bootstrap: int = 200, seed: int = 0
) -> HardeningFit:
    return fit_flowmeter(read_table(path, COLUMNS, min_rows=MIN_POINTS), volume, n_bootstrap, seed)
