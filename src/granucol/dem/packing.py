"""``dem fill``: grains placed on a loose lattice in the tube and settled under gravity.

The solid density follows from the bulk unit weight and the packing actually
reached: the grains are settled with a provisional density, the packing
fraction phi is measured, and the density is set to gamma / (g phi) before a
short relaxation (a static packing of Hookean grains depends on the density
only through overlaps of order m g / kn, which stay below 1 % of d).
"""

from __future__ import annotations

import math

import numpy as np

from granucol.dem.column import Column, Packing
from granucol.dem.engine import GRAVITY
from granucol.dem.params import DemParameters

#: packing fraction assumed to size the pour (the extra grains are removed at the top)
PHI_GUESS = 0.62
#: gamma (N/mm^3) -> density (kg/m^3) at phi = 1
_DENSITY_PER_UNIT_WEIGHT = 1e9 / GRAVITY


def initial_positions(p: DemParameters, count: int, rng: np.random.Generator
                      ) -> tuple[np.ndarray, np.ndarray]:
    """``count`` grains with diameters uniform in d (1 +- spread) on a jittered simple cubic
    lattice inside the tube, lowest layers first (mm)."""
    spacing = 1.05 * p.d_max
    reach = p.radius - 0.5 * spacing
    n = int(reach / spacing) + 1
    grid = np.arange(-n, n + 1) * spacing
    gx, gy = np.meshgrid(grid, grid)
    inside = np.hypot(gx, gy) <= reach
    layer = np.column_stack([gx[inside], gy[inside]])
    if len(layer) == 0:
        layer = np.zeros((1, 2))
    layers = math.ceil(count / len(layer))
    points = []
    for k in range(layers):
        z = 0.5 * spacing + k * spacing
        points.append(np.column_stack([layer, np.full(len(layer), z)]))
    x = np.vstack(points)[:count]
    diameters = p.diameter * (1.0 + p.spread * rng.uniform(-1.0, 1.0, count))
    slack = 0.5 * (spacing - diameters)[:, None]
    x = x + rng.uniform(-1.0, 1.0, (count, 3)) * slack * np.array([1.0, 1.0, 0.5])
    # keep every grain inside the tube after the jitter
    rho = np.hypot(x[:, 0], x[:, 1])
    limit = p.radius - 0.5 * diameters - 1e-3 * p.diameter
    scale = np.where(rho > limit, limit / np.maximum(rho, 1e-12), 1.0)
    x[:, :2] *= scale[:, None]
    return x, diameters


def grains_for(p: DemParameters, height: float) -> int:
    return max(1, math.ceil(PHI_GUESS * p.area * height / p.mean_grain_volume * 1.08))


def packing_fraction(positions: np.ndarray, diameters: np.ndarray, radius: float,
                     low: float, high: float) -> float:
    """Solid fraction of the slab low < z < high (grains cut exactly by the two planes)."""
    r = diameters / 2
    z = positions[:, 2]
    h_low = np.clip(z + r - low, 0.0, 2 * r)  # the part above the lower plane
    h_high = np.clip(z + r - high, 0.0, 2 * r)  # the part above the upper plane

    def cap(h):
        return math.pi * h**2 * (3 * r - h) / 3

    volume = cap(h_low) - cap(h_high)
    return float(volume.sum() / (math.pi * radius**2 * (high - low)))


def fill(p: DemParameters, height: float | None = None, *, threads: int = 1,
         on_block=None, max_time: float = 3.0) -> Packing:
    """Pour and settle a column of nominal ``height`` (mm, default the case's length)."""
    height = p.length if height is None else height
    rng = np.random.default_rng(p.seed)
    count = grains_for(p, height)
    x, diameters = initial_positions(p, count, rng)
    provisional = p.unit_weight * _DENSITY_PER_UNIT_WEIGHT / PHI_GUESS
    with Column(p, x, diameters, provisional, threads=threads) as column:
        column.session(f"velocity grains create 1e-4 {p.seed} dist gaussian mom yes rot no")
        fall = math.sqrt(2 * float(x[:, 2].max()) * 1e-3 / GRAVITY)
        column.relax(max_time=max_time, min_time=1.5 * fall, on_block=on_block)
        column.delete_above(height - 0.5 * p.diameter)
        positions, dia, _ = column.state()
        # the height of the same grains with a flat top, from the bulk solid fraction
        top = float((positions[:, 2] + dia / 2).max())
        phi = packing_fraction(positions, dia, p.radius, p.d_max, max(top - 2 * p.d_max,
                                                                    1.5 * p.d_max))
        volume = float((math.pi / 6 * dia**3).sum())
        equivalent_height = volume / (phi * p.area)
        density = p.unit_weight * _DENSITY_PER_UNIT_WEIGHT / phi
        column.session(f"set group grains density {density:.10g}")
        column.weight = float(column.grain_masses().sum() * GRAVITY)
        column._dirty = True
        column.relax(max_time=0.5 * max_time, min_time=0.05, on_block=on_block)
        positions, dia, _ = column.state()
        steps = column.session.lmp.extract_global("ntimestep")
        overlap = column.max_overlap()
    return Packing(positions, dia, density, equivalent_height, phi, p.seed,
                   info={"steps": int(steps), "timestep": column.dt, "max_overlap": overlap,
                         "grains_poured": count})
