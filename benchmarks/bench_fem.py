"""Benchmark of granucol.fem (plain script: measures and prints, asserts nothing).

1. The thesis's 50 x 350 Q4 long elastic column (6.1.2): mesh + assembly,
   the full contact solve with Coulomb friction (iterations, time).
2. The same mesh with a frictionless bilateral wall (u_r = 0 at r = R), one
   linear solve, in granucol.fem and in scikit-fem (if installed: it is a
   dev-only dependency) in the same process; the time ratio and the
   difference of the solutions.
3. Sparse direct solvers on the 50 x 350 matrix: SuperLU with COLAMD and
   with MMD(A^T + A), PARDISO (pypardiso) and UMFPACK if installed.
4. The uniaxial strain test with the cap model (20 x 25, 20 increments):
   time and Newton iterations per increment.

Run: python benchmarks/bench_fem.py [--quick]
"""

from __future__ import annotations

import importlib.util
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granucol.cases import load_case
from granucol.constitutive import LinearElastic
from granucol.fem import Face, Problem, System, WallContact, solve, structured_mesh
from granucol.fem.problems import uniaxial_strain

QUICK = "--quick" in sys.argv
NR, NZ = (20, 140) if QUICK else (50, 350)
R, L, P0 = 37.5, 350.0, 0.1
MAT = LinearElastic(15.0, 0.32)


def timed(fn, *args, repeat=1, **kw):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args, **kw)
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_friction() -> None:
    t_mesh, mesh = timed(structured_mesh, R, L, NR, NZ)
    problem = Problem(mesh, MAT, wall=WallContact(0.36), top=Face.traction(P0, rough=True),
                      bottom=Face.support())  # fmt: skip
    t_sys, system = timed(System, problem)
    n = system.asm.n_qp
    tangent = np.broadcast_to(MAT.elastic_tangent(), (n, 4, 4)).copy()
    t_K, _ = timed(system.asm.stiffness, tangent, repeat=3)
    t_solve, res = timed(solve, problem, system=system)
    step = res.last
    print(f"[1] long column {NR} x {NZ} Q4, {mesh.n_dofs} dofs, mu = 0.36 (exact contact)")
    print(f"    mesh {t_mesh:.3f} s, setup (B, pattern) {t_sys:.3f} s, one assembly {t_K:.3f} s")
    print(f"    contact solve {t_solve:.2f} s, {step.iterations} Newton/active-set iterations, "
          f"force balance error {step.force_balance_error:.1e}")  # fmt: skip


def _skfem_solve(mesh, dirichlet_mask):
    import skfem
    from skfem.helpers import dot  # noqa: F401

    m = skfem.MeshQuad(mesh.nodes.T.copy(), mesh.elements.T.copy())
    e = skfem.ElementVector(skfem.ElementQuad1())
    basis = skfem.Basis(m, e, intorder=2)
    D = MAT.elastic_tangent()

    @skfem.BilinearForm
    def stiffness(u, v, w):
        r = w.x[0]
        eu = [u.grad[0][0], u.grad[1][1], u.value[0] / r, u.grad[0][1] + u.grad[1][0]]
        ev = [v.grad[0][0], v.grad[1][1], v.value[0] / r, v.grad[0][1] + v.grad[1][0]]
        out = 0.0
        for i in range(4):
            for j in range(4):
                if D[i, j] != 0.0:
                    out = out + ev[i] * D[i, j] * eu[j]
        return 2 * np.pi * r * out

    top = m.facets_satisfying(lambda x: np.isclose(x[1], 0.0))
    fb = skfem.FacetBasis(m, e, facets=top, intorder=2)

    @skfem.LinearForm
    def load(v, w):
        return 2 * np.pi * w.x[0] * P0 * v.value[1]

    K = stiffness.assemble(basis)
    f = load.assemble(fb)
    # granucol's dof numbering is node-interleaved (2 n, 2 n + 1); skfem's is too for
    # ElementVector(ElementQuad1) on a MeshQuad (nodal dofs u^1, u^2 per node)
    D_dofs = np.flatnonzero(dirichlet_mask)
    x = skfem.solve(*skfem.condense(K, f, D=D_dofs))
    return x


