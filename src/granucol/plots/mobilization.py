"""Mobilization figures: measurements against Janssen (and FEM) predictions (Figs 6.20, 6.21)."""

from __future__ import annotations

import numpy as np

from granucol.plots import figure


def _figure(figsize=(6.2, 4.3)):
    return figure(figsize)


def measurements_vs_length(data, fit, case_curve, fit_curve, lengths, support):
    """Measured amplification sigma_load / support by series, case prediction and fit.

    Dividing by each test's support stress collapses tests with different
    supports (or top weights) onto the Janssen line exp(2 mu K L / R). Points
    of a SYNTHETIC file are labelled "synthetic", never "measured".
    """
    fig, ax = _figure()
    series = np.array(data.series)
    own = data.support if data.support is not None else np.full_like(data.length, support)
    word = getattr(data, "label", "measured")
    for name in dict.fromkeys(series):
        pick = series == name
        ax.plot(data.length[pick], data.sigma_load[pick] / own[pick], "o", alpha=0.7,
                label=f"{word} {name}".strip())
    ax.plot(lengths, np.asarray(case_curve) / support, "k--", label="Janssen, case mu and K")
    ax.plot(lengths, np.asarray(fit_curve) / support, "r-",
            label=f"fit: mu K = {fit.mu_K.value:.3f}")
    ax.set_yscale("log")
    ax.set_xlabel("column length L [mm]")
    ax.set_ylabel(r"$\sigma_z^{load}$ / support stress")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def curves(x, lines: dict, xlabel: str, ylabel: str, title: str = "", markers=None):
    """Generic line plot: ``lines`` maps a label to y values over x; markers: label -> (x, y)."""
    fig, ax = _figure()
    for label, y in lines.items():
        ax.plot(x if not isinstance(y, tuple) else y[0], y if not isinstance(y, tuple) else y[1],
                "-o" if len(np.atleast_1d(x)) < 8 else "-", label=label)
    for label, (mx, my) in (markers or {}).items():
        ax.plot(mx, my, "s", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def fem_figures(result, reference) -> dict:
    """Figs 6.18 (loading surface), 6.19 (wall shear), 4.16 (load-displacement) of a FEM run.

    ``reference``: the Janssen mobilization of the same case
    (:func:`granucol.figure_data.janssen_reference`), drawn beside the FEM results.
    """
    return {"fig6_18_loading_surface.png": _loading_surface(result, reference),
            "fig6_19_wall_shear.png": _wall_shear(result, reference),
            "fig4_16_load_displacement.png": _load_displacement(result, reference)}


def _loading_surface(result, reference):
    fig, ax = _figure()
    surface = result.loading_surface
    order = np.argsort(surface["r"])
    ax.plot(np.asarray(surface["r"])[order], np.asarray(surface["sigma_z"])[order], "-",
            label=f"FEM ({result.material}), mean {result.sigma_load:.4g} MPa")
    ax.axhline(reference.sigma_load, color="k", ls="--",
               label=f"Janssen {reference.sigma_load:.4g} MPa")
    ax.set_xlabel("r [mm]")
    ax.set_ylabel(r"$\sigma_z$ at the loaded end [MPa]")
    ax.set_title("Fig 6.18: axial stress over the loading surface at mobilization")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _wall_shear(result, reference):
    fig, ax = _figure()
    ax.plot(np.asarray(result.wall["tau"]), np.asarray(result.wall["z"]), label="FEM wall shear")
    ax.plot(reference.wall_shear, reference.z, "k--", label="Janssen")
    ax.invert_yaxis()
    ax.set_xlabel(r"wall shear $\tau_w$ [MPa]")
    ax.set_ylabel("depth z [mm]")
    ax.set_title("Fig 6.19: wall shear along the depth at mobilization")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _load_displacement(result, reference):
    fig, ax = _figure()
    curve = result.curve()
    force = np.asarray(curve["loading_force"])
    push = 1.0 if reference.direction == "down" else -1.0  # displacement in the push direction
    ax.plot(push * np.asarray(curve["top_displacement"]), force, "-o", ms=3,
            label="top displacement")
    ax.plot(push * np.asarray(curve["bottom_displacement"]), force, "-s", ms=3,
            label="bottom displacement")
    ax.axhline(result.force, color="r", ls=":", label=f"F_mob = {result.force:.4g} N")
    ax.axhline(reference.force, color="k", ls="--", label="Janssen F_mob")
    ax.set_xlabel(f"displacement in the push direction ({reference.direction}) [mm]")
    ax.set_ylabel("loading force [N]")
    ax.set_title("Fig 4.16: load-displacement at the top and the bottom")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _value_text(value) -> str:
    return f"{value:g}" if isinstance(value, int | float | np.number) else str(value)


def study_lines(ds, key: str, grid: dict, measured=None, measured_label: str | None = None):
    """sigma_load against one varied key (Figs 6.20 / 6.21), one line per other combination.

    ``measured``: optional (x, y) of measured mobilization stresses against the same key,
    labelled ``measured_label`` ("synthetic" for synthetic example data; default "measured").
    Failed samples are gaps (NaN) in the lines.
    """
    fig, ax = _figure()
    if measured is not None:
        ax.plot(measured[0], measured[1], "s", color="0.5", alpha=0.6,
                label=measured_label or "measured")
    others = [k for k in grid if k != key]
    x = ds[key].values
    labels = [", ".join(f"{k} = {_value_text(ds[k].values[i])}" for k in others)
              for i in range(x.size)]
    for label in dict.fromkeys(labels):
        pick = np.array([lab == label for lab in labels])
        order = np.argsort(x[pick])
        if "sigma_load" in ds:  # absent when every sample failed
            ax.plot(x[pick][order], ds["sigma_load"].values[pick][order], "o-",
                    label=f"{ds.attrs.get('method', '')} {label}".strip())
        if "sigma_load_janssen" in ds:
            ax.plot(x[pick][order], ds["sigma_load_janssen"].values[pick][order], "k--",
                    lw=0.8)
    ax.plot([], [], "k--", lw=0.8, label="Janssen")
    if key == "column.length":
        ax.set_yscale("log")
    ax.set_xlabel(f"{key} [{ds[key].attrs.get('units', '')}]")
    ax.set_ylabel(r"$\sigma_z^{load}$ [MPa]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def mechanism_ratios(rows, band: tuple[float, float]):
    """Each mechanism's sigma_load over the support model's, one bar a row, with the
    measured band (thesis section 6.3.3) shaded; rows of the material's models filled, the
    bounds (elastic column, Janssen's prescribed rise) open."""
    shown = [r for r in rows if r.ratio is not None]
    fig, ax = _figure((8.5, 0.22 * len(shown) + 1.6))
    y = np.arange(len(shown))[::-1]
    colours = {m: f"C{i}" for i, m in enumerate(dict.fromkeys(r.mechanism for r in shown))}
    for yi, r in zip(y, shown, strict=True):
        bound = r.model.startswith(("FE elastic", "Janssen"))
        ax.barh(yi, r.ratio, color="none" if bound else colours[r.mechanism],
                edgecolor=colours[r.mechanism], hatch="//" if bound else None)
    ax.axvspan(*band, color="0.85", zorder=0, label=f"measured {band[0]:g}-{band[1]:g} x")
    labels = [f"{r.model}: {r.inputs}".replace(" released, bottom free", ", free")
              for r in shown]
    # a label of any length must leave the bars their width
    ax.set_yticks(y, [t if len(t) <= 110 else t[:107] + "..." for t in labels], fontsize=6)
    ax.set_xlabel("sigma_load / Janssen support model")
    for m, c in colours.items():
        ax.barh(np.nan, 0, color=c, label=m)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(True, axis="x", alpha=0.3)
    return fig
