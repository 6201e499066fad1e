"""Benchmark of granucol.fem (plain script: measures and prints, asserts nothing).

1. The frictional problem ``granucol fem long-column --no-compare`` runs (the
   thesis's 50 x 350 Q4 long elastic column, 6.1.2, Coulomb wall friction):
   the whole command as a subprocess, and in-process the System construction
   and the solve (Newton iterations, LU factorizations, solver counters).
2. granucol.fem against scikit-fem (if installed: a dev-only dependency) on the
   same linear problem, the 50 x 350 column with a frictionless bilateral wall
   (u_r = 0 at r = R), made comparable:
   - one mesh (the same node coordinates and Q4 connectivity arrays handed to
     both) and one dof numbering (both node-interleaved, 2 n = u_r and
     2 n + 1 = u_z; checked, and granucol is also timed in scikit-fem's order
     if they ever differ);
   - 2 x 2 Gauss points in both (checked);
   - the same axisymmetric weak form: strains (rr, zz, tt, rz), hoop strain
     u_r / r, volume 2 pi r dr dz;
   - setup (granucol ``Assembler(mesh)``; scikit-fem ``MeshQuad`` + ``Basis``),
     assembly of K and the solve timed separately, medians of repeats taken
     in turns (granucol, scikit-fem, granucol, ...) after a warm-up;
   - one solve routine for both matrices (condense the Dirichlet dofs, then
     scipy SuperLU with the permc_spec granucol uses), so the solve column
     compares matrices, not solvers. Each code's own solve path is listed
     apart, labelled as such.
3. Sparse direct solvers on the 50 x 350 Newton matrix: SuperLU with COLAMD and
   with MMD(A^T + A), PARDISO (pypardiso) and UMFPACK if installed; then (3b) LAPACK's
   banded LU in the mesh's narrow dof order against SuperLU over structured meshes from
   8 x 16 to 150 x 150 (the measurement behind ``linear.band_worthwhile``).
4. The uniaxial strain test with the cap model (20 x 25, 20 increments).

Times are wall-clock medians (the machine may be shared: the load average is
printed with the results), with one BLAS thread as the granucol command runs
(``OPENBLAS_NUM_THREADS=1`` unless the environment sets it). ``--quick`` runs
a small mesh (20 x 140) and fewer repeats, as a smoke test.

Run: python benchmarks/bench_fem.py [--quick]
"""

from __future__ import annotations

import os

# one BLAS thread, as the granucol command sets it (numpy is not imported yet), so the
# in-process times and the command's compare; both codes in [2] run under the same setting
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import importlib.util
import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granucol.cases import load_case
from granucol.constitutive import LinearElastic
from granucol.fem import Face, Problem, System, WallContact, solve, structured_mesh
from granucol.fem.assembly import Assembler
from granucol.fem.problems import long_column, uniaxial_strain

QUICK = "--quick" in sys.argv
NR, NZ = (20, 140) if QUICK else (50, 350)
REPEAT = 3 if QUICK else 7  # medians of this many timed runs, after one warm-up
CLI_REPEAT = 1 if QUICK else 3
R, L, P0 = 37.5, 350.0, 0.1
MAT = LinearElastic(15.0, 0.32)
#: the SuperLU call of granucol.fem.linear.solve, used for both codes in [2]
SUPERLU = {"permc_spec": "MMD_AT_PLUS_A", "diag_pivot_thresh": 0.01}


# ---------------------------------------------------------------- timing
def _fmt(samples: list[float]) -> str:
    """median [min-max] of the samples, in s."""
    return f"{statistics.median(samples):.3f} [{min(samples):.3f}-{max(samples):.3f}]"


def paired(fns: dict[str, Callable[[], Any]], repeat: int = REPEAT) -> dict[str, list[float]]:
    """Time each function ``repeat`` times, in turns, after one warm-up call of each.

    Taking the turns round-robin exposes all of them to the same machine load.
    """
    for fn in fns.values():
        fn()
    samples: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - t0)
    return samples


