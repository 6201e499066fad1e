"""Samples of a study (overrides of one base case and a seed) and the sweep design."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.cases import dimension_of
from granucol.errors import InputError
from granucol.units import to_internal

MAX_SEED = 2**63 - 1
MAX_SAMPLES = 10_000_000


@dataclass(frozen=True)
class Sample:
    """One evaluation: overrides of the base case in internal units and a seed."""

    index: int
    overrides: dict[str, Any]
    seed: int

    def key(self, method: str, base: Mapping[str, Any]) -> str:
        """The store key: a hash of everything the result depends on, granucol's version too."""
        from granucol import __version__

        blob = json.dumps({"method": method, "base": base, "overrides": self.overrides,
                           "seed": self.seed, "granucol_version": __version__},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:24]


def check_seed(seed: int, field: str = "seed") -> int:
    if isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"must be an integer in [0, 2^63 - 1], got {seed}", field=field)
    return int(seed)


def check_samples(n: int, field: str = "n") -> int:
    if not 2 <= n <= MAX_SAMPLES:
        raise InputError(f"must lie in [2, {MAX_SAMPLES}], got {n}", field=field)
    return int(n)


def sample_seed(seed: int, index: int) -> int:
    """The seed of sample ``index``: an independent stream spawned from the study's seed."""
    return int(np.random.SeedSequence(check_seed(seed), spawn_key=(index,))
               .generate_state(1)[0]) & MAX_SEED


def parse_vary(items: Iterable[str]) -> dict[str, list[float | str]]:
    """``key=v1,v2,...`` (units allowed) -> {key: [values in internal units]}."""
    out: dict[str, list[float | str]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise InputError(f"expected key=v1,v2,..., got {item!r}", field="vary")
        dimension = dimension_of(key)
        parsed: list[float | str] = []
        for text in (v.strip() for v in values.split(",")):
            if not text:
                raise InputError(f"empty value in {item!r}", field=key)
            try:
                parsed.append(to_internal(text, dimension or "dimensionless"))
            except InputError as exc:
                if dimension is not None:
                    raise InputError(exc.message, field=key) from None
                parsed.append(text)  # a rule or a name, e.g. janssen.K=elastic,jaky
        if key in out:
            raise InputError("given twice", field=key)
        out[key] = parsed
    if not out:
        raise InputError("give at least one key=v1,v2,...", field="vary")
    return out


def sweep_samples(vary: Mapping[str, Sequence[Any]], seed: int = 0) -> list[Sample]:
    """The full grid (product) of the varied values."""
    keys = list(vary)
    grids = np.meshgrid(*[np.arange(len(vary[k])) for k in keys], indexing="ij")
    combos = np.stack([g.ravel() for g in grids], axis=1) if keys else np.zeros((1, 0), int)
    return [
        Sample(i, {k: vary[k][j] for k, j in zip(keys, row, strict=True)}, sample_seed(seed, i))
        for i, row in enumerate(combos)
    ]
