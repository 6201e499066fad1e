"""The direct solvers of the Newton step: LAPACK's banded LU in the mesh's narrow dof order,
SuperLU, and the choice between them."""

import numpy as np
import pytest
import scipy.sparse as sp

from granucol.cases import load_case
from granucol.fem import Face, LoadPath, Problem, SolverOptions, WallContact, linear, solve
from granucol.fem.assembly import Assembler
from granucol.fem.mesh import structured_mesh
from granucol.fem.problems import material_of

CASE = load_case("alumina-pmma", {"mesh.nr": 6, "mesh.nz": 8})


def _newton_like(asm: Assembler, seed: int = 0) -> sp.csr_matrix:
    """An unsymmetric matrix on the mesh's pattern (an elastic-like tangent with an
    unsymmetric part, as a non-associated or slipping Newton matrix), held at the axis."""
    rng = np.random.default_rng(seed)
    D = np.eye(4) * 50.0 + rng.normal(scale=5.0, size=(asm.n_qp, 4, 4))
    K = asm.stiffness(D)
    held = 2 * np.flatnonzero(asm.mesh.nodes[:, 0] == 0.0)  # u_r = 0 on the axis
    held = np.concatenate([held, [2 * np.argmax(asm.mesh.nodes[:, 1]) + 1]])  # and one u_z
    free = np.ones(K.shape[0], dtype=bool)
    free[held] = False
    rows = np.repeat(np.arange(K.shape[0]), np.diff(K.indptr))
    data = K.data * (free[rows] & free[K.indices])  # Dirichlet rows as the Newton step's
    data[(rows == K.indices) & ~free[rows]] = 1.0
    return sp.csr_matrix((data, K.indices, K.indptr), shape=K.shape)


@pytest.mark.parametrize(("nr", "nz"), [(75, 25), (6, 30), (12, 4)])
def test_band_layout_numbers_across_the_short_side(nr, nz):
    """Numbered across the short side (m = min(nr, nz) + 1 nodes), a node's farthest
    neighbour is m + 1 nodes on: the half bandwidth is 2 (m + 1) + 1 dofs (75 x 25: 55 of
    3,952; the mesh's own r-first order would give 155)."""
    layout = Assembler(structured_mesh(37.5, 150.0, nr, nz)).band_layout()
    m = min(nr, nz) + 1
    assert layout.kl == layout.ku == 2 * (m + 1) + 1
    assert np.array_equal(np.sort(layout.perm), np.arange(layout.n))


@pytest.mark.parametrize(("nr", "nz", "element"),
                         [(20, 25, "q4"), (5, 40, "q8"), (30, 3, "q4"), (40, 6, "q8")])
def test_band_solve_matches_superlu_and_dense(nr, nz, element):
    asm = Assembler(structured_mesh(37.5, 100.0, nr, nz, element))
    A = _newton_like(asm)
    assert abs(A - A.T).max() > 1.0  # really unsymmetric
    b = np.random.default_rng(1).normal(size=A.shape[0])
    x_band = linear.solve(A, b, "band", band=asm.band_layout())
    x_slu = linear.solve(A, b, "superlu")
    x_dense = np.linalg.solve(A.toarray(), b)
    scale = np.abs(x_dense).max()
    assert np.linalg.norm(A @ x_band - b) <= 1e-12 * np.linalg.norm(b) * np.abs(A).max()
    assert np.abs(x_band - x_dense).max() <= 1e-10 * scale
    assert np.abs(x_band - x_slu).max() <= 1e-10 * scale


def test_band_without_a_matching_layout_makes_one():
    """A matrix of another pattern than the layout's is solved in a layout made for it."""
    asm = Assembler(structured_mesh(37.5, 100.0, 8, 10))
    other = Assembler(structured_mesh(37.5, 100.0, 10, 8))
    A = _newton_like(asm)
    b = np.ones(A.shape[0])
    assert not other.band_layout().matches(A) and asm.band_layout().matches(A)
    x = linear.solve(A, b, "band", band=other.band_layout())
    np.testing.assert_allclose(A @ x, b, atol=1e-11 * np.abs(A).max())


def test_band_singular_matrix_is_reported_as_singular():
    """The Newton loop turns "singular" into a cut-back (NewtonFailure)."""
    asm = Assembler(structured_mesh(37.5, 100.0, 4, 6))
    A = _newton_like(asm).tolil()
    A[5, :] = 0.0
    A = sp.csr_matrix(A)
    with pytest.raises(RuntimeError, match="singular"):
        linear.solve(A, np.ones(A.shape[0]), "band")


def test_auto_takes_the_band_where_it_was_measured_faster():
    """Narrow and slender (the reference 75 x 25, the thesis's 50 x 350): the band; a large
    square (100 x 100: kl = 205 > sqrt(n) = 143 and 1.7e9 multiply-adds): SuperLU."""
    for nr, nz, expected in ((75, 25, "band"), (50, 350, "band"), (100, 100, "superlu")):
        layout = Assembler(structured_mesh(37.5, 150.0, nr, nz)).band_layout()
        assert linear.resolve("auto", layout) == expected, (nr, nz)
    assert linear.resolve("auto") == "superlu"  # no layout: no band
    assert linear.resolve("band") == "band"


def test_band_and_superlu_runs_reach_the_same_state():
    """A cap column pushed by a platen against a support with Coulomb friction: both
    solvers converge to the same displacements and wall forces (within the tolerance)."""
    mesh = structured_mesh(37.5, 60.0, 6, 8)
    results = {}
    for name in ("band", "superlu"):
        problem = Problem(mesh, material_of(CASE, "cap"), wall=WallContact(0.36),
                          top=Face.platen(0.4), bottom=Face.support())  # fmt: skip
        res = solve(problem, LoadPath.steps(4), SolverOptions(linear_solver=name))
        assert res.converged
        results[name] = res.last
    band, slu = results["band"].state, results["superlu"].state
    np.testing.assert_allclose(band.u, slu.u, atol=1e-9 * np.abs(slu.u).max())
    np.testing.assert_allclose(band.lam_n, slu.lam_n, atol=1e-8 * np.abs(slu.lam_n).max())
    top = results["superlu"].reactions["top"]
    assert results["band"].reactions["top"] == pytest.approx(top, rel=1e-9)


def test_band_layout_is_used_for_an_equal_copied_pattern():
    """The Newton step builds each matrix on copies of the pattern's arrays: still the
    layout's pattern (the arrays compared, not their identity)."""
    asm = Assembler(structured_mesh(37.5, 100.0, 12, 5))
    layout = asm.band_layout()
    A = _newton_like(asm)
    copied = sp.csr_matrix((A.data.copy(), A.indices.copy(), A.indptr.copy()), shape=A.shape)
    assert layout.matches(copied) and copied.indices is not layout.indices
    b = np.arange(A.shape[0], dtype=float)
    np.testing.assert_array_equal(linear.solve(copied, b, "band", band=layout),
                                  linear.solve_band(layout, A, b))


def test_band_sums_duplicate_entries_as_superlu_does():
    A = sp.csr_matrix(([1.0, 2.0, 3.0, 4.0, 5.0], [0, 0, 1, 0, 2], [0, 2, 4, 5]), shape=(3, 3))
    b = np.ones(3)
    dense = np.linalg.solve(A.toarray(), b)  # toarray sums the duplicates
    np.testing.assert_allclose(linear.solve(A, b, "band"), dense, rtol=1e-14)
    np.testing.assert_allclose(linear.solve(A, b, "superlu"), dense, rtol=1e-14)


def test_band_rejects_what_it_cannot_solve_and_hands_complex_to_superlu():
    with pytest.raises(ValueError, match="square"):
        linear.solve(sp.csr_matrix(np.ones((2, 3))), np.ones(2), "band")
    with pytest.raises(ValueError, match="permutation"):
        linear.band_layout(np.array([0, 1, 2]), np.array([0, 1]), [np.array([0, 0])])
    assert linear.solve(sp.csr_matrix((0, 0)), np.zeros(0), "band").shape == (0,)
    A = sp.csr_matrix(np.array([[2.0 + 1.0j, 1.0], [0.5, 3.0 - 2.0j]]))
    b = np.array([1.0, 1.0j])
    np.testing.assert_allclose(linear.solve(A, b, "band"), np.linalg.solve(A.toarray(), b),
                               rtol=1e-13)
