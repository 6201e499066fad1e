"""The result convention: typed results whose to_dict() is the CLI's JSON, read by key."""

import json
import math

import pytest

from granucol.cases import load_case
from granucol.mobilization import janssen_mobilization
from granucol.mobilization.janssen import JanssenMobilization
from granucol.results import Result

SUPPORTED = ["method", "sigma_load", "force", "support", "length", "direction", "K", "mu",
             "radius", "unit_weight", "units"]


def test_janssen_result_reads_like_its_dict():
    case = load_case()
    r = janssen_mobilization(case)
    assert isinstance(r, JanssenMobilization) and isinstance(r, Result)
    d = r.to_dict()
    assert list(d) == SUPPORTED and list(r) == SUPPORTED and "held" not in r
    assert json.loads(json.dumps(d)) == d  # JSON-ready
    assert r["sigma_load"] == r.sigma_load == r.get("sigma_load")
    assert r.get("bounds") is None
    with pytest.raises(KeyError):
        r["bounds"]
    # eq 6.7 weightless, pushed down: s exp(2 mu K L / R), K = nu / (1 - nu)
    K = case.material.nu / (1 - case.material.nu)
    expected = case.loading.support * math.exp(
        2 * case.wall.mu * K * case.column.length / case.column.radius)
    assert r.K == pytest.approx(K) and r.sigma_load == pytest.approx(expected, rel=1e-12)
    assert r.force == pytest.approx(r.sigma_load * math.pi * case.column.radius**2, rel=1e-12)


def test_janssen_bounds_bracket_the_case():
    case = load_case()
    r = janssen_mobilization(case, mu_range=(0.3, 0.4))
    assert list(r.to_dict()) == [*SUPPORTED, "bounds"]
    b = r["bounds"]
    # sigma_load grows with mu (the friction opposes the push): the ends of the range
    assert b["sigma_load_min"] < r.sigma_load < b["sigma_load_max"]
    low = janssen_mobilization(case.with_overrides({"wall.mu": 0.3}))
    assert b["sigma_load_min"] == pytest.approx(low.sigma_load, rel=1e-12)


def test_janssen_free_bottom_is_not_held():
    case = load_case(overrides={"history.bottom": "free", "history.preload": 0.05})
    r = janssen_mobilization(case)
    d = r.to_dict()
    assert list(d) == [*SUPPORTED[:-1], "held", "slides_at_zero_force", "bottom", "reason",
                       "units"]
    assert r["held"] is False and r.sigma_load == 0.0 == r["force"] and r["support"] == 0.0
    assert "free bottom" in r["reason"]
