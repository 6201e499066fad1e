"""The held-column map: the stored map against a fresh computation, what it says, the CLI."""

import json
import math

import pytest

from granucol.studies import history_map as hm
from granucol.studies.history_pair import HISTORY_MAP_OUTPUTS, history_pair


@pytest.fixture(scope="module")
def stored():
    return hm.stored_map()


def _same(a, b, rel):
    if a is None or b is None or (isinstance(a, float) and math.isnan(a)):
        return (a is None or math.isnan(a)) and (b is None or math.isnan(b))
    return a == pytest.approx(b, rel=rel, abs=1e-12)


def test_stored_map_is_of_the_map_grid(stored):
    assert stored["grid"] == {k: list(v) for k, v in hm.MAP_GRID.items()}
    assert stored["settings"] == hm.MAP_SETTINGS
    assert len(stored["rows"]) == math.prod(len(v) for v in hm.MAP_GRID.values())
    assert all(set(HISTORY_MAP_OUTPUTS) <= set(r) for r in stored["rows"])


@pytest.mark.parametrize(
    "cell", [(0.15, 0.1, 1.0, 150.0), (0.2, 0.05, 1.0, 300.0), (0.32, 0.1, 0.5, 150.0)]
)
def test_stored_map_matches_a_fresh_computation(stored, cell):
    keys = list(hm.MAP_GRID)
    row = next(r for r in stored["rows"] if tuple(r[k] for k in keys) == cell)
    fresh = history_pair(hm.map_case(overrides=dict(zip(keys, cell, strict=True))))
    for name in HISTORY_MAP_OUTPUTS:
        assert _same(row[name], fresh[name], 1e-6), (name, row[name], fresh[name])


def test_stored_k0_nc_map_matches_a_fresh_computation(stored):
    """The cap shaped to k0_nc = 0.47 (nu an unloading ratio): one cell recomputed, and the
    map's agreement: held / not held everywhere, FE within 1 % of the slice model (nu <= 0.2)."""
    assert set(stored["k0_nc_maps"]) == {f"{k:g}" for k in hm.MAP_K0_NC} == {"0.47"}
    m = stored["k0_nc_maps"]["0.47"]
    keys, cell = list(hm.MAP_GRID), (0.2, 0.1, 0.5, 150.0)
    row = next(r for r in m["rows"] if tuple(r[k] for k in keys) == cell)
    over = {"material.k0_nc": 0.47, **dict(zip(keys, cell, strict=True))}
    fresh = history_pair(hm.map_case(overrides=over))
    for name in HISTORY_MAP_OUTPUTS:
        assert _same(row[name], fresh[name], 1e-6), (name, row[name], fresh[name])
    assert row["held_fem"] == row["held_slices"] == 1.0  # held after a half release
    assert row["K_L_oedometer"] == pytest.approx(0.47, rel=0.02)
    s = m["summary"]
    assert (
        s["held_agree"] == s["cells"] and 0.99 < s["ratio_nu_le"][0] <= s["ratio_nu_le"][1] < 1.01
    )


def test_the_map_holds_where_the_locked_in_ratio_is_positive(stored):
    """Both models agree on held / not held in every cell; held cells with nu <= 0.2 within
    10 %; nu = 0.32 never held; every held cell is released fully or long enough
    (release >= exp(-2 mu (K_L - K_e) L / R), the slice model's closed form)."""
    s = stored["summary"]
    assert s["failed"] == s["fem_failed"] == 0 and s["held_agree"] == s["cells"]
    low, high = s["ratio_nu_le"]
    assert 0.9 < low <= high < 1.1
    for r in stored["rows"]:
        if r["material.nu"] == 0.32:
            assert r["held_fem"] == r["held_slices"] == 0.0
        if r["held_slices"] == 1.0 and r["locked_in_ratio"] > 0:
            edge = math.exp(-2 * 0.36 * (r["K_L"] - r["K_e"]) * r["column.length"] / 37.5)
            assert r["history.release"] >= edge
        # the locked-in ratio is K_L - K_e where that is positive (no passive bound at 37 deg)
        assert r["locked_in_ratio"] == pytest.approx(max(r["K_L"] - r["K_e"], 0.0), abs=2e-3)


def test_cli_history_map_writes_and_resumes(cli, tmp_path):
    args = [
        "mobilize",
        "history-map",
        "--vary",
        "material.nu=0.15,0.32",
        "--vary",
        "history.preload=0.1MPa",
        "--vary",
        "history.release=1",
        "--out",
        str(tmp_path),
        "--scheduler",
        "inline",
        "--json",
    ]
    code, out, err = cli(*args)
    assert code == 0, err
    data = json.loads(out)
    assert [r["held_fem"] for r in data["rows"]] == [1.0, 0.0]
    assert [r["held_slices"] for r in data["rows"]] == [1.0, 0.0]
    assert data["settings"] == {"history.bottom": "free", "mesh.nr": 8, "mesh.nz": 16}
    for key in ("dataset", "csv", "json"):
        assert (tmp_path / data[key].rsplit("/", 1)[-1]).exists()
    assert json.loads((tmp_path / "history_map.json").read_text())["rows"] == data["rows"]
    code, out, err = cli(*args)  # every cell stored: nothing computed again
    assert code == 0, err
    again = json.loads(out)
    assert again["rows"] == data["rows"] and "every sample was stored" in again["executor_reason"]


@pytest.mark.parametrize(
    "args, field",
    [
        (["--vary", "material.nu=0.6"], "material.nu"),
        (["--set", "history.bottom=open"], "history.bottom"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_cli_history_map_bad_input_exits_2(cli, tmp_path, args, field):
    code, out, err = cli("mobilize", "history-map", "--out", str(tmp_path), *args)
    assert code == 2 and field in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.long
def test_full_grid():
    """320 cells (8.6 min inline on a shared, loaded 2-core machine): every cell answers, FE
    and slice model agree on held / not held everywhere, held cells with nu <= 0.2 within 10 %
    (measured 0.963-1.001)."""
    data = hm.generate(grid=hm.FULL_GRID, k0_nc=())
    s = data["summary"]
    assert s["failed"] == s["fem_failed"] == 0 and s["held_agree"] == s["cells"] == 320
    low, high = s["ratio_nu_le"]
    assert 0.9 < low <= high < 1.1
