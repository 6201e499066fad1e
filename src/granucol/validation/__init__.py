"""Comparisons of granucol with independent solvers (:mod:`.calculix`) and with the exact
Fourier-Bessel solution (:mod:`.fourier_bessel`)."""

from granucol.validation.fourier_bessel import compare_fourier_bessel

__all__ = ["compare_fourier_bessel"]
