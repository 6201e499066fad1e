"""Figures of the mobilization after a load history (fill, preload, release, bottom, push).

Every function takes the plain data of
:func:`granucol.report.sections.history_data.section_data` (or the parts named) and draws
it; nothing is computed here beyond unit-free ratios for display. Stresses
compression-positive (MPa), forces in N, depth z downwards (mm).
"""

from __future__ import annotations

import numpy as np

from granucol.plots import figure, pyplot

_MODEL_COLOURS = {"elastic": "C0", "cap": "C3", "drucker-prager": "C2"}


def _colour(model: str, index: int) -> str:
    return _MODEL_COLOURS.get(model, f"C{index + 4}")


def sigma_load_vs_preload(sweep: dict, support_model: dict):
    """sigma_load against the preload: support model after the history (solid), free bottom
    (dashed, a cross where the column is not held), and today's support-stress analysis
    without a history (dotted line) per model; Janssen (eq 6.7) in black."""
    fig, ax = figure((6.4, 4.4))
    janssen = None
    for i, (model, rows) in enumerate(sweep.items()):
        colour = _colour(model, i)
        p = np.asarray(rows["preload"], float)
        ax.plot(p, np.asarray(rows["support"], float), "-o", color=colour,
                label=f"{model}: support after the history")
        free = np.asarray(rows["free"], float)
        held = np.array([h is True for h in rows["held_free"]])
        slides = np.array(rows.get("slides_free", [False] * len(p)), dtype=bool)
        fell = ~held & ~slides
        ax.plot(p, free, "--", color=colour, lw=1)
        if held.any():
            ax.plot(p[held], free[held], "s", color=colour, mfc="none", ms=9 - 3 * (i % 2),
                    label=f"{model}: free bottom, held")
        if slides.any():
            ax.plot(p[slides], free[slides], "o", color=colour, mfc="none", ms=7,
                    label=f"{model}: free bottom, slides at zero force")
        if fell.any():
            ax.plot(p[fell], free[fell], "x", color=colour, ms=8,
                    label=f"{model}: free bottom, falls out (0)")
        ref = support_model.get(model, {})
        if np.isfinite(ref.get("sigma_load", np.nan)):
            ax.axhline(ref["sigma_load"], color=colour, ls=":",
                       label=f"{model}: support model, no history")
        janssen = ref.get("janssen", janssen)
    if janssen is not None:
        ax.axhline(janssen, color="k", ls="-.", lw=0.8, label="Janssen (eq 6.7)")
    ax.set_xlabel("preload [MPa]")
    ax.set_ylabel(r"$\sigma_z^{load}$ [MPa]")
    ax.set_title("Mobilization stress after preload and release")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def residual_wall_stresses(residual_wall: dict, residual_janssen: dict, preload: float,
                           release: float):
    """sigma_r and tau along the wall after the release: FE per model, Janssen's slice model
    (sigma_r = K sigma_z on loading, K_u sigma_z over the reversed zone) dashed."""
    plt = pyplot()
    fig, (ax_r, ax_t) = plt.subplots(1, 2, figsize=(9.0, 4.4), sharey=True,
                                     constrained_layout=True)
    for i, (model, wall) in enumerate(residual_wall.items()):
        z = np.asarray(wall["z"], float)
        order = np.argsort(z)
        colour = _colour(model, i)
        ax_r.plot(np.asarray(wall["sigma_r"], float)[order], z[order], color=colour,
                  label=f"FE ({model})")
        ax_t.plot(np.asarray(wall["tau"], float)[order], z[order], color=colour,
                  label=f"FE ({model})")
    if residual_janssen:
        zj = np.asarray(residual_janssen["z"], float)
        ax_r.plot(np.asarray(residual_janssen["sigma_r"], float), zj, "k--", label="Janssen")
        ax_t.plot(np.asarray(residual_janssen["tau"], float), zj, "k--", label="Janssen")
        z_star = residual_janssen.get("z_star")
        if z_star is not None and np.isfinite(z_star):
            for ax in (ax_r, ax_t):
                ax.axhline(z_star, color="0.5", lw=0.8, ls=":")
            ax_t.annotate("Janssen z* (friction reversed above)", (0, z_star), fontsize=7,
                          xycoords=("axes fraction", "data"), va="bottom")
    ax_r.invert_yaxis()
    ax_r.set_xlabel(r"wall normal stress $\sigma_r$ [MPa]")
    ax_t.set_xlabel(r"wall shear $\tau$ on the column [MPa] (+ upwards)")
    ax_r.set_ylabel("depth z [mm]")
    for ax in (ax_r, ax_t):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Residual wall stresses after preload {preload:g} MPa and release "
                 f"{100 * release:g} %", fontsize="medium")
    return fig


def history_load_displacement(curves: dict):
    """Top force against top displacement over every stage of the history, push included,
    one panel per model; each stage its own colour, the bottom force dotted."""
    plt = pyplot()
    models = list(curves)
    fig, axes = plt.subplots(1, max(len(models), 1), figsize=(4.8 * max(len(models), 1), 4.2),
                             constrained_layout=True, squeeze=False)
    for ax, model in zip(axes[0], models, strict=False):
        c = curves[model]
        stages = list(c["stage"])
        top_u, top_f = np.asarray(c["top_displacement"], float), np.asarray(c["top_force"], float)
        bot_f = np.asarray(c["bottom_force"], float)
        for j, name in enumerate(dict.fromkeys(stages)):
            pick = np.array([s == name for s in stages])
            idx = np.flatnonzero(pick)
            # join each stage to the last point of the stage before (a continuous curve)
            if idx[0] > 0:
                idx = np.concatenate([[idx[0] - 1], idx])
            ax.plot(top_u[idx], top_f[idx], "-o", ms=2.5, color=f"C{j}", label=f"{name}: top")
            ax.plot(top_u[idx], bot_f[idx], ":", color=f"C{j}", lw=1)
        ax.plot([], [], "k:", lw=1, label="bottom force (same stages)")
        ax.set_xlabel("top displacement [mm] (+ down)")
        ax.set_ylabel("face force [N] (compression +)")
        ax.set_title(model)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Load-displacement of the whole history", fontsize="medium")
    return fig


def support_model_comparison(values: dict[str, float], janssen: float,
                             measured_gap: tuple[float, float]):
    """Bars of sigma_load / Janssen (eq 6.7): ``values`` maps a label to sigma_load (MPa);
    the band is the thesis's measured range (``measured_gap`` times the models)."""
    fig, ax = figure((6.4, 4.2))
    labels = list(values)
    ratios = np.array([values[k] / janssen for k in labels], float)
    low, high = measured_gap
    ax.axhspan(low, high, color="0.85", label=f"measured: {low:g}-{high:g} x the models")
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="Janssen (eq 6.7)")
    bars = ax.bar(range(len(labels)), np.nan_to_num(ratios), color=[
        _colour("cap" if "cap" in k else "elastic", 0) for k in labels])
    for bar, r in zip(bars, ratios, strict=True):
        ax.annotate("n/a" if not np.isfinite(r) else f"{r:.2f}",
                    (bar.get_x() + bar.get_width() / 2, np.nan_to_num(r)), ha="center",
                    va="bottom", fontsize=8)
    ax.set_xticks(range(len(labels)), labels, rotation=20, ha="right", fontsize=8)
    ax.set_ylabel(r"$\sigma_z^{load}$ / Janssen")
    ax.set_ylim(0, max(high * 1.1, np.nanmax(ratios, initial=0) * 1.15))
    ax.set_title("Support-stress model against the load history")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return fig
