"""Weight-volume relations of a dry granular fill (thesis 2.4.2-2.4.3, eqs 2.23-2.30).

A known mass of grains is poured into the tube; the fill depth gives the total
volume V = pi (D/2)^2 l, the particle density the solid volume V_s = m / rho_p.
With V_v = V - V_s (eq 2.23, dry: no water):

- void ratio e = V_v / V_s (eq 2.24), porosity n = V_v / V (eq 2.25),
  e = n / (1 - n) (eq 2.26);
- dry density m / V and unit weight gamma = m g / V (eq 2.27).

Erratum (eqs 2.28-2.29): 100 g, l = 3.28 cm, D = 7.5 cm and rho_p = 1.8 g/cm^3
give V = 144.9 cm^3, V_s = 55.6 cm^3, hence e = 1.61 and n = 0.617, not the
printed e = 1.56 and n = 0.61. The printed pair follows from rounding first
(V = 145, V_s = 56: n = 89/145 = 0.614, printed 0.61) and then e = n/(1-n)
with the rounded n = 0.61 (= 1.56). The density 0.69 g/cm^3 (eq 2.30) is right.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granucol.identification.stats import Estimate, mean_estimate
from granucol.identification.tables import Column, Table, read_table
from granucol.units import STANDARD_GRAVITY_MM_S2

COLUMNS = (
    Column("mass", "g"),
    Column("fill_depth", "mm"),
    Column("tube_diameter", "mm"),
    Column("particle_density", "g_per_cm3"),
)

#: g/cm^3 -> N/mm^3 (times standard gravity): 1 g/cm^3 = 1e-6 kg/mm^3
G_PER_CM3_TO_N_PER_MM3 = 1e-6 * STANDARD_GRAVITY_MM_S2 * 1e-3


@dataclass(frozen=True)
class WeightVolume:
    """Result of eqs 2.23-2.27 for one or more repeated fills (means over the fills)."""

    void_ratio: Estimate
    porosity: Estimate
    density_g_per_cm3: Estimate
    volume_cm3: Estimate
    solid_volume_cm3: Estimate
    n_fills: int

    @property
    def unit_weight(self) -> float:
        """gamma in N/mm^3 (internal units)."""
        return self.density_g_per_cm3.value * G_PER_CM3_TO_N_PER_MM3

    def to_dict(self) -> dict[str, Any]:
        d = self.density_g_per_cm3
        return {
            "void_ratio": self.void_ratio.value,
            "porosity": self.porosity.value,
            "density_g_per_cm3": d.value,
            "unit_weight": self.unit_weight,
            "unit_weight_kN_per_m3": self.unit_weight * 1e6,
            "volume_cm3": self.volume_cm3.value,
            "solid_volume_cm3": self.solid_volume_cm3.value,
            "n_fills": self.n_fills,
            "units": {"unit_weight": "N/mm^3", "volume_cm3": "cm^3"},
            "uncertainty": {
                "void_ratio": self.void_ratio.to_dict(),
                "porosity": self.porosity.to_dict(),
                "density_g_per_cm3": d.to_dict(),
                "unit_weight": {
                    "stderr": d.stderr * G_PER_CM3_TO_N_PER_MM3,
                    "ci95": [x * G_PER_CM3_TO_N_PER_MM3 for x in d.ci95],
                    "method": d.method,
                },
            },
        }


def weight_volume_relations(
    mass_g: float | np.ndarray,
    fill_depth_mm: float | np.ndarray,
    tube_diameter_mm: float | np.ndarray,
    particle_density_g_per_cm3: float | np.ndarray,
) -> dict[str, np.ndarray]:
    """Eqs 2.23-2.27 for each fill: volumes (cm^3), e, n and dry density (g/cm^3)."""
    m = np.asarray(mass_g, dtype=float)
    depth_cm = np.asarray(fill_depth_mm, dtype=float) / 10.0
    radius_cm = np.asarray(tube_diameter_mm, dtype=float) / 20.0
    rho_p = np.asarray(particle_density_g_per_cm3, dtype=float)
    volume = np.pi * radius_cm**2 * depth_cm  # V
    solids = m / rho_p  # V_s
    voids = volume - solids  # V_v (eq 2.23, dry)
    return {
        "volume_cm3": volume,
        "solid_volume_cm3": solids,
        "void_ratio": voids / solids,  # eq 2.24
        "porosity": voids / volume,  # eq 2.25
        "density_g_per_cm3": m / volume,  # eq 2.27 (divided by g)
    }


def fit_weight_volume(table: Table) -> WeightVolume:
    """Means over repeated fills; Student-t intervals when there are several fills."""
    cols = {c.header: table[c.header] for c in COLUMNS}
    for header, values in cols.items():
        bad = np.flatnonzero(values <= 0)
        if bad.size:
            raise table.error(f"{table.row_label(int(bad[0]))}, column '{header}': must be > 0")
    rel = weight_volume_relations(*cols.values())
    bad = np.flatnonzero(rel["void_ratio"] <= 0)
    if bad.size:
        raise table.error(
            f"{table.row_label(int(bad[0]))}: solid volume m/rho_p exceeds the fill volume "
            "(check mass, depth, diameter and particle density)"
        )
    n = len(table)

    def est(key: str) -> Estimate:
        values = rel[key]
        if n == 1:
            return Estimate.exact(float(values[0]))
        return mean_estimate(values, "fills")

    return WeightVolume(
        void_ratio=est("void_ratio"),
        porosity=est("porosity"),
        density_g_per_cm3=est("density_g_per_cm3"),
        volume_cm3=est("volume_cm3"),
        solid_volume_cm3=est("solid_volume_cm3"),
        n_fills=n,
    )


def load_weight_volume(path: str | Path) -> WeightVolume:
    """Read a weight-volume CSV (``mass_g,fill_depth_mm,tube_diameter_mm,...``) and fit it."""
    return fit_weight_volume(read_table(path, COLUMNS, min_rows=1))
