"""Cap updates per second over 10^5 points (numpy-vectorized implicit return).

Run: ``python benchmarks/bench_constitutive.py [n_points]``. Prints timings; asserts nothing.
Each point starts from a random admissible state (random cap position X in [0, 0.6] MPa,
stress inside the cone and the cap) and gets a random strain increment, so all regimes
(elastic, cone, cap, corner, apex) occur in one call.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from granucol.cases import load_case
from granucol.constitutive import from_case
from granucol.constitutive.base import invariants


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


def bench(model: str, n: int, repeat: int = 3) -> None:
    case = load_case("alumina-pmma")
    mat = from_case(case, model)
    rng = np.random.default_rng(0)
    stress, cap_state = admissible(from_case(case, "cap"), rng, n)
    state = mat.initial_state(n)
    if "X" in mat.state_names:
        state[:, mat.state_index("X")] = cap_state[:, 1]
    de = rng.normal(size=(n, 4)) * rng.choice([1e-5, 1e-3, 1e-2], size=(n, 1))
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        _, st, _ = mat.update(stress, state, de)
        best = min(best, time.perf_counter() - t0)
    counts = np.bincount(st[:, -1].astype(int), minlength=5)
    print(
        f"{model:>12}: {n} points in {best * 1e3:8.1f} ms -> {n / best:12.3e} updates/s "
        f"(regimes elastic/cone/cap/corner/apex: {'/'.join(str(c) for c in counts)})"
    )


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    for model in ("elastic", "drucker-prager", "cap"):
        bench(model, n)
    bench("cap-thesis", n // 10, repeat=1)
