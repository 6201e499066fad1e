"""Fourier-Bessel figures: Figs 3.8-3.15 (series, errors, K(z) iteration) and 6.4-6.9 (fields).

Every function returns a matplotlib Figure (Agg backend); depths are shown in
mm, downwards, stresses compression-positive in MPa.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from granucol import figure_data
from granucol import fourier_bessel as fb

FIELD_FIGURES = {
    "sigma_r": ("fig6_4", "Radial stress", r"$\sigma_r$ [MPa]"),
    "sigma_theta": ("fig6_5", "Circumferential stress", r"$\sigma_\theta$ [MPa]"),
    "sigma_z": ("fig6_6", "Axial stress", r"$\sigma_z$ [MPa]"),
    "tau_rz": ("fig6_7", "Shear stress", r"$\tau_{rz}$ [MPa]"),
    "u_r": ("fig6_8", "Radial displacement", r"$u_r$ [mm]"),
    "u_z": ("fig6_9", "Axial displacement", r"$u_z$ [mm]"),
}


def _figure(figsize=(6.4, 4.4), projection: str | None = None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if projection is None:
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    else:
        fig = plt.figure(figsize=figsize, constrained_layout=True)
        ax = fig.add_subplot(projection=projection)
    return fig, ax


def eigenfunctions(data: figure_data.Eigenfunctions):
    """Fig 3.8: the first series terms of the wall shear and the Janssen shear."""
    fig, ax = _figure()
    for n, term in enumerate(data.terms):
        ax.plot(data.z, term, label=rf"term {n + 1}, $\alpha$ = {2 * n + 1}/2 $\pi$/L")
    ax.plot(data.z, data.janssen, "k--", label="Janssen shear (eq 3.91)")
    ax.set_xlabel("depth z [mm]")
    ax.set_ylabel("wall shear [MPa]")
    ax.set_title(f"Eigenfunction expansion (L = {data.sampling_length:g} mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _wall_shear(data: figure_data.WallShear, title: str, column: bool = False,
                column_end: bool = False):
    fig, ax = _figure()
    ax.plot(data.z, data.series, label="Fourier series at r = R")
    ax.plot(data.z_janssen, data.janssen, "k--", label="Janssen shear")
    if column:
        ax.axvspan(0, data.length, color="0.9", label="column")
    if column_end:
        ax.axvline(data.length, color="0.5", lw=0.8)
    ax.set_xlabel("depth z [mm]")
    ax.set_ylabel("wall shear [MPa]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def periodicity(data: figure_data.WallShear):
    """Fig 3.9: the cosine series is periodic (2L-antiperiodic), the Janssen shear is not."""
    return _wall_shear(data, f"Trigonometric vs exponential, N = {data.terms}", column=True)


def sampling_error(data: figure_data.WallShear):
    """Fig 3.10: the series near the end of the sampling interval."""
    return _wall_shear(data, f"Sampling error, N = {data.terms}, "
                             f"L = {data.sampling_length:g} mm", column_end=True)


def truncation_error(data: figure_data.WallShear):
    """Fig 3.11: the series oscillates around the Janssen shear."""
    return _wall_shear(data, f"Truncation error, N = {data.terms}")


def mu_close(z: np.ndarray, mu_close_values: np.ndarray, mu: float, label: str = "FB"):
    """Fig 3.12: Coulomb's coefficient mu_close of the Janssen-shear solution."""
    fig, ax = _figure()
    ax.plot(z, mu_close_values, label=r"$\mu_{close}$ " + label)
    ax.axhline(mu, color="k", ls="--", label=rf"$\mu$ = {mu:g}")
    ax.set_xlabel("depth z [mm]")
    ax.set_ylabel(r"Coulomb's coefficient $\tau_{rz}/\sigma_r$ at r = R")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def error_study(dataset: Any):
    """Sampling/truncation error study: wall shear and Janssen error of mu_close vs N and L."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.2), constrained_layout=True)
    N = dataset["terms"].values
    for j, L in enumerate(dataset["sampling_length"].values):
        lab = f"L = {L:.4g} mm"
        axes[0].loglog(N, dataset["shear_error_max"].values[:, j], "-o", label=lab)
        axes[1].semilogx(N, 100 * dataset["mu_close_error_mean"].values[:, j], "-o", label=lab)
    axes[0].set_xlabel("terms N")
    axes[0].set_ylabel("max |series - Janssen| wall shear on [0, Lcyl] [MPa]")
    axes[1].set_xlabel("terms N")
    axes[1].set_ylabel(r"mean |$\mu_{close}/\mu$ - 1| on [0, Lcyl] [%]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Error study, Lcyl = {dataset.attrs['column_length_mm']:g} mm")
    return fig


def iteration_convergence(errors: dict[str, list[float]]):
    """Fig 3.13 (as a result): Janssen error of mu_close per iteration, one line per variant."""
    fig, ax = _figure()
    for label, values in errors.items():
        ax.semilogy(range(len(values)), 100 * np.asarray(values), "-o", label=label)
    ax.set_xlabel("iteration")
    ax.set_ylabel(r"|$\mu_{close}/\mu$ - 1| [%]")
    ax.set_title("K(z) improvement (Fig 3.13)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def k_functions(improvement: fb.Improvement, K0: float):
    """Fig 3.14: K(z) after each iteration."""
    fig, ax = _figure()
    for it in improvement.iterations[1:]:
        ax.plot(improvement.z, it.K, label=f"after iteration {it.index}")
    ax.axhline(K0, color="k", ls="--", label=f"original K = {K0:.4f}")
    ax.set_xlabel("depth z [mm]")
    ax.set_ylabel("K-value")
    ax.set_title(f"K-functions ({improvement.method})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def improved_mu_close(improvement: fb.Improvement, mu: float):
    """Fig 3.15: mu_close of the original solution and after each iteration."""
    fig, ax = _figure()
    for it in improvement.iterations:
        label = "original Fourier-Bessel" if it.index == 0 else f"after iteration {it.index}"
        ax.plot(improvement.z, it.mu_close, label=label)
    ax.axhline(mu, color="k", ls="--", label=rf"$\mu$ = {mu:g}")
    ax.set_xlabel("depth z [mm]")
    ax.set_ylabel(r"$\mu_{close}$")
    ax.set_title(f"Improved Coulomb's coefficient ({improvement.method})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def field_surface(dataset: Any, name: str):
    """Figs 6.4-6.9: one field as a surface over the axisymmetric plane (r, z)."""
    fig, ax = _figure(figsize=(6.4, 5.0), projection="3d")
    r = dataset["r"].values
    z = dataset["z"].values
    values = dataset[name].values
    rr, zz = np.meshgrid(r, z, indexing="ij")
    ax.plot_surface(rr, zz, values, cmap="viridis", linewidth=0, antialiased=True)
    _, title, label = FIELD_FIGURES[name]
    ax.set_xlabel("r [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_zlabel(label)
    ax.set_title(f"{title} (compression positive)" if name in fb.STRESS_FIELDS else title)
    return fig
