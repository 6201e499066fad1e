"""Figures of the discrete element cross-check (granucol.dem): grains against continua.

The functions draw the data of :func:`granucol.dem.report_data.report_data` (and FEM forces
computed by the caller); they compute nothing. Forces in N, lengths in mm, masses in g.
"""

from __future__ import annotations

import numpy as np

from granucol.plots import figure


def force_vs_length(runs: list[dict], law: dict, fem: dict[str, tuple[list, list]]):
    """F_mob against the column length: DEM (F_mob, where the force stopped rising, as dots,
    the stick-slip band after the onset as a bar of its own, which need not contain it), the
    Janssen law with weight for mu K assumed and fitted by the DEM Janssen test, and FEM
    points.

    ``runs``: the DEM runs (``height``, ``force``, ``stick_slip_band``); ``law``: the Janssen
    curves (``length``, ``force_assumed``, ``force_fitted``, ``mu_K_assumed``,
    ``mu_K_fitted``); ``fem``: label -> (lengths, forces)."""
    fig, ax = figure((6.4, 4.4))
    ax.plot(law["length"], law["force_assumed"], "k--",
            label=f"Janssen with weight, mu K = {law['mu_K_assumed']:.3f} (assumed)")
    ax.plot(law["length"], law["force_fitted"], "k-",
            label=f"Janssen with weight, mu K = {law['mu_K_fitted']:.3f} (DEM Janssen test)")
    heights = np.array([r["height"] for r in runs], float)
    forces = np.array([r["force"] for r in runs], float)
    band = np.array([r["stick_slip_band"] for r in runs], float).reshape(-1, 2).T
    # the band drawn as it is (5-95 % of the force after the onset), not as error bars of the
    # dot: F_mob, the largest force up to where it stopped rising, lies at or above its top
    ax.errorbar(heights, band.mean(axis=0), yerr=(band[1] - band[0]) / 2, fmt="none",
                ecolor="C3", elinewidth=4, alpha=0.35, capsize=0,
                label="DEM stick-slip band (5-95 % of the force after the onset)")
    ax.plot(heights, forces, "o", color="C3", label="DEM F_mob (where the force stopped rising)")
    for i, (label, (lengths, values)) in enumerate(fem.items()):
        ax.plot(lengths, values, "s:", color=f"C{i}", mfc="none", label=label)
    ax.set_yscale("log")
    shown = forces[np.isfinite(forces) & (forces > 0)]
    if shown.size:  # the Janssen law starts at F = 0 (L = 0): keep the points in view
        ax.set_ylim(bottom=0.3 * shown.min())
    ax.set_xlabel("column length L [mm]")
    ax.set_ylabel("F_mob [N]")
    ax.set_title("Mobilization force against the length")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def janssen_saturation(test: dict):
    """The DEM Janssen test: apparent mass at the bottom against the fill height, the mass
    poured, and the fitted saturation curve (Janssen length lambda)."""
    fig, ax = figure((6.0, 4.2))
    height = np.asarray(test["height"], float)
    order = np.argsort(height)
    ax.plot(height[order], np.asarray(test["mass"], float)[order], "k:",
            label="mass poured (no wall friction)")
    ax.plot(height, np.asarray(test["apparent_mass"], float), "o", color="C0",
            label="DEM apparent mass")
    ax.plot(height[order], np.asarray(test["apparent_mass_fit"], float)[order], "C0-",
            label=f"Janssen fit: lambda = {test['janssen_length']:.3g} mm, "
                  f"mu K = {test['mu_K']:.3f} [{test['mu_K_ci'][0]:.3f}, "
                  f"{test['mu_K_ci'][1]:.3f}]")
    ax.set_xlabel("fill height [mm]")
    ax.set_ylabel("mass [g]")
    ax.set_title(f"Janssen saturation ({test['particles']} grains)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def force_displacement(runs: list[dict], direction: str):
    """The piston force against the piston displacement, one curve per column length, with
    F_mob marked."""
    fig, ax = figure((6.0, 4.2))
    for i, r in enumerate(sorted(runs, key=lambda r: r["height"])):
        ax.plot(r["curve"]["displacement"], r["curve"]["force"], color=f"C{i}", lw=1,
                label=f"L = {r['height']:.0f} mm ({r['particles']} grains)")
        ax.axhline(r["force"], color=f"C{i}", ls="--", lw=0.7)
    ax.plot([], [], "k--", lw=0.7, label="F_mob (where the force stopped rising)")
    ax.set_xlabel(f"piston displacement [mm] (push {direction})")
    ax.set_ylabel("piston force [N]")
    ax.set_title("DEM force-displacement")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig
