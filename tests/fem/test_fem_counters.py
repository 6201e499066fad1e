"""What a solve ran (SolverCounters), the stiffness of a constant-tangent material assembled
once, and the sparse strain operator against the element loops it replaces."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from fem_materials import LimitedCap

from granucol.cases import load_case
from granucol.fem import SolverCounters, SolverOptions, System, solve
from granucol.fem.problems import long_column, material_of, uniaxial_strain

CASE = load_case("alumina-pmma", {"mesh.nr": 3, "mesh.nz": 4})


def test_counters_include_failed_increments_and_their_iterations():
    setup = uniaxial_strain(CASE, model="cap", steps=3)
    base = material_of(CASE, "cap")
    limited = LimitedCap(base.E, base.nu, base.alpha, base.k, base.R, base.W, base.D, base.X0)
    problem = dataclasses.replace(setup.problem, material=limited)
    system = System(problem)
    res = solve(problem, setup.path, system=system)
    assert res.converged
    c = system.counters
    cutbacks = sum(s.cutbacks for s in res.steps)
    assert cutbacks >= 1
    assert c.failed_increments == cutbacks  # every cut back increment was a failure
    assert c.increments == len(res.steps) + cutbacks
    converged = sum(s.iterations for s in res.steps)
    assert c.newton_iterations >= converged  # failed increments' iterations count too
    # one material update per Newton iterate and one for each increment's first iterate
    assert c.material_updates >= c.newton_iterations + len(res.steps)
    diff = c.since(SolverCounters())
    assert diff == c and diff.to_dict()["increments"] == c.increments


def test_a_constant_tangent_is_assembled_once_and_handed_out_as_copies():
    setup = long_column(load_case("alumina-pmma", {"mesh.nr": 4, "mesh.nz": 20}))
    system = System(setup.problem)
    tangent = np.broadcast_to(system._d_el, (system.asm.n_qp, 4, 4))
    opts = SolverOptions()
    first = system.stiffness(tangent, opts)
    assembled = system.asm.stiffness(np.ascontiguousarray(tangent), compiled=False)
    assert abs(first - assembled).max() == 0.0
    first.data[:] = 0.0  # a caller adds to its copy (the wall's rows): the cache is intact
    again = system.stiffness(tangent, opts)
    assert abs(again - assembled).max() == 0.0
    res = solve(setup.problem, setup.path, system=system)
    assert res.converged
    # the same solution as with the stiffness assembled at every iteration
    fresh = System(setup.problem)
    fresh._k_constant = None  # the stiffness assembled at every iteration
    ref = solve(setup.problem, setup.path, system=fresh)
    np.testing.assert_allclose(res.last.state.u, ref.last.state.u, rtol=1e-12, atol=1e-14)


@pytest.fixture(scope="module")
def assembler():
    return System(long_column(load_case("alumina-pmma", {"mesh.nr": 5, "mesh.nz": 7})).problem).asm


def test_sparse_strain_operator_is_the_element_b_matrices(assembler):
    a = assembler
    u = np.random.default_rng(1).normal(size=a.n_dofs)
    by_elements = np.einsum("eqia,ea->eqi", a.B, u[a.dofs]).reshape(-1, 4)
    np.testing.assert_allclose(a.strain(u), by_elements, rtol=1e-13, atol=1e-15)
    stress = np.random.default_rng(2).normal(size=(a.n_qp, 4))
    s = stress.reshape(a.B.shape[0], a.nq, 4)
    fe = np.einsum("eqia,eqi,eq->ea", a.B, s, a.weights)
    by_elements = np.bincount(a.dofs.ravel(), weights=fe.ravel(), minlength=a.n_dofs)
    np.testing.assert_allclose(a.internal_force(stress), by_elements, rtol=1e-12, atol=1e-13)


def test_internal_force_of_a_linear_stress_field_is_k_u(assembler):
    """Virtual work: f_int(D eps(u)) = K u, for the operators built independently."""
    a = assembler
    d = material_of(CASE, "elastic").elastic_tangent(4)
    u = np.random.default_rng(3).normal(size=a.n_dofs)
    stress = a.strain(u) @ d.T
    K = a.stiffness(np.broadcast_to(d, (a.n_qp, 4, 4)).copy())
    np.testing.assert_allclose(a.internal_force(stress), K @ u, rtol=1e-11,
                               atol=1e-12 * np.abs(K @ u).max())


def test_compiled_weak_points_are_the_reference_test():
    """The tangent-floor test (every |D_ij| below a limit) compiled and in numpy, with the
    edge cases: an entry exactly at the limit, a nan (never weak), an inf, all zero."""
    from granucol.fem.assembly import kernel

    if kernel() is None:
        pytest.skip("numba not installed or GRANUCOL_NUMBA=0")
    rng = np.random.default_rng(8)
    D = rng.normal(scale=1e-3, size=(200, 4, 4)) * rng.choice([1e-4, 1.0, 10.0], (200, 1, 1))
    D[0] = 0.0
    D[1, 2, 3] = np.nan
    D[2, 0, 0] = -np.inf
    D[3] = 0.0
    D[3, 1, 1] = 1e-4  # exactly the limit: not below it
    limit = 1e-4
    reference = np.abs(D).reshape(200, -1).max(axis=1) < limit
    np.testing.assert_array_equal(kernel().weak_points(D, limit), reference)
    assert reference[0] and not reference[1] and not reference[2] and not reference[3]
    assert 0 < reference.sum() < 200


def test_compiled_stiffness_is_the_reference_assembly(assembler):
    """The numba loop (B's axisymmetric layout) and the einsum reference: the same K."""
    from granucol.fem.assembly import kernel

    a = assembler
    if kernel() is None:
        pytest.skip("numba not installed or GRANUCOL_NUMBA=0")
    # the layout the loop relies on: rr at u_r, zz at u_z, tt at u_r, rz at both
    B = a.B
    assert np.all(B[:, :, 0, 1::2] == 0) and np.all(B[:, :, 1, 0::2] == 0)
    assert np.all(B[:, :, 2, 1::2] == 0)
    np.testing.assert_array_equal(B[:, :, 3, 0::2], B[:, :, 1, 1::2])
    np.testing.assert_array_equal(B[:, :, 3, 1::2], B[:, :, 0, 0::2])
    tangent = np.random.default_rng(4).normal(size=(a.n_qp, 4, 4))  # unsymmetric too
    K, ref = a.stiffness(tangent), a.stiffness_reference(tangent)
    np.testing.assert_array_equal(K.indptr, ref.indptr)
    np.testing.assert_array_equal(K.indices, ref.indices)
    np.testing.assert_allclose(K.data, ref.data, rtol=0, atol=1e-13 * np.abs(ref.data).max())
