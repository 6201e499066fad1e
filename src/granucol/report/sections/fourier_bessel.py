"""The Fourier-Bessel section: the exact elastic column and its K(z) iteration (chapter 3)."""

from __future__ import annotations

import numpy as np

from granucol.cases import Case
from granucol.report.model import Row, Section, counted, fmt


def fourier_bessel_section(case: Case, quick: bool = False) -> Section:
    from granucol import figure_data
    from granucol import fourier_bessel as fb
    from granucol.plots import fourier_bessel as plots

    problem = fb.from_case(case)
    z = np.linspace(0.0, problem.length, 151 if quick else 301)
    improvement = fb.improve(problem, max(case.fourier_bessel.iterations, 2), z=z)
    sec = Section(
        "Fourier-Bessel exact elastic solution (chapter 3, section 6.1.1)",
        f"N = {problem.terms}, sampling length L = {problem.sampling_length:g} mm, "
        f"Lcyl = {problem.length:g} mm, nu = {problem.nu:g}, mu = {problem.mu:g}; Janssen-shear "
        "wall condition (eq 3.91) and the K(z) improvement iteration of Fig 3.13 (exponential "
        "regression, z in cm).",
    )
    first, last = improvement.iterations[0], improvement.final
    upper = z <= 100.0  # Figs 3.14 / 3.15 show 0-10 cm
    err0 = _mu_close_error(first.mu_close[upper], problem.mu)
    err2 = _mu_close_error(last.mu_close[upper], problem.mu)
    sec.figures += [
        ("Fig 3.8: the first eigenfunctions",
         plots.eigenfunctions(figure_data.eigenfunctions(problem))),
        ("Fig 3.12: mu_close of the Janssen-shear solution",
         plots.mu_close(z, first.mu_close, problem.mu, f"N = {problem.terms}")),
        ("Fig 3.14: improved K(z)", plots.k_functions(improvement, problem.K)),
        ("Fig 3.15: mu_close after the iterations", plots.improved_mu_close(improvement,
                                                                            problem.mu)),
    ]
    if not quick:
        sec.figures += [
            ("Fig 3.10: sampling error",
             plots.sampling_error(figure_data.sampling_error(problem))),
            ("Fig 3.11: truncation error",
             plots.truncation_error(figure_data.truncation_error(problem))),
        ]
        r = np.linspace(0.0, problem.radius, 31)
        fields = first.solution.fields(r, z)
        for name, (prefix, _, _) in plots.FIELD_FIGURES.items():
            sec.figures.append((f"{prefix.replace('fig', 'Fig ').replace('_', '.')}: {name}",
                                plots.field_surface(fields, name)))
    thesis_setting = (problem.radius, problem.length, problem.sampling_length, problem.terms,
                      problem.nu, problem.mu) == (37.5, 150.0, 200.0, 50, 0.32, 0.36)
    if thesis_setting:
        k_at = np.interp([50.0, 100.0], z, last.K)
        sec.rows += [
            Row("Fig 3.12", "Janssen error of mu_close, 0-10 cm (max / mean)", "about 3 %",
                f"{100 * err0.max():.2f} % / {100 * err0.mean():.2f} %"),
            Row("Fig 3.15", f"error after {counted(last.index, 'iteration')}, 0-10 cm (max / mean)",
                "< 0.5 %", f"{100 * err2.max():.2f} % / {100 * err2.mean():.2f} %"),
            Row("Fig 3.14", "improved K at z = 5 cm / 10 cm", "0.48-0.49",
                f"{k_at[0]:.4f} / {k_at[1]:.4f}"),
            Row("section 3.6.1", "section mean sigma_z at Lcyl (N = 50)", "> 0",
                f"{fmt(float(first.solution.mean_sigma_z(np.array([problem.length]))[0]))} MPa"),
        ]
    if problem.mu > 0:
        sec.text += (f" Janssen error 0-10 cm: max {100 * err0.max():.2f} % before, "
                     f"{100 * err2.max():.2f} % after {counted(last.index, 'iteration')}.")
    else:  # no relative error of mu_close against mu = 0: its absolute value instead
        sec.text += (f" Frictionless wall: mu_close 0-10 cm at most {err0.max():.2g} before, "
                     f"{err2.max():.2g} after {counted(last.index, 'iteration')} (absolute).")
    return sec


def _mu_close_error(mu_close: np.ndarray, mu: float) -> np.ndarray:
    """Janssen's error |mu_close / mu - 1| (Figs 3.12, 3.15); on a frictionless wall,
    where it has no meaning, |mu_close|."""
    return np.abs(mu_close / mu - 1) if mu > 0 else np.abs(mu_close)
