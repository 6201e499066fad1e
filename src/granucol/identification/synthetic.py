"""SYNTHETIC example lab data generated from the thesis's fitted values.

The thesis prints no raw data. These generators draw data sets with realistic
scatter from the values the thesis reports (mu = 0.36, M = 21.5 MPa,
E = 15 MPa, phi = 37 deg, c = 0, W = 0.28, D = 7.25 /MPa, 100 g filling
3.28 cm of the 75 mm tube, particle density 1.8 g/cm^3), so that the fits
can be shown to recover them. They are not measurements.

Regenerate the shipped files (fixed seed)::

    python -m granucol.identification.synthetic src/granucol/identification/data
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from granucol.io import write_text

SEED = 2006

#: the generating ("true") parameters
TRUE = {
    "mu": 0.36,
    "M": 21.5,
    "E": 15.0,
    "phi_deg": 37.0,
    "cohesion": 0.0,
    "W": 0.28,
    "D": 7.25,
    "mass_g": 100.0,
    "fill_depth_mm": 32.8,
    "tube_diameter_mm": 75.0,
    "particle_density_g_per_cm3": 1.8,
}

TUBE_RADIUS_MM = 37.5
SENSOR_DIAMETER_MM = 9.5
LAYER_HEIGHT_MM = 50.0
SPECIMEN_VOLUME_MM3 = float(np.pi * 25.0**2 * 100.0)  # 50 mm x 100 mm triaxial specimen

FILES = {
    "friction": "friction.csv",
    "oedometer": "oedometer.csv",
    "triaxial": "triaxial.csv",
    "failure": "failure.csv",
    "flowmeter": "flowmeter.csv",
    "weight_volume": "weight_volume.csv",
}

Columns = dict[str, np.ndarray]


def radial_stress_true(x: np.ndarray) -> np.ndarray:
    """The generating regression of Fig 4.2 (MPa): slightly concave, K ~ 0.45."""
    return 0.47 * x - 0.5 * x**2


def friction(rng: np.random.Generator, scatter: float = 0.25,
             radial_stress: Callable[[np.ndarray], np.ndarray] = radial_stress_true) -> Columns:
    """4 axial stress levels x 5 repetitions x 4 sensors (thesis 4.1.3); ``radial_stress``
    the generating sigma_r(sigma_z) (MPa)."""
    levels = np.array([0.04, 0.08, 0.12, 0.16])
    depths = np.array([10.0, 20.0, 30.0, 40.0])
    sensor_area = np.pi * (SENSOR_DIAMETER_MM / 2) ** 2
    wall_area = 2 * np.pi * TUBE_RADIUS_MM * LAYER_HEIGHT_MM
    rows: dict[str, list[float]] = {k: [] for k in (
        "axial_stress_MPa", "sensor_depth_mm", "sensor_radial_force_N",
        "critical_tube_weight_N", "test")}
    test = 0
    for x in levels:
        sr = radial_stress(np.array(x))
        for _ in range(5):
            test += 1
            tau = TRUE["mu"] * sr * (1 + 0.08 * rng.standard_normal())
            weight = tau * wall_area
            for z in depths:
                reading = max(sr * (1 + scatter * rng.standard_normal()), 0.05 * sr)
                rows["axial_stress_MPa"].append(x)
                rows["sensor_depth_mm"].append(z)
                rows["sensor_radial_force_N"].append(reading * sensor_area)
                rows["critical_tube_weight_N"].append(weight)
                rows["test"].append(test)
    return {k: np.array(v) for k, v in rows.items()}


def _load_unload(
    rng: np.random.Generator, modulus: float, peak: float, strain_at_peak: float, b: float
) -> tuple[np.ndarray, np.ndarray]:
    """Loading eps = s/m + a (1 - exp(-b s)), linear unloading with slope m; with noise."""
    a = (strain_at_peak - peak / modulus) / (1 - np.exp(-b * peak))
    s_load = np.linspace(0.0, peak, 26)
    e_load = s_load / modulus + a * (1 - np.exp(-b * s_load))
    s_unload = np.linspace(peak, 0.0, 16)[1:]
    e_unload = e_load[-1] - (peak - s_unload) / modulus
    s = np.concatenate([s_load, s_unload]) + 0.0005 * rng.standard_normal(41)
    e = np.concatenate([e_load, e_unload]) + 2e-5 * rng.standard_normal(41)
    return np.clip(e, 0, None), np.clip(s, 0, None)


def oedometer(rng: np.random.Generator, n_samples: int = 10) -> Columns:
    """10 specimens loaded to 0.1 MPa and unloaded (Fig 4.9), M scattered 4 % between them."""
    cols: dict[str, list[np.ndarray]] = {"axial_strain": [], "axial_stress_MPa": [], "sample": []}
    moduli = TRUE["M"] * (1 + 0.04 * rng.standard_normal(n_samples))
    for i, m in enumerate(moduli):
        e, s = _load_unload(rng, m, 0.1, 0.02, 30.0)
        cols["axial_strain"].append(e)
        cols["axial_stress_MPa"].append(s)
        cols["sample"].append(np.full(e.size, i + 1.0))
    return {k: np.concatenate(v) for k, v in cols.items()}


def triaxial(rng: np.random.Generator, n_samples: int = 3) -> Columns:
    """3 triaxial load-unload tests to a piston stress of 0.1 MPa (Fig 4.10)."""
    cols: dict[str, list[np.ndarray]] = {
        "axial_strain": [], "axial_stress_MPa": [], "cell_pressure_MPa": [], "sample": []}
    moduli = TRUE["E"] * (1 + 0.04 * rng.standard_normal(n_samples))
    cells = [0.05, 0.10, 0.15]
    for i, m in enumerate(moduli):
        e, piston = _load_unload(rng, m, 0.1, 0.033, 20.0)
        cell = cells[i % len(cells)]
        cols["axial_strain"].append(e)
        cols["axial_stress_MPa"].append(piston + cell)
        cols["cell_pressure_MPa"].append(np.full(e.size, cell))
        cols["sample"].append(np.full(e.size, i + 1.0))
    return {k: np.concatenate(v) for k, v in cols.items()}


def failure(rng: np.random.Generator, scatter: float = 0.05) -> Columns:
    """4 cell pressures x 2 repetitions; peak deviator scattered 5 % (Fig 4.12)."""
    s3 = np.repeat([0.05, 0.10, 0.20, 0.30], 2)
    sin = np.sin(np.radians(TRUE["phi_deg"]))
    n_phi = (1 + sin) / (1 - sin)
    deviator = s3 * (n_phi - 1) + 2 * TRUE["cohesion"] * np.sqrt(n_phi)
    s1 = s3 + deviator * (1 + scatter * rng.standard_normal(s3.size))
    return {"cell_pressure_MPa": s3, "peak_axial_stress_MPa": s1}


def flowmeter(rng: np.random.Generator, scatter: float = 0.03) -> Columns:
    """Cell pressure ramped 0 -> 0.4 MPa in 600 s, flow read every 2 s with 3 % scatter."""
    t = np.arange(0.0, 600.0 + 1e-9, 2.0)
    rate = 0.4 / 600.0
    p = rate * t
    q = SPECIMEN_VOLUME_MM3 * TRUE["W"] * TRUE["D"] * np.exp(-TRUE["D"] * p) * rate  # mm^3/s
    q_read = q * (1 + scatter * rng.standard_normal(t.size)) * 60.0 / 1000.0  # mL/min
    p_read = p + 0.0002 * rng.standard_normal(t.size)
    p_read[0] = 0.0
    return {
        "time_s": t,
        "flow_rate_mL_per_min": q_read,
        "cell_pressure_MPa": np.maximum.accumulate(np.clip(p_read, 0, None)),
    }


def weight_volume(rng: np.random.Generator, n_fills: int = 10) -> Columns:
    """10 fills of 100 g; depth scattered 0.5 mm about 32.8 mm (thesis 2.4.3)."""
    return {
        "mass_g": np.full(n_fills, TRUE["mass_g"]),
        "fill_depth_mm": TRUE["fill_depth_mm"] + 0.5 * rng.standard_normal(n_fills),
        "tube_diameter_mm": np.full(n_fills, TRUE["tube_diameter_mm"]),
        "particle_density_g_per_cm3": np.full(n_fills, TRUE["particle_density_g_per_cm3"]),
    }


GENERATORS = {
    "friction": friction,
    "oedometer": oedometer,
    "triaxial": triaxial,
    "failure": failure,
    "flowmeter": flowmeter,
    "weight_volume": weight_volume,
}

METADATA = {
    "friction": {"sensor_diameter": f"{SENSOR_DIAMETER_MM} mm",
                 "layer_height": f"{LAYER_HEIGHT_MM} mm"},
    "flowmeter": {"specimen_volume": f"{SPECIMEN_VOLUME_MM3 / 1000:.4f} cm^3"},
}


def generate(seed: int = SEED) -> dict[str, Columns]:
    """Every data set, each from its own stream of one seeded generator."""
    streams = np.random.SeedSequence(seed).spawn(len(GENERATORS))
    return {
        name: gen(np.random.default_rng(stream))
        for (name, gen), stream in zip(GENERATORS.items(), streams, strict=True)
    }


def csv_text(name: str, columns: Mapping[str, np.ndarray], seed: int = SEED) -> str:
    lines = [
        f"# SYNTHETIC {name} data, not a measurement: drawn by granucol.identification.synthetic "
        f"(seed {seed}) from the thesis's fitted values with scatter",
    ]
    lines += [f"# {k}: {v}" for k, v in METADATA.get(name, {}).items()]
    lines.append(",".join(columns))
    data = np.column_stack([np.asarray(v, dtype=float) for v in columns.values()])
    lines += [",".join(f"{x:.7g}" for x in row) for row in data]
    return "\n".join(lines) + "\n"


def write(folder: str | Path, seed: int = SEED) -> list[Path]:
    folder = Path(folder)
    paths = []
    for name, cols in generate(seed).items():
        paths.append(write_text(folder / FILES[name], csv_text(name, cols, seed)))
    return paths


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else Path(__file__).parent / "data"
    for path in write(folder):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
