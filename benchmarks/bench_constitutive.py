"""Material updates per second per core over 10^5 points: numpy reference and numba kernel.

Run: ``python benchmarks/bench_constitutive.py [n_points]``. Prints timings; asserts nothing.
Each point starts from a random admissible state (random cap position X in [0, 0.6] MPa,
stress inside the cone and the cap) and gets a random strain increment, so all regimes
(elastic, cone, cap, corner, apex) occur in one call. Drucker-Prager and the cap run on the
numpy path (``GRANUCOL_NUMBA=0``) and on the compiled kernel; the kernel is compiled (or
loaded from numba's cache) before timing, and that first call is printed separately.
Updates/s per core: points over the process CPU time of one call (best of ``repeat``; the
kernel is single-threaded), with the wall-clock figure beside it (the machine may be shared).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from granucol.cases import load_case
from granucol.constitutive import from_case
from granucol.constitutive.base import invariants
from granucol.constitutive.plasticity import kernel_module


def admissible(cap, rng, n):
    X = rng.uniform(0.0, 0.6, n)
    L = cap.cap.L(X)
    xi = rng.uniform(0.0, 1.0, n) * X
    t_max = np.where(
        xi <= L,
        cap.k + cap.alpha * xi,
        np.sqrt(np.maximum((X - L) ** 2 - (xi - L) ** 2, 0.0)) / cap.R,
    )
    t = rng.uniform(0.0, 1.0, n) * t_max
    d = rng.normal(size=(n, 4))
    d[:, :3] -= d[:, :3].mean(axis=1, keepdims=True)
    _, td, _ = invariants(d)
    s = d * (t / td)[:, None]
    s[:, :3] -= xi[:, None] / 3.0
    return s, np.column_stack([np.zeros(n), X, np.zeros(n)])


def _path(numba: bool) -> None:
    os.environ["GRANUCOL_NUMBA"] = "1" if numba else "0"


def bench(model: str, n: int, repeat: int = 5, numba: bool = False) -> None:
    case = load_case("alumina-pmma")
    mat = from_case(case, model)
    rng = np.random.default_rng(0)
    stress, cap_state = admissible(from_case(case, "cap"), rng, n)
    state = mat.initial_state(n)
    if "X" in mat.state_names:
        state[:, mat.state_index("X")] = cap_state[:, 1]
    de = rng.normal(size=(n, 4)) * rng.choice([1e-5, 1e-3, 1e-2], size=(n, 1))
    _path(numba)
    label = f"{model} ({'numba' if numba else 'numpy'})"
    if numba:
        t0 = time.perf_counter()
        mat.update(stress[:1], state[:1], de[:1])
        print(f"{label:>22}: first call (compile or cache load) {time.perf_counter() - t0:.2f} s")
    cpu = wall = np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        _, st, _, _ = mat.update(stress, state, de)
        cpu = min(cpu, time.process_time() - c0)
        wall = min(wall, time.perf_counter() - t0)
    counts = np.bincount(st[:, -1].astype(int), minlength=5)
    print(
        f"{label:>22}: {n} points in {cpu * 1e3:7.1f} ms CPU -> {n / cpu:10.3e} updates/s "
        f"per core (wall {n / wall:10.3e}/s; regimes elastic/cone/cap/corner/apex: "
        f"{'/'.join(str(c) for c in counts)})"
    )


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    bench("elastic", n)
    for model in ("drucker-prager", "cap"):
        bench(model, n)
        _path(True)
        if kernel_module() is not None:
            bench(model, n, numba=True)
        else:
            print(f"{model:>22}: numba kernel not available (numba missing)")
    bench("cap-thesis", n // 10, repeat=1)
