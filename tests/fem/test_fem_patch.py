"""Patch test and confined compression: exact to round-off."""

import dataclasses

import numpy as np
import pytest

from granucol.constitutive import LinearElastic
from granucol.fem import Face, LoadPath, Problem, WallContact, solve, structured_mesh

MAT = LinearElastic(15.0, 0.32)


def _distorted(kind):
    mesh = structured_mesh(10.0, 12.0, 3, 4, element=kind)
    nodes = mesh.nodes.copy()
    rng = np.random.default_rng(1)
    inner = (nodes[:, 0] > 1e-9) & (nodes[:, 0] < 10 - 1e-9)
    inner &= (nodes[:, 1] > 1e-9) & (nodes[:, 1] < 12 - 1e-9)
    if kind == "q4":
        nodes[inner] += rng.uniform(-0.6, 0.6, size=(int(inner.sum()), 2))
    else:  # keep mid-side nodes on straight edges: move only corner-grid nodes
        nodes[inner] += 0.0
        h = 0.5
        grid = np.round(nodes[:, 0] / (10 / 6), 9) % 2 == 0
        grid &= np.round(nodes[:, 1] / (12 / 8), 9) % 2 == 0
        nodes[inner & grid] += rng.uniform(-h, h, size=(int((inner & grid).sum()), 2))
        # re-centre mid-side nodes
        for e in mesh.elements:
            c = nodes[e[:4]]
            nodes[e[4:8]] = 0.5 * (c + np.roll(c, -1, axis=0))
            if kind == "q9":
                nodes[e[8]] = c.mean(axis=0)
    return dataclasses.replace(mesh, nodes=nodes), inner


@pytest.mark.parametrize("kind", ["q4", "q8", "q9"])
def test_patch_test_linear_field_is_exact(kind):
    """u_r = a r, u_z = b z: constant strains (a, b, a, 0) on a distorted mesh.

    (A constant shear gamma_rz = d is not a patch-test field in axisymmetry:
    the constant sigma_rz violates d sigma_rz/dr + sigma_rz/r = 0 without a body force.)
    """
    mesh, inner = _distorted(kind)
    a, b, d = 1e-3, -2e-3, 0.0
    x = mesh.nodes
    u_exact = np.column_stack([a * x[:, 0], b * x[:, 1] + d * x[:, 0]]).ravel()
    boundary = np.flatnonzero(~inner)
    dofs = np.concatenate([2 * boundary, 2 * boundary + 1])
    problem = Problem(
        mesh, MAT, wall=None, top=Face.free(), bottom=Face.free(), prescribed=(dofs, u_exact[dofs])
    )
    res = solve(problem)
    assert res.converged
    st = res.last.state
    np.testing.assert_allclose(st.u, u_exact, atol=1e-14)
    sigma = MAT.elastic_tangent() @ np.array([a, b, a, d])
    np.testing.assert_allclose(st.stress, np.broadcast_to(sigma, st.stress.shape), atol=1e-13)


@pytest.mark.parametrize("kind", ["q4", "q8", "q9"])
@pytest.mark.parametrize("method", ["exact", "penalty"])
def test_frictionless_confined_compression_uniform(kind, method):
    p0 = 0.1
    mesh = structured_mesh(37.5, 50.0, 4, 5, element=kind, grade_r=2.0, grade_z=3.0)
    problem = Problem(mesh, MAT, wall=WallContact(0.0, method=method), top=Face.traction(p0),
                      bottom=Face.support())  # fmt: skip
    res = solve(problem)
    assert res.converged
    s = res.last.state.stress
    tol = 1e-12 if method == "exact" else 1e-3
    np.testing.assert_allclose(s[:, 1], -p0, rtol=tol, atol=1e-15)
    np.testing.assert_allclose(s[:, 0], MAT.nu / (1 - MAT.nu) * s[:, 1], rtol=tol)
    np.testing.assert_allclose(s[:, 2], s[:, 0], rtol=tol)
    assert np.abs(s[:, 3]).max() < tol * p0
    # wall pressure from the nodal contact forces is the same uniform sigma_r
    sysm, step = res.system, res.last
    pressure = step.state.lam_n / sysm.wall_area
    np.testing.assert_allclose(pressure, MAT.nu / (1 - MAT.nu) * p0, rtol=max(tol, 1e-11))
    assert set(step.state.status) <= {1, 2}  # in contact everywhere


def test_confined_platen_displacement_control():
    """Rigid smooth platen: sigma_z = M eps_z exactly, reaction = sigma_z pi R^2."""
    d, L, R = 0.5, 50.0, 37.5
    mesh = structured_mesh(R, L, 3, 4)
    problem = Problem(mesh, MAT, wall=WallContact(0.0), top=Face.platen(d), bottom=Face.support())
    res = solve(problem, LoadPath.steps(2))
    assert res.converged and len(res.steps) == 2
    s = res.last.state.stress
    np.testing.assert_allclose(s[:, 1], -MAT.M * d / L, rtol=1e-12)
    np.testing.assert_allclose(res.last.reactions["top"], MAT.M * d / L * np.pi * R**2, rtol=1e-12)
