"""The ABAQUS material cards describe granucol's surfaces (thesis eqs 5.14, 5.25, 4.14)."""

import math

import numpy as np
import pytest

from granucol.constitutive import DruckerPrager, DruckerPragerCap, drucker_prager_constants
from granucol.export.materials import cap_cards, drucker_prager_cards


def _p_q(stress):
    """ABAQUS pressure and Mises stress of tension-positive axisymmetric (rr, zz, tt, rz)."""
    s = np.asarray(stress)
    p = -(s[:, 0] + s[:, 1] + s[:, 2]) / 3.0
    dev = s[:, :3] + p[:, None]
    q = np.sqrt(1.5 * (np.sum(dev**2, axis=1) + 2 * s[:, 3] ** 2))
    return p, q


@pytest.mark.parametrize("cohesion", [0.0, 0.01])
def test_drucker_prager_returned_stresses_lie_on_the_abaqus_cone(cohesion):
    alpha, k = drucker_prager_constants(math.radians(37.0), cohesion)
    model = DruckerPrager(15.0, 0.32, alpha, k)
    n = 5
    strain = np.zeros((n, 4))
    strain[:, 0] = 0.02 * np.linspace(0.8, 1.2, n)  # axial compression, lateral extension
    strain[:, 1] = -0.06
    strain[:, 2] = 0.02
    strain[:, 3] = 0.005
    stress, _, _, _ = model.update(np.zeros((n, 4)), model.initial_state(n), strain)
    p, q = _p_q(stress)
    cards = drucker_prager_cards(alpha, k)
    d = math.sqrt(3.0) * cards.shear_yield  # TYPE=SHEAR with K = 1
    assert np.all(p > 0)  # on the cone, not at its apex
    assert np.allclose(q - p * math.tan(math.radians(cards.beta)) - d, 0.0, atol=1e-9)
    assert cards.psi == cards.beta and cards.K == 1.0


def test_cap_hydrostatic_point_and_hardening_match_abaqus_table():
    alpha, k = drucker_prager_constants(math.radians(37.0), 0.0)
    W, D, R = 0.28, 7.25, 1.4
    model = DruckerPragerCap(15.0, 0.32, alpha, k, R=R, W=W, D=D)
    cards = cap_cards(alpha, k, R, W, D, 0.0)
    table = np.array(cards.hardening)
    for e in (-0.002, -0.01, -0.03):
        strain = np.array([[e, e, e, 0.0]])  # hydrostatic compaction
        stress, state, _, _ = model.update(np.zeros((1, 4)), model.initial_state(1), strain)
        p = -stress[0, :3].mean()
        eps_p = -state[0, 0]  # compaction, positive
        assert eps_p > 0
        # on the cap at the hydrostatic axis p = p_b, and the ABAQUS table gives p_b(eps_p)
        pb = np.interp(eps_p, table[:, 1], table[:, 0])
        assert pb == pytest.approx(p, rel=2e-3)


def test_cap_ellipse_maps_onto_abaqus_cap():
    alpha, k = drucker_prager_constants(math.radians(37.0), 0.005)
    R = 1.4
    c = cap_cards(alpha, k, R, 0.28, 7.25, 0.3)
    X = 0.3  # granucol X (compression-positive I1 on the axis)
    L = (X - R * k) / (1 + R * alpha)
    xi = np.linspace(L, X, 7)
    t = np.sqrt(np.maximum((X - L) ** 2 - (xi - L) ** 2, 0.0)) / R  # eq 5.25
    p, q = xi / 3.0, math.sqrt(3.0) * t
    pa = L / 3.0
    tanb = math.tan(math.radians(c.beta))
    lhs = np.sqrt((p - pa) ** 2 + (c.R * q) ** 2)
    assert np.allclose(lhs, c.R * (c.d + pa * tanb), rtol=1e-12)
    assert c.eps0 == pytest.approx(0.28 * (1 - math.exp(-7.25 * X / 3)))
