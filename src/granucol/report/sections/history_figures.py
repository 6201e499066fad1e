"""Figures of the held column (:mod:`.history_held`): the map and one held column.

Plain drawing of the data given; compression-positive stresses (MPa), depth z down (mm).
"""

from __future__ import annotations

import numpy as np

from granucol.plots import pyplot


def map_figure(data: dict):
    """sigma_load / preload against nu_ur, one panel per (release, L): FE markers (circle
    and square for the two preloads, a cross at 0 where not held), slice model lines (solid:
    K_L at the wall, dotted: of the oedometer)."""
    plt = pyplot()
    grid = data["grid"]
    releases, lengths = grid["history.release"], grid["column.length"]
    fig, axes = plt.subplots(
        len(releases),
        len(lengths),
        figsize=(9, 6.4),
        sharex=True,
        sharey=True,
        layout="constrained",
        squeeze=False,
    )
    markers = ["o", "s", "^", "D"]
    for i, rel in enumerate(releases):
        for j, L in enumerate(lengths):
            ax = axes[i][j]
            for k, p in enumerate(grid["history.preload"]):
                rows = [
                    r
                    for r in data["rows"]
                    if r["history.release"] == rel
                    and r["column.length"] == L
                    and r["history.preload"] == p
                ]
                nu = np.array([r["material.nu"] for r in rows], float)
                fem = np.array([r["sigma_load_fem"] or 0.0 for r in rows], float) / p
                held = np.array([r["held_fem"] == 1.0 for r in rows])
                sl = np.array([r["sigma_load_slices"] for r in rows], float) / p
                oed = np.array([r["sigma_load_slices_oedometer"] for r in rows], float) / p
                colour = f"C{k}"
                ax.plot(nu, sl, "-", color=colour, lw=1, label=f"slices, p = {p:g}")
                ax.plot(nu, oed, ":", color=colour, lw=1)
                ax.plot(
                    nu[held],
                    fem[held],
                    markers[k % 4],
                    color=colour,
                    mfc="none",
                    label=f"FE, p = {p:g} MPa",
                )
                ax.plot(nu[~held], fem[~held], "x", color=colour)
            ax.set_title(f"release {rel:g}, L = {L:g} mm", fontsize="small")
            ax.grid(True, alpha=0.3)
            if i == len(releases) - 1:
                ax.set_xlabel(r"$\nu_{ur}$")
            if j == 0:
                ax.set_ylabel(r"$\sigma_{load}$ / preload")
    axes[0][0].legend(fontsize=7)
    return fig


def held_figure(h: dict):
    """Left: sigma_r at the wall at the onset of the push (FE nodes, slice model); right:
    the slice model's sigma_z after each stage."""
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.8), layout="constrained")
    s = h["slices"]
    if h["fem"].get("held") and "z" in h["fem"]:
        left.plot(h["fem"]["sigma_r"], h["fem"]["z"], "o", ms=3, color="C3", label="FE, wall nodes")
    if s["sigma_r"] is not None:
        left.plot(s["sigma_r"], s["z"], "-", color="k", label="slice model")
    left.set_xlabel(r"$\sigma_r$ at the wall [MPa]")
    left.set_ylabel("z [mm]")
    left.invert_yaxis()
    if left.get_lines():
        left.legend(fontsize=7)
    else:  # no push: the column is not held
        left.text(0.5, 0.5, "not held: no push", ha="center", transform=left.transAxes)
    left.grid(True, alpha=0.3)
    for i, (stage, sz) in enumerate(s["sigma_z"].items()):
        right.plot(sz, s["z"], color=f"C{i}", label=stage)
    right.set_xlabel(r"$\sigma_z$ (slice model) [MPa]")
    right.invert_yaxis()
    right.legend(fontsize=7)
    right.grid(True, alpha=0.3)
    return fig
