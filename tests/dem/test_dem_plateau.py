"""F_mob where the push force has stopped rising, on synthetic force-travel curves (no
LAMMPS), and the onset of continuous sliding against its direct definition."""

import math

import numpy as np
import pytest

from granucol.dem.plateau import (
    PlateauSearch,
    mobilized,
    plateau_index,
    sliding_onset,
)

U = np.linspace(0.0, 10.0, 2001)  # mm of push, 0.005 mm per output


def test_a_peak_is_the_force_when_it_falls_after_it():
    force = np.where(U < 1.0, 10.0 * U, 10.0 - 2.0 * np.minimum(U - 1.0, 0.5))
    i = plateau_index(U, force, travel=3.0, rise=0.02)
    # decided within the tolerance below the peak (F >= 10 / 1.02 from u = 0.98 on)
    assert U[i] == pytest.approx(0.985, abs=0.006)
    j, stopped = mobilized(U, force, travel=3.0, rise=0.02)
    assert stopped and force[j] == pytest.approx(10.0, abs=0.05) and U[j] == U[200]
    # the record must extend a full travel past the peak
    short = U <= 3.9
    assert plateau_index(U[short], force[short], travel=3.0) is None


def test_an_exponential_approach_stops_where_the_closed_form_says():
    """F = F0 (1 - exp(-u/a)) rises monotonically: the window after u rises by
    F(u + X) / F(u) - 1, which falls to the tolerance at exp(-u*/a) = rise / (1 + rise -
    exp(-X/a))."""
    a, travel, rise = 0.8, 3.0, 0.02
    force = 5.0 * (1.0 - np.exp(-U / a))
    i = plateau_index(U, force, travel, rise)
    expected = -a * math.log(rise / (1.0 + rise - math.exp(-travel / a)))
    assert U[i] == pytest.approx(expected, abs=0.006)
    j, stopped = mobilized(U, force, travel, rise)
    # monotonic: F_mob is the force at the end of the travel, within the tolerance of
    # the force at the decision and of the limit 5
    assert stopped and U[j] == pytest.approx(U[i] + travel, abs=0.006)
    assert force[i] <= force[j] <= (1 + rise) * force[i]
    assert force[j] == pytest.approx(5.0, rel=rise)


def test_a_steady_rise_has_no_plateau_and_reports_the_largest_force():
    force = 10.0 + 2.0 * U  # 4-6 % per 3 mm of push: more than the 2 % tolerated
    assert plateau_index(U, force, travel=3.0, rise=0.02) is None
    j, stopped = mobilized(U, force, travel=3.0, rise=0.02)
    assert not stopped and j == len(U) - 1
    # a tolerance above the rise accepts it at once
    assert plateau_index(U, force, travel=3.0, rise=0.7) == 0


def test_stick_slip_after_a_jamming_rise_gives_the_top_of_the_band():
    """Rises to 10 by u = 1, keeps rising 20 % (jamming) to u = 3, then saw-tooth
    stick-slip between 9 and 12: F_mob is the top of the band, not the force at the onset."""
    rise_part = np.where(U < 1.0, 10.0 * U, 10.0 + np.clip(U - 1.0, 0.0, 2.0))
    saw = 9.0 + 3.0 * ((U - 3.0) % 0.5) / 0.5
    force = np.where(U < 3.0, rise_part, saw)
    j, stopped = mobilized(U, force, travel=3.0, rise=0.02)
    assert stopped
    assert force[j] == pytest.approx(12.0, abs=0.1)
    assert force[j] > 1.15 * 10.0  # the force at the onset (u = 1) is well below it


def test_the_search_on_a_growing_record_decides_each_output_once():
    rng = np.random.default_rng(3)
    force = np.minimum(U, 2.0) * 5 + rng.normal(0, 0.1, len(U))
    search = PlateauSearch(travel=1.5, rise=0.02)
    found = None
    for n in range(10, len(U) + 1, 7):
        found = search.check(U[:n], force[:n])
        whole = plateau_index(U[:n], force[:n], 1.5, 0.02)
        assert found == whole
        if found is not None:
            break
    assert found is not None


def _onset_by_definition(u, s, tol, keep_pace, min_run, force):
    for i in range(len(u) - 1):
        if u[-1] - u[i] < min_run:
            return None
        if force is not None and force[i] < 0.9 * np.median(force[i:]):
            continue
        if np.all(s[i + 1 :] - s[i] >= keep_pace * (u[i + 1 :] - u[i]) - tol):
            return i
    return None


@pytest.mark.parametrize("seed", range(6))
def test_the_onset_is_the_direct_definition(seed):
    rng = np.random.default_rng(seed)
    u = np.linspace(0, 2, 300)
    start = rng.uniform(0.3, 1.5)
    slip = np.where(u < start, 0.02 * rng.standard_normal(len(u)), u - start)
    slip += 0.01 * np.sin(25 * u) * (u > start)
    force = np.minimum(u, start) + 0.05 * rng.standard_normal(len(u))
    for f in (None, force):
        got = sliding_onset(u, slip, 0.03, min_run=0.2, force=f)
        assert got == _onset_by_definition(u, slip, 0.03, 0.8, 0.2, f)