def bench_skfem() -> None:
    mesh = structured_mesh(R, L, NR, NZ)
    wr = 2 * mesh.wall_nodes
    problem = Problem(mesh, MAT, wall=None, top=Face.traction(P0), bottom=Face.support(),
                      prescribed=(wr, np.zeros(wr.size)))  # fmt: skip

    def ours():
        return solve(problem)

    t_ours, res = timed(ours, repeat=3)
    sysm = res.system
    print(f"[2] frictionless bilateral wall (u_r = 0 at r = R), {mesh.n_dofs} dofs, one solve")
    print(f"    granucol.fem (setup + assembly + solve): {t_ours:.3f} s "
          f"({res.last.iterations} iteration)")  # fmt: skip
    if importlib.util.find_spec("skfem") is None:
        print("    scikit-fem not installed (pip install scikit-fem): comparison skipped")
        return
    mask = sysm.is_dirichlet.copy()
    t_sk, x = timed(_skfem_solve, mesh, mask, repeat=3)
    t_ours = min(t_ours, timed(ours, repeat=2)[0])  # interleaved: the machine load varies
    u = res.last.state.u
    diff = np.max(np.abs(x - u)) / np.max(np.abs(u))
    print(f"    scikit-fem (assembly + solve, same mesh): {t_sk:.3f} s; "
          f"ratio skfem / granucol = {t_sk / t_ours:.2f}; max |u_sk - u| / max|u| = {diff:.1e}")


def bench_linear_solvers() -> None:
    mesh = structured_mesh(R, L, NR, NZ)
    problem = Problem(mesh, MAT, wall=WallContact(0.36), top=Face.traction(P0, rough=True),
                      bottom=Face.support())  # fmt: skip
    s = System(problem)
    K = s.asm.stiffness(np.broadcast_to(MAT.elastic_tangent(), (s.asm.n_qp, 4, 4)))
    mask = s.is_dirichlet.copy()
    mask[s.wr] = True
    free = ~mask
    data = K.data * (free[s.row_of] & free[s.col_of])
    data[s.diag_pos[mask]] = 1.0
    A = sp.csr_matrix((data, K.indices, K.indptr), shape=K.shape).tocsc()
    b = np.random.default_rng(0).standard_normal(A.shape[0])
    print(f"[3] sparse direct solvers, {A.shape[0]} unknowns, nnz {A.nnz}")
    for spec, thresh in (("COLAMD", 1.0), ("MMD_AT_PLUS_A", 0.01)):
        t, lu = timed(spla.splu, A, permc_spec=spec, diag_pivot_thresh=thresh, repeat=2)
        x = lu.solve(b)
        print(f"    SuperLU {spec:<14} factor {t:.3f} s, fill {lu.nnz / A.nnz:.1f}x, "
              f"residual {np.linalg.norm(A @ x - b):.1e}")  # fmt: skip
    if importlib.util.find_spec("pypardiso"):
        import pypardiso

        t0 = time.perf_counter()
        x = pypardiso.spsolve(A.tocsr(), b)
        elapsed = time.perf_counter() - t0
        print(f"    PARDISO (pypardiso)    analyse + factor + solve {elapsed:.3f} s")
    else:
        print("    PARDISO: pypardiso not installed")
    if importlib.util.find_spec("scikits") and importlib.util.find_spec("scikits.umfpack"):
        t, _ = timed(spla.spsolve, A, b, use_umfpack=True)
        print(f"    UMFPACK                {t:.3f} s")
    else:
        print("    UMFPACK: scikit-umfpack not installed")


def bench_uniaxial_cap() -> None:
    case = load_case("alumina-pmma")
    setup = uniaxial_strain(case, model="cap")
    t, res = timed(solve, setup.problem, setup.path)
    its = [s.iterations for s in res.steps]
    print(f"[4] uniaxial strain, cap, {setup.problem.mesh.nr} x {setup.problem.mesh.nz} Q4, "
          f"{len(res.steps)} increments: {t:.2f} s, Newton iterations {its} (total {sum(its)}), "
          f"loading-end sigma_z = {res.last.reactions['top'] / (np.pi * R**2):.4f} MPa")


if __name__ == "__main__":
    bench_friction()
    bench_skfem()
    bench_linear_solvers()
    bench_uniaxial_cap()