def superlu_solve(K: sp.spmatrix, f: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """u with u[fixed] = 0 and K u = f on the other dofs: condensation, then SuperLU."""
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    A = sp.csr_matrix(K)[free][:, free].tocsc()
    u = np.zeros(K.shape[0])
    u[free] = spla.splu(A, **SUPERLU).solve(f[free])
    return u


# ---------------------------------------------------------------- [1]
def _lu_count(counters: Any) -> tuple[int | None, str]:
    """LU factorizations from the solver counters, and where the number comes from."""
    if counters is None:
        return None, "no counters"
    fields = counters.to_dict() if hasattr(counters, "to_dict") else vars(counters)
    for name, value in fields.items():  # a counter of its own, once SolverCounters has one
        if "factor" in name or name.startswith("lu") or name.endswith("_lu"):
            return int(value), name
    # one Newton matrix factorized per Newton iteration (SolverCounters' docstring)
    return int(counters.newton_iterations), "= newton_iterations"


def bench_friction() -> None:
    overrides = {"mesh.nr": NR, "mesh.nz": NZ} if QUICK else None
    setup = long_column(load_case(overrides=overrides))
    mesh = setup.problem.mesh
    mu = setup.problem.wall.mu
    print(f"[1] frictional long column (granucol fem long-column --no-compare): "
          f"{mesh.nr} x {mesh.nz} Q4, {mesh.n_dofs} dofs, mu = {mu:g}")  # fmt: skip

    exe = shutil.which("granucol") or os.path.join(os.path.dirname(sys.executable), "granucol")
    cmd = [exe, "fem", "long-column", "--no-compare"]
    if QUICK:
        cmd += ["--set", f"mesh.nr={NR}", "--set", f"mesh.nz={NZ}"]
    if os.path.exists(exe):
        walls = []
        for _ in range(CLI_REPEAT):
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            if proc.returncode != 0:
                print(f"    command failed (exit {proc.returncode}): {proc.stderr.strip()[-200:]}")
                break
        print(f"    whole command (subprocess, median of {len(walls)}): {_fmt(walls)} s")
    else:
        print("    granucol executable not found: whole-command timing skipped")

    t_sys, t_solve, last = [], [], None
    for i in range(CLI_REPEAT + 1):  # a fresh System each time, as the command builds one
        t0 = time.perf_counter()
        system = System(setup.problem)
        t1 = time.perf_counter()
        res = solve(setup.problem, setup.path, system=system)
        t2 = time.perf_counter()
        if i > 0:  # the first run is a warm-up
            t_sys.append(t1 - t0)
            t_solve.append(t2 - t1)
        last = (system, res)
    assert last is not None
    system, res = last
    counters = getattr(system, "counters", None)
    lu, lu_src = _lu_count(counters)
    its = [s.iterations for s in res.steps]
    print(f"    in-process (median of {len(t_solve)}): System {_fmt(t_sys)} s, "
          f"solve {_fmt(t_solve)} s; converged {res.converged}, steps {len(its)}, "
          f"Newton iterations {its}, LU factorizations {lu} ({lu_src})")  # fmt: skip
    if counters is not None:
        shown = counters.to_dict() if hasattr(counters, "to_dict") else counters
        print(f"    system.counters: {shown}")
    print(f"    force balance error {res.last.force_balance_error:.1e}")


# ---------------------------------------------------------------- [2]
def _skfem_parts(nodes: np.ndarray, elements: np.ndarray, D: np.ndarray):
    """scikit-fem's setup, stiffness form and load, idiomatic (BilinearForm + asm)."""
    import skfem

    element = skfem.ElementVector(skfem.ElementQuad1())

    # skfem stores (2, nn) and (4, ne), C-contiguous: transposed once here, outside the timing
    p, t = np.ascontiguousarray(nodes.T), np.ascontiguousarray(elements.T)

    def setup():
        m = skfem.MeshQuad(p, t)  # the same arrays (not reordered: checked below)
        return m, skfem.Basis(m, element, intorder=2)  # 2 x 2 Gauss on Q4

    nonzero = [(i, j) for i in range(4) for j in range(4) if D[i, j] != 0.0]

    def strain(u, r):  # (rr, zz, tt, rz) with grad[i][j] = d u_i / d x_j, x = (r, z)
        return (u.grad[0][0], u.grad[1][1], u.value[0] / r, u.grad[0][1] + u.grad[1][0])

    @skfem.BilinearForm
    def stiffness(u, v, w):
        r = w.x[0]
        eu, ev = strain(u, r), strain(v, r)
        return 2 * np.pi * r * sum(ev[i] * D[i, j] * eu[j] for i, j in nonzero)

    @skfem.LinearForm
    def top_pressure(v, w):  # the surcharge pushes the top face z = 0 in +z
        return 2 * np.pi * w.x[0] * P0 * v.value[1]

    def load(m):
        top = m.facets_satisfying(lambda x: np.isclose(x[1], 0.0))
        return skfem.asm(top_pressure, skfem.FacetBasis(m, element, facets=top, intorder=2))

    return setup, stiffness, load


def bench_skfem() -> None:
    mesh = structured_mesh(R, L, NR, NZ)  # built once; both codes get its arrays
    nodes, elements = mesh.nodes, mesh.elements
    wr = 2 * mesh.wall_nodes
    problem = Problem(mesh, MAT, wall=None, top=Face.traction(P0), bottom=Face.support(),
                      prescribed=(wr, np.zeros(wr.size)))  # fmt: skip
    system = System(problem)
    fixed = np.sort(system.dir_dofs)  # axis u_r, wall u_r, bottom u_z: all zero
    f_gc = system.f_ext(1.0)
    D = np.asarray(MAT.elastic_tangent(), dtype=float)
    asm_gc = Assembler(mesh)
    tangent = np.broadcast_to(D, (asm_gc.n_qp, 4, 4)).copy()
    print(f"[2] frictionless bilateral wall (u_r = 0 at r = R), {NR} x {NZ} Q4, "
          f"{mesh.n_dofs} dofs, {fixed.size} fixed; medians of {REPEAT} [min-max], s")
    if importlib.util.find_spec("skfem") is None:
        samples = paired({"setup": lambda: Assembler(mesh),
                          "assembly": lambda: asm_gc.stiffness(tangent)})  # fmt: skip
        print(f"    granucol: setup {_fmt(samples['setup'])}, assembly {_fmt(samples['assembly'])}")
        print("    scikit-fem not installed (pip install scikit-fem): comparison skipped")
        return
    import skfem

    sk_setup, sk_form, sk_load = _skfem_parts(nodes, elements, D)
    m, basis = sk_setup()

    # -- the same discretization? (printed, not asserted)
    same_mesh = np.array_equal(m.p, nodes.T) and np.array_equal(m.t, elements.T)
    interleaved = np.column_stack([2 * np.arange(mesh.n_nodes), 2 * np.arange(mesh.n_nodes) + 1])
    # perm[k] = skfem's dof for granucol's dof k
    perm = np.empty(mesh.n_dofs, dtype=np.int64)
    perm[interleaved.ravel()] = basis.nodal_dofs.T.ravel()
    same_order = bool(np.array_equal(perm, np.arange(mesh.n_dofs)))
    pts_gc, w_gc = mesh.rule.quadrature()
    pts_sk = np.sort(2.0 * basis.X - 1.0, axis=1)  # skfem's reference square is [0, 1]^2
    same_quad = (pts_gc.shape[0] == basis.X.shape[1]
                 and np.allclose(pts_sk, np.sort(pts_gc.T, axis=1), atol=1e-14)
                 and np.allclose(4.0 * basis.W, w_gc))  # fmt: skip
    print(f"    same node/element arrays: {same_mesh}; dof numbering: granucol node-interleaved, "
          f"scikit-fem {'the same' if same_order else 'DIFFERENT (granucol re-timed in it)'}; "
          f"quadrature: {pts_gc.shape[0]} points each, same 2 x 2 Gauss rule: {same_quad}")

    K_gc = asm_gc.stiffness(tangent)
    K_sk = skfem.asm(sk_form, basis).tocsr()
    f_sk = sk_load(m)
    K_sk_gc = K_sk[perm][:, perm]  # in granucol's numbering (identity when the same)
    dK = abs(K_sk_gc - K_gc).max() / abs(K_gc).max()
    df = np.abs(f_sk[perm] - f_gc).max() / np.abs(f_gc).max()
    print(f"    K: nnz granucol {K_gc.nnz}, scikit-fem {K_sk.nnz}; max |K_sk - K| / max |K| = "
          f"{dK:.1e}; load vectors: max |f_sk - f| / max |f| = {df:.1e}")
    fixed_sk = perm[fixed]

    stages: dict[str, Callable[[], Any]] = {
        "gc setup": lambda: Assembler(mesh),
        "sk setup": sk_setup,
        "gc assembly": lambda: asm_gc.stiffness(tangent),
        "sk assembly": lambda: skfem.asm(sk_form, basis),
        "gc solve": lambda: superlu_solve(K_gc, f_gc, fixed),
        "sk solve": lambda: superlu_solve(K_sk, f_sk, fixed_sk),
    }
    if not same_order:
        K_gc_sk = K_gc[np.argsort(perm)][:, np.argsort(perm)]  # granucol's K in skfem's order
        f_gc_sk = f_gc[np.argsort(perm)]
        stages["gc solve (skfem order)"] = lambda: superlu_solve(K_gc_sk, f_gc_sk, fixed_sk)
    # each code's own path to the same solution (different solver calls: listed apart)
    stages["gc own: solve(problem)"] = lambda: solve(problem)  # System + 1 Newton iteration
    stages["sk own: condense + solve"] = lambda: skfem.solve(
        *skfem.condense(K_sk, f_sk, D=fixed_sk))  # fmt: skip
    t = paired(stages)

    u_gc = superlu_solve(K_gc, f_gc, fixed)
    u_sk = superlu_solve(K_sk, f_sk, fixed_sk)[perm]
    u_own = solve(problem).last.state.u
    scale = np.abs(u_gc).max()
    med = {k: statistics.median(v) for k, v in t.items()}
    print(f"    {'stage':<10} {'granucol':>22} {'scikit-fem':>22} {'skfem/granucol':>15}")
    for stage in ("setup", "assembly", "solve"):
        g, s = t[f"gc {stage}"], t[f"sk {stage}"]
        ratio = med[f"sk {stage}"] / med[f"gc {stage}"]
        print(f"    {stage:<10} {_fmt(g):>22} {_fmt(s):>22} {ratio:>15.2f}")
    g = [sum(x) for x in zip(t["gc setup"], t["gc assembly"], t["gc solve"], strict=True)]
    s = [sum(x) for x in zip(t["sk setup"], t["sk assembly"], t["sk solve"], strict=True)]
    print(f"    {'sum':<10} {_fmt(g):>22} {_fmt(s):>22} "
          f"{statistics.median(s) / statistics.median(g):>15.2f}")  # fmt: skip
    if not same_order:
        print(f"    granucol's K in scikit-fem's dof order: {_fmt(t['gc solve (skfem order)'])}")
    print(f"    (solve: condense + SuperLU {SUPERLU['permc_spec']}, one routine for both matrices)")
    print(f"    own paths: granucol solve(problem) (System, Newton matrix, its auto solver: "
          f"the band LU) {_fmt(t['gc own: solve(problem)'])}; scikit-fem condense + skfem.solve "
          f"(scipy spsolve) {_fmt(t['sk own: condense + solve'])}")  # fmt: skip
    fixed_set = np.zeros(mesh.n_dofs, dtype=bool)
    fixed_set[fixed] = True
    free = ~fixed_set
    u_colamd = np.zeros(mesh.n_dofs)  # round-off reference: the same K, another ordering
    A = K_gc[free][:, free].tocsc()
    u_colamd[free] = spla.splu(A, permc_spec="COLAMD").solve(f_gc[free])
    print(f"    max |u_sk - u| / max |u| = {np.abs(u_sk - u_gc).max() / scale:.1e}; round-off "
          f"references: granucol's own solve {np.abs(u_own - u_gc).max() / scale:.1e}, "
          f"granucol's K with COLAMD {np.abs(u_colamd - u_gc).max() / scale:.1e}")


# ---------------------------------------------------------------- [3]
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
    n_rep = max(1, REPEAT // 2)
    print(f"[3] sparse direct solvers, {A.shape[0]} unknowns, nnz {A.nnz}; medians of {n_rep}, s")
    for spec, thresh in (("COLAMD", 1.0), ("MMD_AT_PLUS_A", 0.01)):
        lu = spla.splu(A, permc_spec=spec, diag_pivot_thresh=thresh)
        t = paired({"f": lambda spec=spec, thresh=thresh: spla.splu(
            A, permc_spec=spec, diag_pivot_thresh=thresh)}, repeat=n_rep)["f"]  # fmt: skip
        x = lu.solve(b)
        print(f"    SuperLU {spec:<14} factor {_fmt(t)}, fill {lu.nnz / A.nnz:.1f}x, "
              f"residual {np.linalg.norm(A @ x - b):.1e}")  # fmt: skip
    if importlib.util.find_spec("pypardiso"):
        import pypardiso

        t = paired({"p": lambda: pypardiso.spsolve(A.tocsr(), b)}, repeat=n_rep)["p"]
        print(f"    PARDISO (pypardiso)    analyse + factor + solve {_fmt(t)}")
    else:
        print("    PARDISO: pypardiso not installed")
    if importlib.util.find_spec("scikits") and importlib.util.find_spec("scikits.umfpack"):
        t = paired({"u": lambda: spla.spsolve(A, b, use_umfpack=True)}, repeat=n_rep)["u"]
        print(f"    UMFPACK                {_fmt(t)}")
    else:
        print("    UMFPACK: scikit-umfpack not installed")


BAND_MESHES = ((8, 16), (20, 25), (75, 25), (25, 200), (150, 50), (50, 350), (50, 50), (80, 80),
               (100, 100), (150, 150))


def _newton_matrix(asm: Any, rng: np.random.Generator) -> sp.csr_matrix:
    """An unsymmetric Newton-like matrix on the mesh's pattern, axis and one u_z held."""
    D = np.eye(4) * 100.0 + rng.normal(scale=5.0, size=(asm.n_qp, 4, 4))
    K = asm.stiffness(D)
    free = np.ones(K.shape[0], dtype=bool)
    free[2 * np.flatnonzero(asm.mesh.nodes[:, 0] == 0.0)] = False
    free[2 * int(np.argmax(asm.mesh.nodes[:, 1])) + 1] = False
    rows = np.repeat(np.arange(K.shape[0]), np.diff(K.indptr))
    data = K.data * (free[rows] & free[K.indices])
    data[(rows == K.indices) & ~free[rows]] = 1.0
    return sp.csr_matrix((data, K.indices, K.indptr), shape=K.shape)


def bench_band_sweep() -> None:
    """LAPACK's banded LU in the narrow dof order against SuperLU, as the Newton step calls
    them (linear.solve), over structured Q4 meshes; what "auto" picks for each."""
    from granucol.fem import linear

    rng = np.random.default_rng(0)
    print("[3b] band LU (dgbsv) against SuperLU, factor + solve, min of repeats, ms")
    meshes = BAND_MESHES[:5] if QUICK else BAND_MESHES
    for nr, nz in meshes:
        asm = Assembler(structured_mesh(R, L, nr, nz))
        layout = asm.band_layout()
        A = _newton_matrix(asm, rng)
        b = rng.standard_normal(A.shape[0])
        n_rep = 5 if A.shape[0] < 20000 else 2
        t = paired({"band": lambda A=A, b=b, layout=layout: linear.solve(A, b, "band",
                                                                         band=layout),
                    "superlu": lambda A=A, b=b: linear.solve(A, b, "superlu")},
                   repeat=n_rep)  # fmt: skip
        x = linear.solve(A, b, "band", band=layout)
        work = layout.n * layout.kl * (layout.kl + layout.ku)
        print(f"    {nr:>3} x {nz:<3} n {layout.n:>6} kl {layout.kl:>3} "
              f"(sqrt n {np.sqrt(layout.n):5.0f}) work {work:9.2e}: "
              f"band {1e3 * min(t['band']):7.2f}, SuperLU {1e3 * min(t['superlu']):7.2f}, ratio "
              f"{min(t['band']) / min(t['superlu']):.2f}; auto: {linear.resolve('auto', layout)};"
              f" residual {np.linalg.norm(A @ x - b) / np.linalg.norm(b):.0e}")  # fmt: skip


# ---------------------------------------------------------------- [4]
def bench_uniaxial_cap() -> None:
    case = load_case("alumina-pmma")
    setup = uniaxial_strain(case, model="cap")
    out: list[Any] = []
    t = paired({"cap": lambda: out.append(solve(setup.problem, setup.path))}, repeat=CLI_REPEAT)
    res = out[-1]  # the warm-up compiles the numba kernel where it is not cached yet
    its = [s.iterations for s in res.steps]
    print(f"[4] uniaxial strain, cap, {setup.problem.mesh.nr} x {setup.problem.mesh.nz} Q4, "
          f"{len(res.steps)} increments: {_fmt(t['cap'])} s (median of {len(t['cap'])}), "
          f"Newton iterations {its} "
          f"(total {sum(its)}), loading-end sigma_z = "
          f"{res.last.reactions['top'] / (np.pi * R**2):.4f} MPa")  # fmt: skip


if __name__ == "__main__":
    t_start = time.perf_counter()
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"granucol.fem benchmark{' (--quick)' if QUICK else ''}; {os.cpu_count()} CPUs, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, "
          f"load average {' '.join(f'{x:.2f}' for x in load) if load else 'n/a'}")  # fmt: skip
    bench_friction()
    bench_skfem()
    bench_linear_solvers()
    bench_band_sweep()
    bench_uniaxial_cap()
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"total {time.perf_counter() - t_start:.0f} s; load average at the end "
          f"{' '.join(f'{x:.2f}' for x in load) if load else 'n/a'}")
