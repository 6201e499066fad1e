"""Janssen figures: Fig 2.9 (stresses along the depth), Figs 6.20/6.21 (Janssen lines)."""

from __future__ import annotations

import numpy as np

from granucol.plots import figure


def _figure(figsize=(6.0, 4.2)):
    return figure(figsize)


def stress_profile(dataset):
    """Fig 2.9: sigma_z, sigma_r and tau_w against depth (depth downwards)."""
    fig, ax = _figure()
    z = dataset["z"].values
    for name, label in (("sigma_z", r"$\sigma_z$"), ("sigma_r", r"$\sigma_r$"),
                        ("tau_w", r"$\tau_w$")):
        ax.plot(dataset[name].values, z, label=label)
    ax.invert_yaxis()
    ax.set_xlabel("stress [MPa] (compression positive)")
    ax.set_ylabel("depth z [mm]")
    ax.set_title(f"Janssen stresses, K = {dataset.attrs['K']:.4g}, mu = {dataset.attrs['mu']:.3g}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def mobilization_lines(x, sigma_load, xlabel: str, title: str, measured=None,
                       points_label: str | None = None):
    """Figs 6.20 / 6.21: mobilization stress against support stress or column length.

    ``measured``: optional (x, y) points drawn with the line, labelled ``points_label``,
    which is required with them: say what they are ("FEM (cap)", "synthetic", "measured").
    """
    if measured is not None and not points_label:
        raise TypeError("mobilization_lines: points need a points_label saying what they are")
    fig, ax = _figure()
    ax.plot(np.asarray(x), np.asarray(sigma_load), "-o", label="Janssen (eq 6.7)")
    if measured is not None:
        mx, my = measured
        ax.plot(mx, my, "s", label=points_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$\sigma_z^{load}$ [MPa]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig
