"""Material updates per second per core over 10^5 points: compiled (numba) and plain Python.

Run: ``python benchmarks/bench_constitutive.py [n_points]``. Prints timings; asserts nothing.
Each point starts from a random admissible state (random cap position X in [0, 0.6] MPa,
stress inside the cone and the cap) and gets a random strain increment, so all regimes
(elastic, cone, cap, corner, apex) occur in one call. Drucker-Prager and the cap run their
update loops compiled (numba, the default) and as plain Python (``GRANUCOL_NUMBA=0``, the
same functions uncompiled, on a tenth of the points, once); the compiled loops are compiled
(or loaded from numba's cache) before timing, and that first call is printed separately.
Updates/s per core: points over the process CPU time of one call (best of ``repeat``; the
loops are single-threaded), with the wall-clock figure beside it (the machine may be shared).

Then the cap on inputs like those of the FE mobilization run (``granucol mobilize --method
fem``, 7500 Gauss points per call): 35 % of the points at the stress-free origin with X = 0
(every compression is cap loading there), the others with X in [0.006, 0.06] MPa on the cap
left by the last increment (60 %) or inside it, compressive increments with shear of
log-uniform size in [1e-7, 3e-2], in the run's mix of calls: 70 % "consistent", 20 % "none"
(line-search trials), 10 % "prediction" (zero increments); plain Python on the first 4 calls.
The regime mix is printed (the run: about 19 % elastic, 80 % cap, the rest cone, corner,
apex).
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
    # elastic and cap-thesis are numpy code of their own; the others' loops run as Python
    plain = "python" if model in ("drucker-prager", "cap") else "numpy"
    label = f"{model} ({'numba' if numba else plain})"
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


def fem_like(cap, rng, n):
    """Stresses, states and increments like those of the FE mobilization run (docstring)."""
    X = np.where(rng.random(n) < 0.35, 0.0, rng.uniform(0.006, 0.06, n))
    L = cap.cap.L(X)
    theta = rng.uniform(0.0, 0.5 * np.pi, n)
    inside = np.where(rng.random(n) < 0.6, 1.0, rng.uniform(0.2, 0.95, n))
    t = (X - L) * np.sin(theta) * inside / cap.R
    d = rng.normal(size=(n, 4))
    d[:, :3] -= d[:, :3].mean(axis=1, keepdims=True)
    _, td, _ = invariants(d)
    stress = d * (t / td)[:, None]
    stress[:, :3] -= (L + (X - L) * np.cos(theta) * inside)[:, None] / 3.0
    regime = np.where((inside == 1.0) & (X > 0), 2.0, 0.0)
    state = np.column_stack([-cap.cap.kappa(X), X, regime])
    de = rng.normal(size=(n, 4)) * 0.3
    de[:, :3] -= 1.0
    de *= 10.0 ** rng.uniform(-7.0, np.log10(3e-2), n)[:, None]
    return stress, state, de


def bench_fem_like(n_calls: int = 20, n: int = 7500, repeat: int = 5) -> None:
    """The cap, compiled and plain, on FE-mobilization-like calls (module docstring)."""
    cap = from_case(load_case("alumina-pmma"), "cap")
    rng = np.random.default_rng(1)
    kinds = rng.choice(["consistent", "none", "prediction"], size=n_calls, p=[0.7, 0.2, 0.1])
    calls = []
    for kind in kinds:
        stress, state, de = fem_like(cap, rng, n)
        calls.append((stress, state, np.zeros_like(de) if kind == "prediction" else de, kind))
    _path(True)
    for numba in (False, True) if kernel_module() is not None else (False,):
        _path(numba)
        cap.update(*calls[0][:3], tangent=calls[0][3])  # compile or load the cache
        cpu = np.inf
        timed = calls if numba else calls[:4]
        mix = "/".join(str((kinds[:len(timed)] == k).sum())
                       for k in ("consistent", "none", "prediction"))  # fmt: skip
        for _ in range(repeat if numba else 1):
            c0 = time.process_time()
            states = [cap.update(s, st, de, kind).state for s, st, de, kind in timed]
            cpu = min(cpu, time.process_time() - c0)
        regimes = np.concatenate([st[:, -1] for st in states]).astype(int)
        share = np.bincount(regimes, minlength=5) / regimes.size
        label = f"cap FE-like ({'numba' if numba else 'python'})"
        print(
            f"{label:>22}: {len(timed)} calls of {n} points ({mix} consistent/none/prediction) "
            f"in {cpu * 1e3:7.1f} ms CPU -> {n * len(timed) / cpu:10.3e} updates/s per core "
            f"(regimes elastic/cone/cap/corner/apex: {'/'.join(f'{x:.1%}' for x in share)})"
        )


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    bench("elastic", n)
    for model in ("drucker-prager", "cap"):
        bench(model, n // 10, repeat=1)
        _path(True)
        if kernel_module() is not None:
            bench(model, n, numba=True)
        else:
            print(f"{model:>22}: compiled loops not available (numba missing)")
    bench("cap-thesis", n // 10, repeat=1)
    bench_fem_like()
