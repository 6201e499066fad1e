"""Material-point plots: stress path with moving yield surfaces (Figs 5.7, 5.9) and the
volumetric strain (Figs 5.8, 5.10).

The axes are drawn compression-positive, as in the thesis (``-I1`` and ``-eps_v``); the data
passed in are the driver's tension-positive results.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from granucol.plots import pyplot


def _figure(**kwargs: Any):
    return pyplot().subplots(**kwargs)


def meridional(result: Any, material: Any, title: str = "", n_caps: int = 6):
    """Stress path in the meridional plane (-I1, sqrt(J2)) with the cone and the caps."""
    fig, ax = _figure(figsize=(6.4, 4.4))
    xi = -np.asarray(result.I1)
    t = np.asarray(result.sqrtJ2)
    ax.plot(xi, t, "k.-", ms=3, lw=1.2, label="stress path")
    xi_max = max(float(xi.max()), 1e-6) * 1.25
    alpha = getattr(material, "alpha", None)
    k = float(getattr(material, "k", 0.0))
    if alpha is not None:
        x = np.linspace(min(0.0, -k / alpha if alpha else 0.0), xi_max, 50)
        ax.plot(x, k + alpha * x, "C3-", lw=1.0, label=f"Drucker-Prager cone, alpha = {alpha:.3f}")
    X = getattr(result, "X", None)
    cap = getattr(material, "cap", None)
    if X is not None and cap is not None:
        X = np.asarray(X)
        picks = np.unique(np.linspace(0, len(X) - 1, n_caps).round().astype(int))
        for j, i in enumerate(picks):
            Xi = float(X[i])
            L = max(float(cap.L(np.array(Xi))), 0.0)
            if Xi <= L:
                continue
            x = np.linspace(L, Xi, 80)
            y = np.sqrt(np.maximum((Xi - L) ** 2 - (x - L) ** 2, 0.0)) / cap.R
            ax.plot(
                x,
                y,
                "C0-",
                lw=0.8,
                alpha=0.35 + 0.65 * j / max(len(picks) - 1, 1),
                label="cap (increasing X)" if j == len(picks) - 1 else None,
            )
            xi_max = max(xi_max, Xi * 1.05)
    ax.set_xlim(left=min(0.0, float(xi.min())), right=xi_max)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("-I1 (compression positive) [MPa]")
    ax.set_ylabel("sqrt(J2) [MPa]")
    ax.set_title(title or "Stress path in the meridional plane")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def volumetric(result: Any, title: str = ""):
    """Total and plastic volumetric strain against -I1 = 3p (Fig 5.8 axes)."""
    fig, ax = _figure(figsize=(6.4, 4.4))
    xi = -np.asarray(result.I1)
    ax.plot(xi, -np.asarray(result.eps_v), "k.-", ms=3, lw=1.2, label="total")
    ax.plot(xi, -np.asarray(result.eps_v_plastic), "C1--", lw=1.0, label="plastic")
    ax.set_xlabel("-I1 = 3p (compression positive) [MPa]")
    ax.set_ylabel("-eps_v (compaction positive) [-]")
    ax.set_title(title or "Volumetric strain")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def stress_strain(result: Any, title: str = ""):
    """Axial stress and stress difference against axial strain (triaxial / oedometer)."""
    fig, ax = _figure(figsize=(6.4, 4.4))
    ez = -np.asarray(result.strain)[:, 1]
    sz = -np.asarray(result.stress)[:, 1]
    sr = -np.asarray(result.stress)[:, 0]
    ax.plot(ez, sz, "k.-", ms=3, lw=1.2, label="sigma_z")
    ax.plot(ez, sz - sr, "C2-", lw=1.0, label="sigma_z - sigma_r")
    ax.set_xlabel("-eps_z (compression positive) [-]")
    ax.set_ylabel("stress (compression positive) [MPa]")
    ax.set_title(title or "Axial response")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
