"""Linear elasticity: moduli, constructors, the interface contract."""

from __future__ import annotations

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import LinearElastic, Material, from_case
from granucol.constitutive.base import invariants


def test_reference_moduli():
    mat = LinearElastic(15.0, 0.32)
    assert mat.K == pytest.approx(15.0 / (3 * 0.36))
    assert mat.G == pytest.approx(15.0 / 2.64)
    assert mat.M == pytest.approx(21.5, abs=0.05)  # thesis 4.2: M = 21.5 MPa


@pytest.mark.parametrize("ncomp", [4, 6])
def test_constructors_round_trip(ncomp):
    ref = LinearElastic(15.0, 0.32)
    for other in (
        LinearElastic.from_bulk_shear(ref.K, ref.G),
        LinearElastic.from_constrained(ref.M, ref.nu),
        LinearElastic.from_constrained_young(ref.M, ref.E),
    ):
        assert other.E == pytest.approx(ref.E)
        assert other.nu == pytest.approx(ref.nu)
        np.testing.assert_allclose(other.elastic_tangent(ncomp), ref.elastic_tangent(ncomp))


def test_tangent_matches_hooke_axisymmetric():
    E, nu = 15.0, 0.32
    mat = LinearElastic(E, nu)
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    G = E / (2 * (1 + nu))
    expected = np.array(
        [
            [lam + 2 * G, lam, lam, 0.0],
            [lam, lam + 2 * G, lam, 0.0],
            [lam, lam, lam + 2 * G, 0.0],
            [0.0, 0.0, 0.0, G],  # engineering shear strain: tau = G gamma
        ]
    )
    np.testing.assert_allclose(mat.elastic_tangent(4), expected)
    d6 = mat.elastic_tangent(6)
    np.testing.assert_allclose(d6[3:, 3:], G * np.eye(3))


def test_uniaxial_strain_gives_constrained_modulus():
    mat = LinearElastic(15.0, 0.32)
    n = 3
    stress = np.zeros((n, 4))
    dstrain = np.zeros((n, 4))
    dstrain[:, 1] = -0.01 * np.arange(1, n + 1)
    new, state, tangent, _ = mat.update(stress, mat.initial_state(n), dstrain)
    np.testing.assert_allclose(new[:, 1], mat.M * dstrain[:, 1])
    np.testing.assert_allclose(new[:, 0] / new[:, 1], mat.nu / (1 - mat.nu))  # K0 = nu/(1-nu)
    assert tangent.shape == (n, 4, 4)
    assert np.all(state[:, mat.state_index("regime")] == 0)


def test_update_does_not_modify_inputs_and_is_linear():
    rng = np.random.default_rng(1)
    mat = LinearElastic(15.0, 0.32)
    stress = rng.normal(size=(5, 6))
    dstrain = rng.normal(size=(5, 6)) * 1e-3
    state = mat.initial_state(5)
    copies = stress.copy(), dstrain.copy(), state.copy()
    new, _, _, _ = mat.update(stress, state, dstrain)
    for a, b in zip((stress, dstrain, state), copies, strict=True):
        np.testing.assert_array_equal(a, b)
    new2, _, _, _ = mat.update(stress, state, 2 * dstrain)
    np.testing.assert_allclose(new2 - stress, 2 * (new - stress))
    # volumetric / deviatoric split: dI1 = 3K deps_v, dsqrt(J2) via 2G
    i1, _, _ = invariants(new - stress)
    np.testing.assert_allclose(i1, 3 * mat.K * dstrain[:, :3].sum(axis=1))


def test_from_case_elastic_and_interface():
    case = load_case("alumina-pmma")
    mat = from_case(case, "elastic")
    assert isinstance(mat, Material)
    assert mat.E == pytest.approx(15.0) and mat.nu == pytest.approx(0.32)
    assert mat.initial_state(7).shape == (7, len(mat.state_names))
    assert "regime" in mat.state_names


def test_bad_shapes_raise():
    mat = LinearElastic(15.0, 0.32)
    with pytest.raises(ValueError):
        mat.update(np.zeros((2, 5)), mat.initial_state(2), np.zeros((2, 5)))
    with pytest.raises(ValueError):
        mat.update(np.zeros((2, 4)), mat.initial_state(3), np.zeros((2, 4)))
