"""Files of the DEM tests: particle snapshots (VTK through meshio), time series (netCDF)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granucol.io import atomic_path, write_netcdf


def write_snapshot(path: Path, positions: np.ndarray, diameters: np.ndarray,
                   velocities: np.ndarray | None = None) -> Path:
    """Grains as a VTU point cloud (ParaView: Glyph > Sphere, scale by ``diameter``), mm."""
    import meshio

    n = len(diameters)
    point_data = {"diameter": np.asarray(diameters, float)}
    if velocities is not None:
        point_data["velocity"] = np.asarray(velocities, float)
    mesh = meshio.Mesh(np.asarray(positions, float), [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data=point_data)
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return Path(path)


def samples_dataset(samples, coordinate: np.ndarray, name: str, attrs: dict):
    import xarray as xr

    def col(attr):
        return (name, np.array([getattr(s, attr) for s in samples], float))

    return xr.Dataset(
        {"time": col("time"), "tube_force": col("tube"), "bottom_force": col("bottom"),
         "plate_force": col("plate"), "total_force": col("total"), "weight": col("weight"),
         "momentum_rate": col("momentum_rate"), "kinetic_energy": col("kinetic_energy"),
         "max_overlap": col("max_overlap"), "top_z": col("top_z")},
        coords={name: coordinate}, attrs={**attrs, "units": "N, mm, s; forces on the grains, "
                                          "+z up; overlap over the mean diameter"})


def write_series(path: Path, dataset) -> Path:
    return write_netcdf(path, dataset)


def with_profiles(dataset, profiles: dict, attrs: dict | None = None):
    """``dataset`` with the wall's and the section's profiles on a ``z`` dimension (mm,
    MPa): ``sigma_r_<state>``, ``tau_<state>``, ``sigma_z_<state>``, ``grains_<state>`` and
    ``packing_fraction_<state>`` for each :class:`granucol.dem.profiles.Profile` of
    ``profiles`` (the same slices), over the slices the first holds grains in."""
    if not profiles:
        return dataset
    first = next(iter(profiles.values()))
    keep = first.occupied
    out = dataset.assign_coords(z=first.z[keep])
    for state, q in profiles.items():
        for name, values in (("sigma_r", q.sigma_r), ("tau", q.tau), ("sigma_z", q.sigma_z),
                             ("grains", q.grains), ("packing_fraction", q.packing_fraction)):
            out[f"{name}_{state}"] = ("z", np.asarray(values, float)[keep])
    out.attrs.update({"profile_units": "z mm; sigma_r, tau, sigma_z MPa (compression "
                      "positive; tau the tube's axial stress on the grains, + up)",
                      "profile_bin_mm": first.bin, **(attrs or {})})
    return out
