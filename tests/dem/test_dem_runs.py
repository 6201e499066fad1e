"""Bounded DEM runs: the size and fit checks before any work, the --out lock, the stored
stages and --resume, and --speed as a speed. Tiny columns (R = 12 mm, d = 6 mm, about 50
grains, seconds per run)."""

import json
import os
import resource
import subprocess
import sys
import time

import pytest
from dem_cases import small_case

from granucol.dem import limits
from granucol.io import LOCK_NAME

TINY = ["--set", "column.radius=12mm", "--set", "history.bottom=free",
        "--set", "loading.direction=up", "--set", "column.length=30mm"]
MAIN = "from granucol.cli import main; main()"


# ------------------------------------------------------------------ sizes, before any work


@pytest.mark.parametrize("command", [["dem", "fill"], ["dem", "janssen"],
                                     ["dem", "mobilize", "--set", "dem.max_particles=0"]])
def test_too_many_grains_exit_2_at_once_naming_the_limit(cli_refused, tmp_path, command):
    start = time.perf_counter()
    line = cli_refused(*command, "--set", "dem.diameter=0.3mm", "--out", str(tmp_path / "o"))
    assert time.perf_counter() - start < 5.0  # an estimate, no grain is made
    assert line.startswith("error: dem.grain_limit:")
    assert "31,076,733 grains" in line and "GiB" in line and "dem.grain_limit=" in line
    assert not (tmp_path / "o").exists()


def test_the_estimate_is_the_fills_own_count_and_the_volume_it_fills():
    from granucol.dem.bodies import hex_disc
    from granucol.dem.packing import PHI_GUESS, grains_for
    from granucol.dem.params import parameters

    case = small_case(column__length="30 mm")
    cost = limits.estimate(case)
    p = parameters(case, "fill")
    assert cost["grains"] == grains_for(p, 30.0)
    # grains x mean volume = 1.08 x phi x the column's volume (one grain of rounding)
    solid = cost["grains"] * p.mean_grain_volume
    assert solid == pytest.approx(1.08 * PHI_GUESS * p.area * 30.0, abs=p.mean_grain_volume)
    # the reference tube at d = 0.3 mm: (6 / 0.3)^3 = 8000 times the grains at d = 6 mm
    assert load_case_grains("0.3mm") / load_case_grains("6mm") == pytest.approx(8000, rel=0.01)
    # a push adds the plate's (d) and the disc's (d / 2) spheres: never fewer than there are,
    # the area over the lattice cell for a wide tube
    for radius, spacing in [(12.0, 6.0), (12.0, 3.0), (3.4, 3.0), (37.5, 0.3)]:
        actual = len(hex_disc(radius, spacing))
        assert actual <= limits._disc_spheres(radius, spacing)
    assert limits._disc_spheres(37.5, 0.3) == pytest.approx(len(hex_disc(37.5, 0.3)), rel=0.05)
    push = limits.estimate(case, "mobilize")
    assert push["particles"] - push["grains"] >= len(hex_disc(12, 6)) + len(hex_disc(12, 3))
    assert push["memory_bytes"] == limits.BASE_BYTES + limits.BYTES_PER_PARTICLE * push[
        "particles"]


def load_case_grains(diameter):
    from granucol.cases import load_case

    return limits.estimate(load_case("alumina-pmma", {"dem.diameter": diameter}))["grains"]


def test_the_limit_is_a_case_key_that_can_be_raised_or_switched_off():
    big = small_case(column__length="30 mm", dem__grain_limit=10)
    from granucol.errors import InputError

    with pytest.raises(InputError) as info:
        limits.check_run(big)
    assert info.value.field == "dem.grain_limit"
    assert limits.check_run(big.with_overrides({"dem.grain_limit": 0}))["grains"] > 10


def test_beyond_the_available_memory_exits_2_whatever_the_limit(cli_refused, monkeypatch):
    monkeypatch.setattr(limits, "_available_bytes", lambda: 50 * 2**20)
    line = cli_refused("dem", "fill", *TINY, "--set", "dem.grain_limit=0")
    assert "dem.grain_limit" in line and "this machine has available" in line


def test_the_memory_estimate_bounds_what_lammps_takes():
    """A column of about 20,000 grains set up in LAMMPS in a fresh process: the resident
    memory it adds (with the overlap check's arrays) stays below the estimate, and above a
    quarter of it (measured 24 MiB against 36 MiB)."""
    script = """
import sys
import numpy as np
import scipy.spatial  # imported by the overlap check: not a cost per grain
from granucol import dem
from granucol.cases import load_case
from granucol.dem.column import Column
from granucol.dem.limits import estimate, BASE_BYTES
from granucol.dem.packing import grains_for, initial_positions
from granucol.dem.params import parameters
case = load_case("alumina-pmma", {"column.radius": "37.5 mm", "column.length": "40 mm",
                                  "dem.diameter": "2.3 mm"})
import os
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
dem.load_lammps()
before = rss()
p = parameters(case, "fill")
x, d = initial_positions(p, grains_for(p, 40.0), np.random.default_rng(1))
with Column(p, x, d, 1000.0) as column:
    column.run_block()
    column.max_overlap()
    after = rss()
print(estimate(case)["grains"], after - before, estimate(case)["memory_bytes"] - BASE_BYTES)
"""
    from granucol import dem

    if not dem.available() or not os.path.exists("/proc/self/statm"):
        pytest.skip("LAMMPS is not installed, or no /proc")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    grains, used, estimated = (int(v) for v in out)
    assert 15_000 < grains < 25_000
    assert estimated / 4 < used < estimated


@pytest.mark.parametrize("command", [["dem", "fill"], ["dem", "janssen"], ["dem", "mobilize"]])
def test_a_grain_wider_than_the_tube_exits_2(cli_refused, command):
    line = cli_refused(*command, "--set", "column.radius=3.2mm")  # d (1 + 0.1) = 6.6 > 6.4
    assert line.startswith("error: dem.diameter:") and "6.6 mm" in line and "6.4 mm" in line


def test_the_largest_grain_must_be_narrower_than_the_tube():
    from granucol.errors import InputError

    limits.check_width(small_case(column__radius="3.31 mm"))  # 6.6 < 6.62: fits
    with pytest.raises(InputError, match="do not fit"):
        limits.check_width(small_case(column__radius="3.3 mm"))  # 6.6 = 2 R
    limits.check_width(small_case(column__radius="3.01 mm", dem__spread=0.0))


# ------------------------------------------------------------------ --speed


def test_speed_with_a_length_unit_alone_exits_2(cli_refused):
    line = cli_refused("dem", "mobilize", *TINY, "--speed", "4 mm")
    assert "--speed" in line and "expected a speed" in line and "a length" in line
    line = cli_refused("dem", "mobilize", *TINY, "--speed", "0 mm/s")
    assert "--speed" in line and "> 0" in line


@pytest.mark.usefixtures("lammps_available")
def test_speed_is_read_as_a_speed(cli_json):
    payload = cli_json("dem", "mobilize", *TINY, "--speed", "0.4 cm/s")
    assert payload["speed"] == pytest.approx(4.0)  # mm/s
    # the push at 4 mm/s for the run's duration: the displacement is speed x time
    u = payload["curve"]["displacement"]
    assert u[-1] > u[0] >= 0
    assert payload["resumed"] == [] and payload["sliding"]
    # the case's own column ran: R and L echoed, nothing reduced
    assert (payload["radius"], payload["length"], payload["reduced"]) == (12.0, 30.0, False)


@pytest.mark.usefixtures("lammps_available")
def test_mobilize_runs_the_case_column_by_default_a_reduced_one_when_asked(cli, monkeypatch):
    """The reference case (R = 37.5 mm, L = 150 mm) is pushed as it is; --reduce, or
    dem.max_particles set, runs the smaller column of the same L/R."""
    from granucol import dem

    seen = []

    def stop(case, **kwargs):
        seen.append((case.column.radius, case.column.length, case.dem.diameter))
        raise RuntimeError("stopped before the fill")

    monkeypatch.setattr(dem, "mobilize_case", stop)
    for extra in ([], ["--reduce"], ["--set", "dem.max_particles=400"]):
        code, _, err = cli("dem", "mobilize", *extra)
        assert code == 1 and "stopped before the fill" in err
    assert seen[0] == (37.5, 150.0, 6.0)
    assert seen[1][0] < 37.5 and seen[1][1] / seen[1][0] == pytest.approx(4.0, rel=0.01)
    assert seen[2][0] < seen[1][0] and seen[2][2] == 6.0


# ------------------------------------------------------------------ the --out lock


@pytest.mark.usefixtures("lammps_available")
@pytest.mark.parametrize("command", [["dem", "fill"], ["dem", "janssen"], ["dem", "mobilize"]])
def test_a_second_run_on_a_held_out_exits_2(cli_refused, tmp_path, command):
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": holder.pid,
                                                      "host": os.uname().nodename}))
        line = cli_refused(*command, *TINY, "--out", str(tmp_path))
        assert f"pid {holder.pid}" in line and "--out" in line
        assert sorted(p.name for p in tmp_path.iterdir()) == [LOCK_NAME]  # nothing mixed in
    finally:
        holder.kill()
        holder.wait()


# ------------------------------------------------------------------ stored stages, --resume


def _without_times(payload):
    return {k: v for k, v in payload.items() if k not in ("seconds", "resumed")}


@pytest.mark.usefixtures("lammps_available")
def test_janssen_killed_after_the_fill_resumes_to_the_same_result(cli_refused, cli_json, tmp_path):
    """kill -9 once the packing is stored; --resume reads it (no second fill) and gives
    the uninterrupted run's result, grain for grain."""
    args = ["dem", "janssen", *TINY, "--stages", "6"]
    whole = cli_json(*args, "--out", str(tmp_path / "whole"))
    assert whole["resumed"] == []
    assert not (tmp_path / "whole" / "checkpoint-dem-janssen").exists()  # removed when done

    out = tmp_path / "killed"
    stored = out / "checkpoint-dem-janssen" / "packing.npz"
    proc = subprocess.Popen([sys.executable, "-c", MAIN, *args, "--json", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not stored.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        assert stored.exists() and proc.poll() is None, "the run ended before it was killed"
        proc.kill()  # SIGKILL: no clean-up of any kind
    finally:
        proc.wait()
    assert (out / LOCK_NAME).exists()  # left by the killed run
    assert not (out / "dem-janssen.json").exists()

    line = cli_refused(*args, "--stages", "5", "--out", str(out), "--resume")
    assert "--resume" in line and "changed stages" in line
    line = cli_refused(*args, "--set", "dem.seed=2", "--out", str(out), "--resume")
    assert "case.dem.seed" in line

    resumed = cli_json(*args, "--out", str(out), "--resume")
    assert resumed["resumed"] == ["fill"]
    assert _without_times(resumed) == _without_times(whole)
    # the physics of what was resumed: the bottom and the wall carry the weight
    curve = resumed["curve"]
    for mass, apparent, wall in zip(curve["mass"], curve["apparent_mass"], curve["wall_force"],
                                    strict=True):
        assert apparent * 9.80665e-3 + wall == pytest.approx(mass * 9.80665e-3, rel=0.03)
    assert not (out / LOCK_NAME).exists() and not (out / "checkpoint-dem-janssen").exists()
    assert (out / "dem-janssen.json").exists()


@pytest.mark.usefixtures("lammps_available")
def test_mobilize_resumes_from_the_stored_push(cli, cli_json, tmp_path, monkeypatch):
    """A --check-speed run that stops in its half-speed push keeps the packing and the first
    push; --resume runs only the half-speed push."""
    from granucol import dem

    args = ["dem", "mobilize", *TINY, "--speed", "4 mm/s"]
    whole = cli_json(*args)
    real = dem.mobilize_case
    calls = []

    def stops_at_half_speed(case, **kwargs):
        calls.append(kwargs.get("speed"))
        if kwargs.get("speed") == pytest.approx(2.0):
            raise RuntimeError("stopped")
        return real(case, **kwargs)

    monkeypatch.setattr(dem, "mobilize_case", stops_at_half_speed)
    code, _, err = cli(*args, "--check-speed", "--out", str(tmp_path))
    assert code == 1 and "stopped" in err
    stored = tmp_path / "checkpoint-dem-mobilize"
    assert sorted(p.name for p in stored.iterdir()) == ["checkpoint.json", "packing.npz",
                                                        "push.json"]
    monkeypatch.setattr(dem, "mobilize_case", real)
    resumed = cli_json(*args, "--check-speed", "--out", str(tmp_path), "--resume",
                       "--keep-checkpoint")
    assert resumed["resumed"] == ["fill", "push"]
    for key in ("force", "stick_slip_band", "curve", "particles", "history"):
        assert resumed[key] == whole[key]
    assert resumed["speed_half"] == pytest.approx(2.0) and resumed["force_half_speed"] > 0
    # up, no top weight: F_mob = wall friction + weight at the onset, to the grains' inertia
    assert resumed["force"] > resumed["weight"]
    assert stored.exists()  # --keep-checkpoint


@pytest.mark.usefixtures("lammps_available")
def test_fill_resume_reads_the_stored_packing(cli_json, tmp_path, monkeypatch):
    from granucol import dem

    first = cli_json("dem", "fill", *TINY, "--out", str(tmp_path), "--keep-checkpoint")
    monkeypatch.setattr(dem, "fill_case", lambda *a, **k: pytest.fail("filled again"))
    again = cli_json("dem", "fill", *TINY, "--out", str(tmp_path), "--resume")
    assert again["resumed"] == ["fill"]
    assert _without_times(again) == _without_times(first)
    # the bulk unit weight asked for is the packing's: weight / (A h)
    area = 3.141592653589793 * 144.0
    weight = again["mass"] * 9.80665e-3
    assert weight / (area * again["height"]) == pytest.approx(again["unit_weight_used"], rel=1e-9)


def test_resume_needs_out(cli_refused):
    for command in ("fill", "janssen", "mobilize"):
        line = cli_refused("dem", command, *TINY, "--resume")
        assert line == "error: --resume: needs --out (the stored stages live in OUT)"


def test_peak_memory_of_the_checks_is_small(cli_refused):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    cli_refused("dem", "fill", "--set", "dem.diameter=0.01mm")
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 32 * 1024  # KiB


@pytest.mark.usefixtures("lammps_available")
def test_a_run_killed_during_the_fill_fills_again_on_resume(cli_json, tmp_path):
    args = ["dem", "janssen", *TINY, "--stages", "3", "--out", str(tmp_path)]
    first = cli_json(*args, "--keep-checkpoint")
    stored = tmp_path / "checkpoint-dem-janssen"
    (stored / "packing.npz").unlink()  # what a kill during the fill leaves: the inputs only
    assert [p.name for p in stored.iterdir()] == ["checkpoint.json"]
    again = cli_json(*args, "--resume")
    assert again["resumed"] == []
    assert _without_times(again) == _without_times(first)  # same seed, same packing
    assert again["static_balance_error"] < 0.03  # bottom + wall friction = weight


# ------------------------------------------------------------------ --seeds


@pytest.mark.usefixtures("lammps_available")
def test_seeds_report_the_scatter_between_packings_and_resume(cli_json, tmp_path):
    """--seeds 2: the case's seed is the command's result, the second packing's numbers beside
    it; mean and spread are those of the two values; a resumed run reads the stored seed."""
    import math

    args = ["dem", "mobilize", *TINY, "--speed", "4 mm/s", "--seeds", "2"]
    first = cli_json(*args, "--out", str(tmp_path), "--keep-checkpoint")
    scatter = first["seed_scatter"]
    assert scatter["seeds"] == [1, 2] and scatter["n"] == 2
    forces = scatter["force"]["values"]
    assert forces[0] == first["force"] and forces[1] != forces[0]
    assert scatter["force"]["mean"] == pytest.approx(sum(forces) / 2)
    assert scatter["force"]["std"] == pytest.approx(abs(forces[0] - forces[1]) / math.sqrt(2))
    lo, hi = scatter["force"]["ci95_of_mean"]
    assert lo < scatter["force"]["mean"] < hi
    # up, no top weight: each packing's F_mob carries its weight and the wall's friction
    assert min(forces) > first["weight"] * 0.9
    assert (tmp_path / "checkpoint-dem-mobilize" / "seed-2.json").exists()
    again = cli_json(*args, "--out", str(tmp_path), "--resume")
    assert again["resumed"] == ["fill", "push", "seed-2"]
    assert again["seed_scatter"] == scatter


@pytest.mark.usefixtures("lammps_available")
def test_janssen_seeds_report_mu_K_and_K_of_each_packing(cli_json):
    # 60 mm: slices more than 2 d from both ends, where K is read
    payload = cli_json("dem", "janssen", *TINY, "--set", "column.length=60mm", "--stages", "3",
                       "--seeds", "2")
    scatter = payload["seed_scatter"]
    assert scatter["mu_K"]["values"][0] == pytest.approx(payload["mu_K"])
    assert scatter["K"]["values"][0] == pytest.approx(payload["K"])
    for key in ("mu_K", "K", "wall_friction"):
        values = scatter[key]["values"]
        assert len(values) == 2 and all(v is not None and v > 0 for v in values)
    assert scatter["K"]["values"][0] == pytest.approx(payload["K"])


def test_seeds_out_of_range_exit_2(cli_refused):
    line = cli_refused("dem", "mobilize", *TINY, "--seeds", "0")
    assert "--seeds" in line
    line = cli_refused("dem", "janssen", *TINY, "--set", "dem.seeds=101")
    assert "dem.seeds" in line
