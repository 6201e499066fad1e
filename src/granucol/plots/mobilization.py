"""Mobilization figures: measurements against Janssen (and FEM) predictions (Figs 6.20, 6.21)."""

from __future__ import annotations

import numpy as np


def _figure(figsize=(6.2, 4.3)):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=figsize, constrained_layout=True)


def measurements_vs_length(data, fit, case_curve, fit_curve, lengths, support):
    """Measured amplification sigma_load / support by series, case prediction and fit.

    Dividing by each test's support stress collapses tests with different
    supports (or top weights) onto the Janssen line exp(2 mu K L / R).
    """
    fig, ax = _figure()
    series = np.array(data.series)
    own = data.support if data.support is not None else np.full_like(data.length, support)
    for name in dict.fromkeys(series):
        pick = series == name
        ax.plot(data.length[pick], data.sigma_load[pick] / own[pick], "o", alpha=0.7,
                label=f"measured {name}".strip())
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
