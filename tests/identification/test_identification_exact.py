"""Closed forms: nu from E, M (eq 4.6), Drucker-Prager matching (eqs 5.15-5.17), eqs 2.23-2.30."""

import math

import numpy as np
import pytest

from granucol.errors import InputError
from granucol.identification.elastic import constrained_modulus, poisson_from_E_M
from granucol.identification.failure import drucker_prager_from_mohr_coulomb
from granucol.identification.weight_volume import weight_volume_relations


def test_nu_from_thesis_E_and_M():
    nu = poisson_from_E_M(15.0, 21.5)
    assert round(nu, 2) == 0.32  # thesis 4.2.4
    # eq 4.6 solved for nu: 2 M nu^2 + (M - E) nu - (M - E) = 0, the positive root
    E, M = 15.0, 21.5
    root = (-(M - E) + math.sqrt((M - E) ** 2 + 8 * M * (M - E))) / (4 * M)
    assert nu == pytest.approx(root, rel=1e-12)
    assert root == pytest.approx(0.32049, abs=1e-5)  # the value docs/identification.md prints
    assert constrained_modulus(15.0, nu) == pytest.approx(21.5, rel=1e-12)  # inverts eq 4.6


@pytest.mark.parametrize("nu", [0.0, 0.1, 0.25, 0.32, 0.45, 0.499])
def test_poisson_inverts_constrained_modulus(nu):
    E = 15.0
    assert poisson_from_E_M(E, constrained_modulus(E, nu)) == pytest.approx(nu, abs=1e-10)


def test_the_other_root_is_negative():
    # M/E = f(nu) has its minimum 1 at nu = 0; for M > E the second root is negative
    E, M = 15.0, 21.5
    d = M - E
    other = (-d - math.sqrt(d * d + 8 * M * d)) / (4 * M)
    assert -1 < other < 0
    assert constrained_modulus(E, other) == pytest.approx(M, rel=1e-12)


def test_M_below_E_has_no_poisson_ratio():
    with pytest.raises(InputError, match="M >= E"):
        poisson_from_E_M(15.0, 14.0)


def test_alpha_from_phi_37():
    alpha, k = drucker_prager_from_mohr_coulomb(37.0, 0.0, "outer")
    assert round(alpha, 2) == 0.29 and k == 0.0  # thesis 5.2.1
    assert math.degrees(math.atan(alpha)) == pytest.approx(16.16, abs=0.005)


def _principal_invariants(s1, s2, s3):
    """I1, sqrt(J2) of principal stresses (tension positive)."""
    s = np.array([s1, s2, s3])
    dev = s - s.mean()
    return s.sum(), math.sqrt(0.5 * dev @ dev)


@pytest.mark.parametrize(("phi", "c"), [(37.0, 0.0), (30.0, 0.01), (20.0, 0.05)])
def test_outer_cone_passes_through_compression_corners(phi, c):
    """Triaxial compression at Mohr-Coulomb failure lies on the outer cone (and not the inner)."""
    p = math.radians(phi)
    n_phi = (1 + math.sin(p)) / (1 - math.sin(p))
    s3 = 0.1  # confining (compression positive)
    s1 = s3 * n_phi + 2 * c * math.sqrt(n_phi)  # Mohr-Coulomb failure, sigma_1 major
    I1, t = _principal_invariants(-s1, -s3, -s3)  # tension-positive
    alpha, k = drucker_prager_from_mohr_coulomb(phi, c, "outer")
    assert alpha * I1 + t - k == pytest.approx(0.0, abs=1e-12)
    # triaxial extension at Mohr-Coulomb failure lies on the inner cone
    I1e, te = _principal_invariants(-s1, -s1, -s3)
    alpha_i, k_i = drucker_prager_from_mohr_coulomb(phi, c, "inner")
    assert alpha_i * I1e + te - k_i == pytest.approx(0.0, abs=1e-12)


def test_bad_drucker_prager_input():
    with pytest.raises(InputError):
        drucker_prager_from_mohr_coulomb(95.0, 0.0)
    with pytest.raises(InputError):
        drucker_prager_from_mohr_coulomb(30.0, -1.0)
    with pytest.raises(InputError):
        drucker_prager_from_mohr_coulomb(30.0, 0.0, "sideways")


def test_weight_volume_thesis_numbers():
    """100 g, 3.28 cm in the 7.5 cm tube, rho_p = 1.8 g/cm^3 (thesis 2.4.3)."""
    r = weight_volume_relations(100.0, 32.8, 75.0, 1.8)
    assert r["volume_cm3"] == pytest.approx(145, abs=0.5)  # "V = 145 cm^3"
    assert r["solid_volume_cm3"] == pytest.approx(56, abs=0.5)  # "Vs = 56 cm^3"
    assert round(float(r["density_g_per_cm3"]), 2) == 0.69  # eq 2.30
    # exact values: eqs 2.24, 2.25 (the printed e = 1.56, n = 0.61 are rounded too early)
    V = math.pi * 3.75**2 * 3.28  # cm^3, the fill cylinder
    Vs = 100.0 / 1.8  # cm^3, the solids (eq 2.23)
    assert r["void_ratio"] == pytest.approx((V - Vs) / Vs, rel=1e-12)  # eq 2.24: 1.6083
    assert r["porosity"] == pytest.approx((V - Vs) / V, rel=1e-12)  # eq 2.25: 0.6166
    assert r["density_g_per_cm3"] == pytest.approx(100.0 / V, rel=1e-12)  # eq 2.30
    # eq 2.26 holds between them
    n = float(r["porosity"])
    assert r["void_ratio"] == pytest.approx(n / (1 - n), rel=1e-12)


def test_weight_volume_erratum_reproduces_printed_values():
    """The printed eqs 2.28-2.29 follow from V = 145 and Vs = 56 rounded, then n rounded."""
    n_printed = round((145 - 56) / 145, 2)
    assert n_printed == 0.61  # eq 2.29
    assert round(n_printed / (1 - n_printed), 2) == 1.56  # eq 2.28 via eq 2.26
