"""Figures of the FE problems (thesis Figs 6.2-6.9 and 6.10-6.14).

Stresses compression-positive, z the depth below the loaded end (drawn
downwards), as in the thesis's plots.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from granucol.plots import pyplot

FIELD_LABELS = {
    "sigma_r": r"$\sigma_r$ [MPa]",
    "sigma_theta": r"$\sigma_\theta$ [MPa]",
    "sigma_z": r"$\sigma_z$ [MPa]",
    "tau_rz": r"$\tau_{rz}$ [MPa]",
    "u_r": r"$u_r$ [mm]",
    "u_z": r"$u_z$ [mm]",
}
FIG_NUMBERS = {
    "sigma_r": "6.4",
    "sigma_theta": "6.5",
    "sigma_z": "6.6",
    "tau_rz": "6.7",
    "u_r": "6.8",
    "u_z": "6.9",
}


def _plt():
    return pyplot()


def long_column_fields(comparison: dict[str, Any]) -> dict[str, Any]:
    """Per field: FE, Fourier-Bessel and their difference over (r, z), side by side."""
    plt = _plt()
    r, z = comparison["r"], comparison["z"]
    figures = {}
    for name, label in FIELD_LABELS.items():
        fe, ex, d = comparison["fe"][name], comparison["exact"][name], comparison["diff"][name]
        fig, axes = plt.subplots(1, 3, figsize=(11, 5), sharey=True, constrained_layout=True)
        finite = np.concatenate([fe[np.isfinite(fe)], ex[np.isfinite(ex)]])
        lo, hi = (float(np.percentile(finite, 1)), float(np.percentile(finite, 99)))
        for ax, data, title in ((axes[0], fe, "FE"), (axes[1], ex, "Fourier-Bessel")):
            m = ax.pcolormesh(r, z, data.T, shading="nearest", vmin=lo, vmax=hi, cmap="viridis")
            ax.set_title(f"{title}: {label}")
            ax.set_xlabel("r [mm]")
        fig.colorbar(m, ax=axes[:2], shrink=0.8)
        dmax = float(np.nanpercentile(np.abs(d), 99)) or 1.0
        m2 = axes[2].pcolormesh(r, z, d.T, shading="nearest", vmin=-dmax, vmax=dmax, cmap="RdBu_r")
        axes[2].set_title("FE - Fourier-Bessel")
        axes[2].set_xlabel("r [mm]")
        fig.colorbar(m2, ax=axes[2], shrink=0.8)
        axes[0].set_ylabel("z [mm] (depth)")
        axes[0].invert_yaxis()
        fig.suptitle(f"Long elastic column, cf. thesis Fig {FIG_NUMBERS[name]}")
        figures[f"long_column_{name}"] = fig
    return figures


def long_column_profiles(comparison: dict[str, Any]):
    """Section mean sigma_z and wall stresses along the depth, FE vs Fourier-Bessel."""
    plt = _plt()
    sec, wall = comparison["section"], comparison["wall"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), constrained_layout=True)
    ax = axes[0]
    ax.plot(sec["z"], sec["fe"], "-", label="FE, section mean")
    ax.plot(sec["z"], sec["exact"], "--", label="Fourier-Bessel")
    ax.set_xlabel("z [mm]")
    ax.set_ylabel(r"mean $\sigma_z$ [MPa]")
    ax.legend()
    ax = axes[1]
    ax.plot(wall["z"], wall["tau_fe"], "-", label=r"FE $\tau_w$")
    ax.plot(wall["z"], wall["tau_exact"], "--", label=r"FB $\tau_{rz}(R)$")
    ax.plot(wall["z"], wall["sigma_r_fe"], "-", label=r"FE $\sigma_r(R)$")
    ax.plot(wall["z"], wall["sigma_r_exact"], "--", label=r"FB $\sigma_r(R)$")
    ax.set_xlabel("z [mm]")
    ax.set_ylabel("wall stress [MPa]")
    ax.legend()
    return fig


def convergence(hs: np.ndarray, errors: dict[str, np.ndarray]):
    """Mesh convergence: error measures against the element size."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.4), constrained_layout=True)
    for name, e in errors.items():
        ax.loglog(hs, e, "o-", label=name)
    ax.set_xlabel("element size h [mm]")
    ax.set_ylabel("difference")
    ax.legend()
    return fig


def uniaxial_strain(profiles: dict[str, dict[str, Any]], measured: float):
    """Figs 6.11-6.14: wall, axis and top-section stresses and displacements per model.

    ``profiles[label]`` holds ``wall`` (z, sigma_r, tau), ``axis`` (z, sigma_z, u_z),
    ``section`` (z, sigma_z_mean), ``top`` (r, sigma_z, sigma_r) and
    ``loading_end_sigma_z_mean``.
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    for label, p in profiles.items():
        axes[0, 0].plot(p["wall"]["z"], p["wall"]["sigma_r"], label=f"{label}: wall")
        axes[0, 1].plot(p["section"]["z"], p["section"]["sigma_z_mean"], label=f"{label}: mean")
        axes[0, 1].plot(p["axis"]["z"], p["axis"]["sigma_z"], ":", label=f"{label}: axis")
        axes[1, 0].plot(p["wall"]["z"], p["wall"]["tau"], label=f"{label}: wall")
        axes[1, 1].plot(p["axis"]["z"], p["axis"]["u_z"], label=f"{label}: axis")
        axes[1, 1].plot(p["wall"]["z"], p["wall"]["u_z"], "--", label=f"{label}: wall")
    axes[0, 1].axhline(measured, color="k", lw=0.8)
    axes[0, 1].plot([0.0], [measured], "ks", label=f"measured {measured:g} MPa (loading end)")
    titles = (
        (r"radial stress $\sigma_r$ at the wall [MPa] (Fig 6.11)", axes[0, 0]),
        (r"axial stress $\sigma_z$ [MPa] (Fig 6.12)", axes[0, 1]),
        (r"wall shear $\tau$ [MPa] (Fig 6.13)", axes[1, 0]),
        (r"axial displacement $u_z$ [mm] (Fig 6.14)", axes[1, 1]),
    )
    for title, ax in titles:
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("z [mm] (depth below the platen)")
        ax.legend(fontsize=8)
    return fig
