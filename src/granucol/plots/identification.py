"""Figures of the lab identification: Figs 4.2-4.4, 4.9, 4.10, 4.12, 4.13.

Each function takes a fit result of :mod:`granucol.identification` and
returns a matplotlib Figure (Agg backend); the CLI saves it. Figures drawn
inside :func:`data_source` of a SYNTHETIC file (the shipped examples) label
the data points and the title "synthetic".
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import Any

import numpy as np

from granucol.plots import figure

_SYNTHETIC: ContextVar[bool] = ContextVar("granucol_synthetic_data", default=False)


@contextlib.contextmanager
def data_source(path: str | Path | None) -> Iterator[bool]:
    """Figures drawn inside are labelled by the provenance of ``path`` (synthetic or not)."""
    from granucol.provenance import is_synthetic

    token = _SYNTHETIC.set(is_synthetic(path))
    try:
        yield _SYNTHETIC.get()
    finally:
        _SYNTHETIC.reset(token)


def drawn_from(path: str | Path | None, make, *args: Any, **kwargs: Any):
    """``make(*args, **kwargs)`` labelled by the provenance of the data file ``path``."""
    with data_source(path):
        return make(*args, **kwargs)


def _data(label: str) -> str:
    """The legend label of data points: "synthetic ..." for synthetic example data."""
    return f"synthetic {label}" if _SYNTHETIC.get() else label


def _title(title: str) -> str:
    return f"{title}, SYNTHETIC data" if _SYNTHETIC.get() else title


def _figure(figsize=(6.0, 4.2)):
    return figure(figsize)


def _band(ax, x, y, se, label: str, color: str | None = None) -> None:
    line = ax.plot(x, y, "-", label=label, color=color)[0]
    ax.fill_between(x, y - 1.96 * se, y + 1.96 * se, color=line.get_color(), alpha=0.2, lw=0)


def friction_radial(fit: Any):
    """Fig 4.2: sensor radial stress against axial stress with the polynomial regression."""
    fig, ax = _figure()
    ax.plot(fit.axial_stress, fit.radial_stress, "o", ms=3, alpha=0.6,
            label=_data("sensor readings"))
    x = np.linspace(*fit.x_range, 101)
    _band(ax, x, fit.radial_fit(x), np.sqrt(fit.radial_fit.variance(x)),
          "polynomial regression (95 % band)")
    ax.set_xlabel("axial stress from the loading machine [MPa]")
    ax.set_ylabel("radial stress at the wall [MPa]")
    ax.set_title(_title("Radial stress for different axial loadings (Fig 4.2)"))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def friction_shear(fit: Any):
    """Fig 4.3: critical wall shear against axial stress with the polynomial regression."""
    fig, ax = _figure()
    ax.plot(fit.test_axial_stress, fit.wall_shear, "o", ms=4,
            label=_data("critical tube weight / area"))
    x = np.linspace(*fit.x_range, 101)
    _band(ax, x, fit.shear_fit(x), np.sqrt(fit.shear_fit.variance(x)),
          "polynomial regression (95 % band)")
    ax.set_xlabel("axial stress from the loading machine [MPa]")
    ax.set_ylabel("frictional shear stress [MPa]")
    ax.set_title(_title("Frictional shear stress vs axial stress (Fig 4.3)"))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def friction_mu(fit: Any):
    """Fig 4.4: mu(axial stress) from the two regressions and its average."""
    fig, ax = _figure()
    x = np.linspace(*fit.x_range, 101)
    mu, se = fit.mu_of(x)
    _band(ax, x, mu, se, "mu from the regressions (95 % band)")
    ax.axhline(fit.mu.value, color="k", ls="--",
               label=f"average mu = {fit.mu.value:.3f} +- {fit.mu.stderr:.3f}")
    ax.set_xlabel("axial stress from the loading machine [MPa]")
    ax.set_ylabel("friction coefficient mu [-]")
    ax.set_title(_title("Friction coefficient vs axial stress (Fig 4.4)"))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def unloading(fit: Any, ylabel: str, title: str):
    """Figs 4.9 / 4.10: load-unload curves with the fitted unloading lines."""
    fig, ax = _figure()
    if fit.sample is None:
        ax.plot(fit.strain, fit.stress, ".-", ms=3, lw=0.8, label=_data("test data"))
    else:
        for i, sid in enumerate(dict.fromkeys(fit.sample.tolist())):
            rows = fit.sample == sid
            ax.plot(fit.strain[rows], fit.stress[rows], ".-", ms=2, lw=0.6, color="0.5",
                    label=_data("test data") if i == 0 else None)
    for i, b in enumerate(fit.branches):
        e = fit.strain[b.start:b.stop]
        ee = np.linspace(e.min(), e.max(), 2)
        ax.plot(ee, b.intercept + b.slope * ee, "r-", lw=1.5,
                label="unloading fits" if i == 0 else None)
    m = fit.modulus
    ax.set_xlabel("axial strain [-]")
    ax.set_ylabel(ylabel)
    ax.set_title(_title(f"{title}: {fit.name} = {m.value:.3g} +- {m.stderr:.2g} MPa"))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def oedometer(fit: Any):
    """Fig 4.9: loading-unloading in uniaxial strain, slope M of unloading."""
    return unloading(fit, "axial stress [MPa]", "Uniaxial strain (Fig 4.9)")


def triaxial(fit: Any):
    """Fig 4.10: piston stress (axial minus cell) against axial strain, slope E of unloading."""
    return unloading(fit, "piston stress = axial - cell [MPa]", "Triaxial (Fig 4.10)")


def mohr_circles(fit: Any):
    """Fig 4.12: Mohr circles at failure with the fitted Mohr-Coulomb envelope."""
    fig, ax = _figure((6.5, 4.2))
    theta = np.linspace(0.0, np.pi, 181)
    s3, s1 = fit.cell_pressure, fit.peak_axial_stress
    for i, (a, b) in enumerate(zip(s3, s1, strict=True)):
        c, r = 0.5 * (a + b), 0.5 * (b - a)
        ax.plot(c + r * np.cos(theta), r * np.sin(theta), "b-", lw=0.8,
                label=_data("failure circles") if i == 0 else None)
    sig = np.linspace(0.0, float(s1.max()) * 1.05, 2)
    phi, coh = fit.phi_deg.value, fit.cohesion.value
    ax.plot(sig, coh + sig * np.tan(np.radians(phi)), "r-",
            label=f"envelope: phi = {phi:.1f} deg, c = {coh:.3g} MPa")
    ax.set_xlabel("normal stress [MPa] (compression positive)")
    ax.set_ylabel("shear stress [MPa]")
    ax.set_aspect("equal")
    ax.set_ylim(bottom=0)
    ax.set_title(_title("Mohr-Coulomb failure envelope (Fig 4.12)"))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left")
    return fig


def hardening(fit: Any, extra: dict[str, tuple[float, float]] | None = None):
    """Fig 4.13: hydrostatic stress against plastic volumetric strain with eq 4.14.

    ``extra`` maps a label to further (W, D) pairs to draw (e.g. an oedometer-based fit).
    """
    from granucol.identification.hardening import hardening_law

    fig, ax = _figure()
    ax.plot(fit.eps_vp, fit.cell_pressure, ".", ms=3, label=_data("integrated air flow (eq 4.13)"))
    p = np.linspace(0.0, float(fit.cell_pressure.max()), 201)
    p0 = fit.cell_pressure[0]
    W, D = fit.W.value, fit.D.value
    ax.plot(hardening_law(p, W, D) - hardening_law(p0, W, D), p, "r-",
            label=f"eq 4.14: W = {W:.3f}, D = {D:.2f} /MPa")
    for label, (w, d) in (extra or {}).items():
        ax.plot(hardening_law(p, w, d), p, "--", label=f"{label}: W = {w:.3f}, D = {d:.2f}")
    ax.set_xlabel("plastic volumetric strain [-]")
    ax.set_ylabel("hydrostatic stress [MPa]")
    ax.set_title(_title("Hardening parameter (Fig 4.13)"))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def cap_calibration(calib: Any, flow: tuple[float, float] | None = None, fit: Any = None):
    """Fig 4.9 with the driven cap model: measured curve, oedometer-calibrated and flowmeter cap.

    ``flow`` = (W, D) of the flowmeter fit; ``fit`` the oedometer ModulusFit (full curves).
    """
    from granucol.errors import ConvergenceError
    from granucol.identification.cap import oedometer_curve

    fig, ax = _figure()
    if fit is not None:
        ax.plot(fit.strain, fit.stress, ".", ms=2, color="0.5", label=_data("test data"))
    else:
        ax.plot(calib.strain, calib.stress, ".", ms=2, color="0.5", label=_data("loading data"))
    s, e = calib.curve()
    ax.plot(e, s, "r-", label=f"cap, oedometer fit: W = {calib.W.value:.3g}, "
            f"D = {calib.D.value:.3g} /MPa")
    if flow is not None:
        try:
            sf, ef = oedometer_curve(calib.fixed, flow[0], flow[1], calib.R.value,
                                     float(calib.stress.max()), 60)
            ax.plot(ef, sf, "b--", label=f"cap, flowmeter: W = {flow[0]:.3g}, D = {flow[1]:.3g}")
        except ConvergenceError:  # the figure must not fail the command
            pass
    ax.set_xlabel("axial strain [-]")
    ax.set_ylabel("axial stress [MPa]")
    ax.set_title(_title("Uniaxial strain: cap model vs test (driver, R = "
                 f"{calib.R.value:.3g})"))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig
