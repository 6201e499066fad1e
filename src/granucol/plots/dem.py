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


#: the quantities of a coarse-graining figure and their axis labels
COARSE_PANELS = (("mu_K_effective", "effective mu K of the push"),
                 ("force", "F_mob [N]"),
                 ("wall_radial_stress_rise", "wall radial stress rise"),
                 ("K_before", "K = sigma_r(wall) / sigma_z before"))


def coarse_graining(study: dict):
    """The coarse-graining study (:func:`granucol.studies.coarse_graining.coarse_graining`):
    each packing's value against the grain diameter, the least-squares line in d and its
    value at the real grains with the 95 % interval."""
    fig, axes = figure((8.4, 6.0), ncols=2, nrows=2)
    rows = study["samples"]
    target = study["real_diameter"]
    d = np.array([r["diameter"] for r in rows], float)
    span = np.linspace(min(target, d.min()) * 0.9, d.max() * 1.05, 50)
    for ax, (key, label) in zip(np.ravel(axes), COARSE_PANELS, strict=True):
        v = np.array([np.nan if r[key] is None else r[key] for r in rows], float)
        ax.plot(d, v, "o", color="C0", mfc="none", label="one packing")
        line = study["extrapolation"][key]
        if line["value"] is not None and np.isfinite(line["value"]):
            intercept = line["value"] - line["slope"] * target
            ax.plot(span, intercept + line["slope"] * span, "-", color="C0", lw=1,
                    label="least-squares line in d")
            lo, hi = line["ci95"]
            error = [[line["value"] - lo], [hi - line["value"]]]
            ax.errorbar([target], [line["value"]], yerr=error, fmt="s", color="C3", capsize=4,
                        label=f"d = {target:g} mm (95 % interval)")
        ax.set_xlabel("grain diameter d [mm]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    np.ravel(axes)[0].legend(fontsize=7)
    from granucol.studies.coarse_graining import rolling_friction

    mu_r = rolling_friction(study)
    grains = f"rolling resistance {mu_r:g}" if mu_r else "smooth spheres"
    fig.suptitle(f"Coarse graining ({grains}): R = {study['radius']:g} mm, L = "
                 f"{study['length']:g} mm, {study['seeds']} packings per diameter", fontsize=9)
    return fig
