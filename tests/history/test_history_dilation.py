"""A dilating wall after a load history (the wall's sliding counted from the fill on)."""

from __future__ import annotations

import pytest

from granucol.cases import load_case
from granucol.mobilization.fem import fem_mobilization

BASE = {"mesh.nr": 8, "mesh.nz": 16, "history.preload": 0.1, "history.release": 1.0,
        "wall.dilation_angle": 15.0}


def _run(**over):
    return fem_mobilization(load_case("alumina-pmma", {**BASE, **over})).to_dict()


def test_preloaded_column_with_a_dilating_wall_balances_and_rises_with_delta_r():
    runs = [_run(**{"wall.dilation_limit": dr}) for dr in (0.0, 0.02, 0.05)]
    forces = [r["sigma_load"] for r in runs]
    assert forces[0] < forces[1] < forces[2]
    for r in runs:
        assert r["held"] and abs(r["force_balance_error"]) < 1e-6
    # the elastic column forgets its preload: with a dilating wall it needs what the
    # support model with that wall needs
    elastic = _run(**{"material.model": "elastic", "wall.dilation_limit": 0.02})
    fresh = fem_mobilization(load_case("alumina-pmma", {
        "mesh.nr": 8, "mesh.nz": 16, "material.model": "elastic",
        "wall.dilation_angle": 15.0, "wall.dilation_limit": 0.02})).to_dict()
    assert elastic["sigma_load"] == pytest.approx(fresh["sigma_load"], rel=1e-2)
    # the cap column's wall dilated during the preload, on the cap: the closure is mostly
    # taken up by compaction, its rise a fraction of the elastic one
    assert forces[1] - forces[0] < 0.2 * (elastic["sigma_load"] - forces[0])
