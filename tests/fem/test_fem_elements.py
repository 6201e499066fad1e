"""Shape functions, quadrature and assembly invariants of the axisymmetric quads."""

import numpy as np
import pytest

from granucol.constitutive import LinearElastic
from granucol.fem.assembly import Assembler
from granucol.fem.elements import NODE_COORDS, ElementRule, gauss_2d, shape_functions
from granucol.fem.mesh import graded_coordinates, structured_mesh

KINDS = ("q4", "q8", "q9")


@pytest.mark.parametrize("kind", KINDS)
def test_shape_functions_kronecker_partition_and_derivatives(kind):
    nodes = NODE_COORDS[kind]
    N, _ = shape_functions(kind, nodes)
    np.testing.assert_allclose(N, np.eye(len(nodes)), atol=1e-14)
    rng = np.random.default_rng(0)
    p = rng.uniform(-1, 1, size=(20, 2))
    N, dN = shape_functions(kind, p)
    np.testing.assert_allclose(N.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(dN.sum(axis=1), 0.0, atol=1e-13)
    h = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        fd = (shape_functions(kind, p + e)[0] - shape_functions(kind, p - e)[0]) / (2 * h)
        np.testing.assert_allclose(dN[:, :, k], fd, atol=1e-8)
    # isoparametric: reproduces linear fields (and quadratics for q9)
    np.testing.assert_allclose(N @ nodes[:, 0], p[:, 0], atol=1e-14)
    if kind == "q9":
        q = nodes[:, 0] ** 2 * nodes[:, 1] ** 2
        np.testing.assert_allclose(N @ q, (p[:, 0] * p[:, 1]) ** 2, atol=1e-14)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_gauss_rule_exact_for_its_degree(order):
    pts, w = gauss_2d(order)
    deg = 2 * order - 1
    for a in range(deg + 1):
        exact = (1 - (-1) ** (a + 1)) / (a + 1)
        np.testing.assert_allclose(np.sum(w * pts[:, 0] ** a), exact * 2, atol=1e-14)


def test_grading_ratio_and_ends():
    x = graded_coordinates(37.5, 10, 5.0, fine_at_end=True)
    h = np.diff(x)
    assert x[0] == 0 and x[-1] == 37.5
    np.testing.assert_allclose(h[0] / h[-1], 5.0)
    assert np.all(np.diff(h) < 0)  # finest at the wall


@pytest.mark.parametrize("kind", KINDS)
def test_assembly_volume_symmetry_and_rigid_translation(kind):
    mesh = structured_mesh(2.0, 3.0, 3, 4, element=kind, grade_r=2.0, grade_z=1.5)
    asm = Assembler(mesh)
    np.testing.assert_allclose(asm.volume(), np.pi * 2.0**2 * 3.0, rtol=1e-13)
    mat = LinearElastic(10.0, 0.3)
    K = asm.stiffness(np.broadcast_to(mat.elastic_tangent(), (asm.n_qp, 4, 4)))
    assert abs(K - K.T).max() < 1e-12 * abs(K).max()
    uz = np.zeros(mesh.n_dofs)
    uz[1::2] = 1.0
    assert np.abs(K @ uz).max() < 1e-11 * abs(K).max()  # axial translation: no strain
    # a radial translation is NOT a rigid motion in axisymmetry (hoop strain)
    ur = np.zeros(mesh.n_dofs)
    ur[0::2] = 1.0
    assert np.abs(K @ ur).max() > 1e-3 * abs(K).max()
    # body force resultant = weight
    np.testing.assert_allclose(asm.body_force(2.5).sum(), 2.5 * asm.volume(), rtol=1e-13)
    # tributary wall areas sum to the wall area
    np.testing.assert_allclose(asm.nodal_areas(mesh.wall_edges).sum(), 2 * np.pi * 2.0 * 3.0)


def test_element_rule_rejects_unknown():
    with pytest.raises(ValueError):
        ElementRule("q5")
    with pytest.raises(ValueError):
        ElementRule("q4", "selective")
