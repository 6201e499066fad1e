"""The rows of docs/reproduction.md that tests/test_reproduction.py recomputes.

A :class:`Row` names one table line of docs/reproduction.md (by a substring that occurs in that
line only), the numbers printed in it and, for each number, how to recompute it: through the CLI
in-process (``granucol.cli.run(argv)`` with ``--json``, cached per argv so that rows sharing a
command run it once per test process) or through the public API. Each row may carry a physical
check (closed form, force balance, Vieta, linearity ...) on the same results, so that a printed
number is never only compared with a copy of the code's own output.

Conventions of :class:`Value`: ``get`` returns the quantity in the unit the table prints
(percent where the table says %); ``kind="round"`` means that the computed value rounded to the
printed digits is the printed number (``|computed - printed| <= half a unit of the last printed
digit``); ``kind="bound"`` is for round-off-level numbers (force-balance errors of 1e-14 and
below), which depend on the BLAS and the platform: the computed value must be at most ten times
the printed one. ``kind="within"`` is for an algorithm whose own stopping tolerance is loose
(the Appendix-B cap ``cap-thesis``, CONV = 1e-3): the computed value lies within ``rel`` (a
tolerance derived from that algorithm's, stated in the table line) of the printed one, because
its last digits move with the BLAS kernel; ``kind="at_most"``: the computed value does not
exceed the printed bound.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

from granucol.cli import run
from granucol.constitutive.thesis_cap import CONV

DOC = Path(__file__).resolve().parents[1] / "docs" / "reproduction.md"
DATA = Path(__file__).resolve().parents[1] / "src" / "granucol" / "identification" / "data"

#: the "## " heading of docs/reproduction.md each section key belongs to (its start)
SECTIONS = {
    "janssen": "Janssen",
    "fourier-bessel": "Fourier-Bessel",
    "constitutive": "Constitutive models",
    "identification": "Lab identification",
    "fem": "Axisymmetric FEM",
    "fem-mobilization": "Mobilization force by FEM",
    "studies": "Studies",
}

# ----------------------------------------------------------------------------- running


@functools.cache
def cli(*argv: str) -> dict[str, Any]:
    """``granucol ARGV --json`` in-process, parsed (cached: one run per argv and process)."""
    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryDirectory() as folder:
        args = [*argv, "--json"]
        if argv[0] == "study":
            args += ["--out", folder]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = run(args)
    if code != 0:
        raise RuntimeError(f"granucol {' '.join(args)} exited {code}: {err.getvalue().strip()}")
    return json.loads(out.getvalue())


def janssen_mobilize(*sets: str) -> dict[str, Any]:
    return cli("mobilize", "--method", "janssen", *(a for s in sets for a in ("--set", s)))


def fem_mobilize(*options: str) -> dict[str, Any]:
    return cli("mobilize", "--method", "fem", *options)


def elastic_fem_mobilize(support: str | None = None, *options: str) -> dict[str, Any]:
    sets = ["--set", "material.model=elastic"]
    if support is not None:
        sets += ["--set", f"loading.support={support}"]
    return fem_mobilize(*sets, *options)


def cap_fem_mobilize(support: str | None = None) -> dict[str, Any]:
    return fem_mobilize(*(["--set", f"loading.support={support}"] if support else []))


def fourier_bessel(*options: str) -> dict[str, Any]:
    return cli("fourier-bessel", "--points", "301", *options)


def janssen_error(data: dict[str, Any], iteration: int, upto: float | None = 100.0,
                  stat: str = "mean") -> float:
    """|mu_close / mu - 1| over 0..upto mm (the whole 301 depths if None), in percent."""
    z = np.asarray(data["z"])
    error = np.abs(np.asarray(data["iterations"][iteration]["mu_close"]) / data["mu"] - 1)
    if upto is not None:
        error = error[z <= upto]
    return 100 * float(error.mean() if stat == "mean" else error.max())


def k_at(data: dict[str, Any], iteration: int, depth_mm: float) -> float:
    z = np.asarray(data["z"])
    return float(np.asarray(data["iterations"][iteration]["K"])[np.isclose(z, depth_mm)][0])


def point(*argv: str) -> dict[str, Any]:
    return cli("point", *argv)


def stress(data: dict[str, Any], index: int, component: str) -> float:
    """Compression-positive stress component at one point of a driver path."""
    return -data["stress"][index][data["components"].index(component)]


def strain(data: dict[str, Any], index: int, component: str) -> float:
    """Compression-positive strain component at one point of a driver path."""
    return -data["strain"][index][data["components"].index(component)]


def fit(*argv: str) -> dict[str, Any]:
    return cli("fit", *argv)


def weight_volume() -> dict[str, Any]:
    return _weight_volume_file()


@functools.cache
def _weight_volume_file() -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "wv.csv"
        path.write_text("mass_g,fill_depth_mm,tube_diameter_mm,particle_density_g_per_cm3\n"
                        "100,32.8,75,1.8\n")
        return cli("fit", "weight-volume", str(path))


@functools.cache
def fb_api():
    """The reference case's Fourier-Bessel problem, solution and 2-iteration improvement."""
    import granucol
    from granucol import fourier_bessel as fb

    problem = fb.from_case(granucol.load_case("alumina-pmma"))
    return problem, fb.solve(problem), fb.improve(problem, 2)


def fb_section_average_error(terms: int | None = None) -> float:
    """max over depth of |cross-section mean sigma_z - Janssen sigma_z| (MPa), dense z."""
    import dataclasses

    from granucol import fourier_bessel as fb
    from granucol import janssen

    problem, solution, _ = fb_api()
    if terms is not None:
        solution = fb.solve(dataclasses.replace(problem, terms=terms))
    z = np.linspace(0.0, problem.length, 3001)
    exact = janssen.sigma_z(z, problem.surcharge, 0.0, problem.K, problem.mu, problem.radius)
    return float(np.max(np.abs(solution.mean_sigma_z(z) - exact)))


def study(*argv: str) -> dict[str, Any]:
    # in-process: the seeds are fixed, the samples do not depend on the executor
    return cli("study", *argv, "--scheduler", "inline")


# ----------------------------------------------------------------------------- rows


@dataclass(frozen=True)
class Value:
    printed: str
    get: Callable[[], float]
    kind: str = "round"
    rel: float = 0.0  # kind "within": the relative tolerance

    def holds(self, computed: float) -> bool:
        """The computed value agrees with the printed number in the sense of ``kind``."""
        if not math.isfinite(computed):
            return False
        bound = float(self.printed)
        if self.kind == "bound":
            return 0 <= computed <= 10 * bound
        if self.kind == "at_most":
            return computed <= bound
        if self.kind == "within":
            return abs(computed - bound) <= self.rel * abs(bound)
        return agrees(self.printed, computed)


@dataclass(frozen=True)
class Row:
    id: str
    section: str
    line: str
    values: tuple[Value, ...]
    slow: bool = False
    physics: Callable[[], None] | None = None
    #: a reason when the code no longer reproduces a printed number (strict xfail)
    mismatch: str | None = None


def agrees(printed: str, value: float) -> bool:
    """``value`` rounded to the last printed digit of ``printed`` is ``printed``."""
    target = Decimal(printed)
    half_unit = Decimal(1).scaleb(target.as_tuple().exponent) / 2
    return abs(Decimal(float(value)) - target) <= half_unit


def V(printed: str, get: Callable[[], float], kind: str = "round", rel: float = 0.0) -> Value:
    return Value(printed, get, kind, rel)


HELD_K0_NC = ("--set", "mesh.nr=8", "--set", "mesh.nz=16", "--set", "material.k0_nc=0.4706",
              "--set", "material.nu=0.15", "--set", "history.preload=0.2MPa",
              "--set", "history.release=1", "--set", "history.bottom=free")
DILATING_005 = ("wall.dilation_angle=15deg", "wall.dilation_limit=0.05mm")


def _held_k0_nc() -> dict[str, Any]:
    return fem_mobilize(*HELD_K0_NC)


# --------------------------------------------------------------------- physical checks


def _held_column_closed_form() -> None:
    """A weightless held column: p [1 - exp(-2 mu (K_L - K_e) L / R)] (the slice model's
    closed form, docs/mobilization.md), held, and its force balance."""
    data = _held_k0_nc()
    sl = data["slice_history"]
    assert data["held"] and sl["held"] and abs(data["force_balance_error"]) < 1e-6
    k_l, k_e = sl["K_L"], sl["K_e"]
    assert math.isclose(k_e, 0.15 / 0.85, rel_tol=1e-12)
    closed = 0.2 * (1 - math.exp(-2 * 0.36 * (k_l - k_e) * 150.0 / 37.5))
    # 1.2 % apart: the closed form takes K_L at the top stress, the slices along the column
    # (the cap shaped at small stress drifts towards nu / (1 - nu) as the stress grows)
    assert math.isclose(sl["sigma_load"], closed, rel_tol=0.02)
    assert math.isclose(data["sigma_load"], sl["sigma_load"], rel_tol=0.10)


def _dilating_janssen_closed_form() -> None:
    """(sigma_s + rise / K) exp(2 mu K L / R) - rise / K with the ICP rise 4 G Delta r / D."""
    data = janssen_mobilize(*DILATING_005)
    K, mu = 0.32 / 0.68, 0.36
    rise = 4 * (15.0 / (2 * 1.32)) * 0.05 / 75.0
    assert math.isclose(data["dilation"]["wall_stress_rise"], rise, rel_tol=1e-12)
    expected = (0.010 + rise / K) * math.exp(2 * mu * K * 150.0 / 37.5) - rise / K
    assert math.isclose(data["sigma_load"], expected, rel_tol=1e-10)


def _janssen_closed_form() -> None:
    for support in (0.010, 0.006, 0.002):
        data = janssen_mobilize(f"loading.support={support}MPa")
        k, mu, r, length = data["K"], data["mu"], data["radius"], data["length"]
        assert math.isclose(k, 0.32 / 0.68, rel_tol=1e-12)
        expected = support * math.exp(2 * mu * k * length / r)  # eq 6.7
        assert math.isclose(data["sigma_load"], expected, rel_tol=1e-9)
        assert math.isclose(data["force"], data["sigma_load"] * math.pi * r**2, rel_tol=1e-12)


def _janssen_curves() -> None:
    data = cli("janssen")
    z, sz = np.asarray(data["z"]), np.asarray(data["sigma_z"])
    np.testing.assert_allclose(data["sigma_r"], data["K"] * sz, rtol=1e-12)
    np.testing.assert_allclose(data["tau_w"], data["mu"] * np.asarray(data["sigma_r"]), rtol=1e-12)
    np.testing.assert_allclose(sz, 0.1 * np.exp(-2 * data["mu"] * data["K"] * z / 37.5), rtol=1e-9)


def _mu_close_below_mu() -> None:
    data = fourier_bessel()
    z = np.asarray(data["z"])
    assert np.all(np.asarray(data["iterations"][0]["mu_close"])[z <= 100] < data["mu"])


def _iterations_reduce_error() -> None:
    for options in ((), ("--terms", "200")):
        data = fourier_bessel(*options)
        means = [janssen_error(data, i) for i in range(3)]
        assert means[2] <= means[1] < means[0] / 5


def _k_starts_at_elastic_ratio() -> None:
    data = fourier_bessel()
    for i in (1, 2):
        assert abs(k_at(data, i, 0.0) - data["K0"]) < 2e-3


def _column_end_mean_is_janssen() -> None:
    from granucol import janssen

    problem, solution, _ = fb_api()
    exact = janssen.sigma_z(problem.length, problem.surcharge, 0.0, problem.K, problem.mu,
                            problem.radius)
    assert abs(solution.mean_sigma_z([problem.length])[0] - exact) < 1e-5


def _fb_mobilization_is_janssen_with_k_of_z() -> None:
    data = cli("mobilize", "--method", "fourier-bessel")
    z, k = np.asarray(data["K_z"]["z"]), np.asarray(data["K_z"]["K"])
    # slice equation with K(z): sigma_load = support exp(2 mu / R int_0^L K dz)
    integral = float(np.sum(0.5 * (k[1:] + k[:-1]) * np.diff(z)))
    expected = data["support"] * math.exp(2 * 0.36 * integral / 37.5)
    assert math.isclose(data["sigma_load"], expected, rel_tol=1e-4)


def _oedometer_elastic_closed_form() -> None:
    data = point("oedometer", "--model", "elastic")
    e, nu = 15.0, 0.32
    m = e * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    assert math.isclose(strain(data, 50, "zz"), 0.1 / m, rel_tol=1e-9)
    assert math.isclose(stress(data, 50, "rr") / stress(data, 50, "zz"), nu / (1 - nu),
                        rel_tol=1e-9)


def _hydrostatic_elastic_part() -> None:
    data = point("hydrostatic")
    elastic = -(data["eps_v"][50] - data["eps_v_plastic"][50])
    bulk = 15.0 / (3 * (1 - 2 * 0.32))
    assert math.isclose(elastic, 0.1 / bulk, rel_tol=1e-9)  # p / K
    assert set(data["regime"][51:]) == {"elastic"}


#: what the Appendix-B cap promises: its regula falsi stops at CONV of the cone strength in each
#: of 10 sub-steps, so the driver holds its stresses to 10 CONV (``ThesisCap.stress_tolerance``)
THESIS_CAP_REL = 10 * CONV


def _thesis_cap_hydrostatic() -> None:
    thesis, implicit = point("hydrostatic", "--model", "cap-thesis"), point("hydrostatic")
    # the pressure reached is the target within the driver's tolerance (10 CONV of the stress)
    assert abs(-thesis["I1"][50] / 3 - 0.1) <= THESIS_CAP_REL * 0.1
    # and the volumetric strain is the implicit cap's within the same relative tolerance
    assert math.isclose(thesis["eps_v"][50], implicit["eps_v"][50], rel_tol=THESIS_CAP_REL)


def _thesis_cap_triaxial() -> None:
    data = point("triaxial", "--model", "cap-thesis")
    s = math.sin(math.radians(37))
    sigma_z, sigma_r = stress(data, -1, "zz"), stress(data, -1, "rr")
    # the confining stress is held to the driver's tolerance, 10 CONV of the largest stress
    assert abs(sigma_r - 0.05) <= THESIS_CAP_REL * sigma_z
    # the end state lies on the cone: Mohr-Coulomb's ratio for the sigma_r reached
    assert math.isclose(sigma_z / sigma_r, (1 + s) / (1 - s), rel_tol=THESIS_CAP_REL)


def _mohr_coulomb_failure() -> None:
    data = point("triaxial", "--model", "drucker-prager")
    s = math.sin(math.radians(37))
    assert math.isclose(data["failure_stress_axial"], 0.05 * (1 + s) / (1 - s), rel_tol=1e-9)
    assert math.isclose(stress(data, -1, "zz"), data["failure_stress_axial"], rel_tol=1e-9)


def _poisson_root_and_vieta() -> None:
    data = fit("poisson", "--E", "15MPa", "--M", "21.5MPa")
    e, m, nu = 15.0, 21.5, data["nu"]
    assert math.isclose(m * (1 + nu) * (1 - 2 * nu), e * (1 - nu), rel_tol=1e-9)  # eq 4.6


def _weight_volume_relations() -> None:
    data = weight_volume()
    v, vs = data["volume_cm3"], data["solid_volume_cm3"]
    assert math.isclose(v, math.pi * 3.75**2 * 3.28, rel_tol=1e-12)
    assert math.isclose(vs, 100 / 1.8, rel_tol=1e-12)
    assert math.isclose(data["porosity"], 1 - vs / v, rel_tol=1e-12)
    assert math.isclose(data["void_ratio"], (v - vs) / vs, rel_tol=1e-12)
    assert math.isclose(data["density_g_per_cm3"], 100 / v, rel_tol=1e-12)


def _force_balance(data: dict[str, Any]) -> None:
    """The load on the top platen leaves through the bottom support and the wall friction."""
    top = data["reaction_top"]
    assert abs(top - data["reaction_bottom"] - data["wall_friction_force"]) < 1e-9 * top


def _long_column_balance() -> None:
    data = cli("fem", "long-column")
    _force_balance(data)
    assert math.isclose(data["reaction_top"], 0.1 * math.pi * 37.5**2, rel_tol=1e-12)


def _uniaxial_balance() -> None:
    _force_balance(cli("fem", "uniaxial-strain"))


def _linear_in_support() -> None:
    for run_at in (cap_fem_mobilize, elastic_fem_mobilize):
        base = run_at(None)["sigma_load"]
        for support, ratio in (("0.006MPa", 0.6), ("0.002MPa", 0.2)):
            assert abs(run_at(support)["sigma_load"] / base - ratio) < 1e-3 * ratio


def cap_force_controlled() -> dict[str, Any]:
    return fem_mobilize("--control", "force")


def elastic_force_controlled() -> dict[str, Any]:
    return elastic_fem_mobilize(None, "--control", "force")


def _force_controlled_bracket() -> None:
    """The force-controlled onset is the last converged loaded-end stress of a bisection
    whose bracket closed to the tolerance (1e-4), above the support stress, in equilibrium
    (cap and elastic)."""
    for forced in (cap_force_controlled, elastic_force_controlled):
        r = forced()
        a, b = r["onset_bracket"]
        assert a <= r["onset"] < b and (b - a) <= 1e-4 * b
        assert r["sigma_load"] > r["support"] and r["force_balance_error"] < 1e-10


def _cov_is_std_over_mean() -> None:
    force = study("montecarlo", "--case", "alumina-pmma-scatter")["summary"]["force"]
    assert math.isclose(force["cov"], force["std"] / force["mean"], rel_tol=1e-9)
    assert force["min"] < force["median"] < force["p95"] < force["max"]


def _sobol_indices_consistent() -> None:
    sobol = study("sobol", "--samples", "256")["sobol"]
    for key in ("wall.mu", "loading.support", "material.nu"):
        assert sobol[key]["S1"] <= sobol[key]["ST"] + sobol[key]["S1_conf"]


# --------------------------------------------------------------------------- the table

FB0 = fourier_bessel
FB200 = functools.partial(fourier_bessel, "--terms", "200")
PROFILE = functools.partial(fourier_bessel, "--method", "profile")
PROFILE200 = functools.partial(fourier_bessel, "--method", "profile", "--terms", "200")

LONG_KEYS = ("section_sigma_z_mean_max_rel", "wall_tau_max_rel", "wall_tau_l2_rel",
             "wall_sigma_r_max_rel")

ROWS: tuple[Row, ...] = (
    # ------------------------------------------------------------------- Janssen
    Row("janssen-support-0.010", "janssen", "sigma_load, support 0.010 MPa, L = 150 mm", (
        V("0.038779", lambda: janssen_mobilize()["sigma_load"]),
        V("171.32", lambda: janssen_mobilize()["force"]),
        V("0.0388", lambda: janssen_mobilize()["sigma_load"]),  # the thesis's three digits
    ), physics=_janssen_closed_form),
    Row("janssen-support-0.006", "janssen", "sigma_load, support 0.006 MPa", (
        V("0.023267", lambda: janssen_mobilize("loading.support=0.006MPa")["sigma_load"]),
        V("0.0233", lambda: janssen_mobilize("loading.support=0.006MPa")["sigma_load"]),
    )),
    Row("janssen-support-0.002", "janssen", "sigma_load, support 0.002 MPa", (
        V("0.0077558", lambda: janssen_mobilize("loading.support=0.002MPa")["sigma_load"]),
        V("0.0078", lambda: janssen_mobilize("loading.support=0.002MPa")["sigma_load"]),
    )),
    Row("janssen-k-0.47", "janssen", "same with K = 0.47 exactly", tuple(
        V(printed, functools.partial(
            lambda s: janssen_mobilize("janssen.K=0.47", f"loading.support={s}MPa")["sigma_load"],
            support))
        for printed, support in (("0.038713", "0.010"), ("0.023228", "0.006"),
                                 ("0.0077427", "0.002")))),
    Row("janssen-fig-2.9", "janssen", "Janssen stresses, sigma_0 = 0.1 MPa, K = 0.4706", (
        V("0.025787", lambda: cli("janssen")["sigma_z"][-1]),
        V("0.047059", lambda: cli("janssen")["sigma_r"][0]),
        V("0.016941", lambda: cli("janssen")["tau_w"][0]),
    ), physics=_janssen_curves),
    # ------------------------------------------------------------ Fourier-Bessel
    Row("fb-error-0-10cm", "fourier-bessel",
        "Janssen error of mu_close, Janssen-shear solution, 0-10 cm", (
            V("2.60", lambda: janssen_error(FB0(), 0)),
            V("3.32", lambda: janssen_error(FB0(), 0, stat="max")),
            V("0.348", lambda: min(np.asarray(FB0()["iterations"][0]["mu_close"])[:201])),
            V("0.359", lambda: max(np.asarray(FB0()["iterations"][0]["mu_close"])[:201])),
        ), physics=_mu_close_below_mu),
    Row("fb-error-0-15cm", "fourier-bessel", "| Fig 3.12 | same, 0-15 cm", (
        V("2.74", lambda: 100 * FB0()["iterations"][0]["error_mean"]),
        V("4.02", lambda: 100 * FB0()["iterations"][0]["error_max"]),
    )),
    Row("fb-iterations", "fourier-bessel", "Janssen error after 1 / 2 iterations, 0-10 cm", (
        V("0.15", lambda: janssen_error(fourier_bessel("--iterations", "2"), 1)),
        V("0.13", lambda: janssen_error(fourier_bessel("--iterations", "2"), 2)),
        V("0.61", lambda: janssen_error(fourier_bessel("--iterations", "2"), 1, stat="max")),
        V("0.66", lambda: janssen_error(fourier_bessel("--iterations", "2"), 2, stat="max")),
    ), physics=_iterations_reduce_error),
    Row("fb-iterations-n200", "fourier-bessel", "| Fig 3.15 | same with N = 200", (
        V("0.11", lambda: janssen_error(FB200(), 1)),
        V("0.03", lambda: janssen_error(FB200(), 2)),
        V("0.25", lambda: janssen_error(FB200(), 1, stat="max")),
        V("0.16", lambda: janssen_error(FB200(), 2, stat="max")),
    )),
    Row("fb-profile-variant", "fourier-bessel", "profile variant (no regression)", (
        V("0.13", lambda: janssen_error(PROFILE(), 2)),
        V("0.03", lambda: janssen_error(PROFILE200(), 2)),
        V("0.65", lambda: janssen_error(PROFILE(), 2, stat="max")),
        V("0.15", lambda: janssen_error(PROFILE200(), 2, stat="max")),
        V("1.01", lambda: janssen_error(PROFILE(), 2, upto=None, stat="max")),
        V("0.27", lambda: janssen_error(PROFILE200(), 2, upto=None, stat="max")),
        V("1.03", lambda: janssen_error(FB0(), 2, upto=None, stat="max")),
        V("0.53", lambda: janssen_error(FB200(), 2, upto=None, stat="max")),
    )),
    Row("fb-k-of-z", "fourier-bessel", "K(z) after 1st / 2nd iteration", tuple(
        V(printed, functools.partial(lambda i, z: k_at(FB0(), i, z), it, depth))
        for printed, it, depth in (("0.4707", 1, 0.0), ("0.4705", 2, 0.0), ("0.4848", 1, 50.0),
                                   ("0.4855", 2, 50.0), ("0.4853", 1, 100.0),
                                   ("0.4862", 2, 100.0))),
        physics=_k_starts_at_elastic_ratio),
    Row("fb-regression-coefficients", "fourier-bessel", "regression coefficients a0..a3", tuple(
        V(printed, functools.partial(
            lambda i, j: float(fb_api()[2].iterations[i].k_function.coefficients[j]), it, j))
        for it, printed_row in ((1, ("0.48528", "-0.01463", "-0.00218", "-0.00184")),
                                (2, ("0.48620", "-0.01573", "-0.00373", "-0.00279")))
        for j, printed in enumerate(printed_row))),
    Row("fb-column-end", "fourier-bessel", "sigma_z at the column end, N = 50", (
        V("0.025784", lambda: fb_api()[1].mean_sigma_z([150.0])[0]),
        V("0.025787", lambda: cli("janssen")["sigma_z"][-1]),
        V("0.024736", lambda: float(np.min(fb_api()[1].fields_arrays(
            np.linspace(0, 37.5, 751), [150.0], ("sigma_z",))["sigma_z"]))),
    ), physics=_column_end_mean_is_janssen),
    Row("fb-section-average", "fourier-bessel", "cross-section average of sigma_z vs Janssen", (
        V("4.2e-6", fb_section_average_error),
        V("-2", lambda: float(np.polyfit(
            np.log([25, 50, 100, 200]),
            np.log([fb_section_average_error(n) for n in (25, 50, 100, 200)]), 1)[0])),
    )),
    Row("fb-u-z", "fourier-bessel", "u_z(0, 0) = 0.4144 mm", (
        V("0.4144", lambda: float(fb_api()[1].fields_arrays([0.0], [0.0], ("u_z",))["u_z"][0, 0])),
        V("0.3641", lambda: float(fb_api()[1].fields_arrays([37.5], [0.0], ("u_z",))["u_z"][0, 0])),
    )),
    Row("fb-mobilization", "fem-mobilization", "mobilization with the Fourier-Bessel K(z)", (
        V("0.040368", lambda: cli("mobilize", "--method", "fourier-bessel")["sigma_load"]),
    ), physics=_fb_mobilization_is_janssen_with_k_of_z),
    # -------------------------------------------------------------- constitutive
    Row("drucker-prager-constants", "constitutive", "5.2.1: Drucker-Prager alpha = 0.29", (
        V("0.28977", lambda: _dp_constants()[0]),
        V("16.16", lambda: math.degrees(math.atan(_dp_constants()[0]))),
        V("0", lambda: _dp_constants()[1]),
    )),
    Row("oedometer-elastic", "constitutive", "4.2: constrained modulus M = 21.5 MPa", (
        V("0.466", lambda: 100 * strain(point("oedometer", "--model", "elastic"), 50, "zz")),
        V("0.4706", lambda: stress(point("oedometer", "--model", "elastic"), 50, "rr") / 0.1),
    ), physics=_oedometer_elastic_closed_form),
    Row("oedometer-elastic-M", "constitutive", "4.2: constrained modulus M = 21.5 MPa", (
        V("21.46", lambda: 0.1 / strain(point("oedometer", "--model", "elastic"), 50, "zz")),
    )),
    Row("hydrostatic-cap", "constitutive", "Fig 5.8: total volumetric strain roughly", (
        V("0.1516", lambda: -point("hydrostatic")["eps_v"][50]),
        V("0.1444", lambda: -point("hydrostatic")["eps_v_plastic"][50]),
        V("0.0072", lambda: -(point("hydrostatic")["eps_v"][50]
                              - point("hydrostatic")["eps_v_plastic"][50])),
    ), physics=_hydrostatic_elastic_part),
    Row("hydrostatic-unload-reload", "constitutive", "unloading/reloading elastic, slope 3K", (
        V("41.67", lambda: float(np.max(np.diff(point("hydrostatic")["I1"][50:])
                                        / np.diff(point("hydrostatic")["eps_v"][50:])))),
        V("41.67", lambda: float(np.min(np.diff(point("hydrostatic")["I1"][50:])
                                        / np.diff(point("hydrostatic")["eps_v"][50:])))),
        V("0.1444", lambda: -point("hydrostatic")["eps_v_plastic"][-1]),
    )),
    Row("hydrostatic-cap-thesis", "constitutive", "Fig 5.8 with the Appendix B algorithm", (
        V("0.1516", lambda: -point("hydrostatic", "--model", "cap-thesis")["eps_v"][50],
          "within", THESIS_CAP_REL),
        V("1", lambda: 100 * abs(1 - point("hydrostatic", "--model", "cap-thesis")["eps_v"][50]
                                 / point("hydrostatic")["eps_v"][50]), "at_most"),
    ), physics=_thesis_cap_hydrostatic),
    Row("triaxial-drucker-prager", "constitutive", "Fig 5.10: after consolidation to 0.05 MPa", (
        V("0.2011", lambda: point("triaxial", "--model", "drucker-prager")["failure_stress_axial"]),
        V("0.2011", lambda: stress(point("triaxial", "--model", "drucker-prager"), -1, "zz")),
        V("4.02", lambda: stress(point("triaxial", "--model", "drucker-prager"), -1, "zz")
          / stress(point("triaxial", "--model", "drucker-prager"), -1, "rr")),
        V("0.151", lambda: stress(point("triaxial", "--model", "drucker-prager"), -1, "zz")
          - stress(point("triaxial", "--model", "drucker-prager"), -1, "rr")),
        V("0.087", lambda: point("triaxial", "--model", "drucker-prager")["sqrtJ2"][-1]),
    ), physics=_mohr_coulomb_failure),
    Row("triaxial-cap", "constitutive", "Fig 5.9/5.10 with the cap", (
        V("0.2002", lambda: stress(point("triaxial"), -1, "zz")),
        V("0.5", lambda: 100 * (1 - stress(point("triaxial"), -1, "zz")
                                / point("triaxial")["failure_stress_axial"])),
        V("0.186", lambda: -point("triaxial")["eps_v"][-1]),
    )),
    Row("triaxial-cap-thesis", "constitutive", "Fig 5.10 with the Appendix B algorithm", (
        V("0.207", lambda: stress(point("triaxial", "--model", "cap-thesis"), -1, "zz"),
          "within", THESIS_CAP_REL),
        V("0.2011", lambda: point("triaxial", "--model", "cap-thesis")["failure_stress_axial"]),
        V("0.0021", lambda: abs(stress(point("triaxial", "--model", "cap-thesis"), -1, "rr")
                                - 0.05), "at_most"),
        V("4.02", lambda: stress(point("triaxial", "--model", "cap-thesis"), -1, "zz")
          / stress(point("triaxial", "--model", "cap-thesis"), -1, "rr"),
          "within", THESIS_CAP_REL),
    ), physics=_thesis_cap_triaxial),
    Row("oedometer-cap", "constitutive", "Fig 4.9 / 6.2: uniaxial strain", (
        V("11.23", lambda: 100 * strain(point("oedometer"), 50, "zz")),
        V("0.332", lambda: stress(point("oedometer"), 50, "rr") / stress(point("oedometer"), 50,
                                                                          "zz")),
    )),
    # ------------------------------------------------------------ identification
    Row("fit-poisson", "identification", "nu from E = 15, M = 21.5 MPa", (
        V("0.32049", lambda: fit("poisson", "--E", "15MPa", "--M", "21.5MPa")["nu"]),
        # the other root of 2M nu^2 + (M - E) nu + (E - M) = 0 by Vieta: product (E - M) / 2M
        V("-0.4717", lambda: (15.0 - 21.5) / (2 * 21.5)
          / fit("poisson", "--E", "15MPa", "--M", "21.5MPa")["nu"]),
    ), physics=_poisson_root_and_vieta),
    Row("fit-drucker-prager", "identification", "Drucker-Prager alpha, k from phi = 37 deg", (
        V("0.28977", lambda: _dp_fit()["alpha"]),
        V("0", lambda: _dp_fit()["k"]),
    )),
    Row("fit-cone-angle", "identification", "| 5.2.1 | tan^-1(alpha)", (
        V("16.160", lambda: _dp_fit()["cone_angle_deg"]),
    )),
    Row("fit-weight-volume", "identification", "V, V_s of 100 g", (
        V("144.91", lambda: weight_volume()["volume_cm3"]),
        V("55.56", lambda: weight_volume()["solid_volume_cm3"]),
    ), physics=_weight_volume_relations),
    Row("fit-void-ratio", "identification", "| eq 2.28 | void ratio", (
        V("1.6083", lambda: weight_volume()["void_ratio"]),
    )),
    Row("fit-porosity", "identification", "| eq 2.29 | porosity", (
        V("0.6166", lambda: weight_volume()["porosity"]),
    )),
    Row("fit-unit-weight", "identification", "unit weight (dry density)", (
        V("0.6901", lambda: weight_volume()["density_g_per_cm3"]),
        V("6.768", lambda: weight_volume()["unit_weight_kN_per_m3"]),
    )),
    Row("fit-friction", "identification", "average mu (*synthetic*", (
        V("0.3647", lambda: fit("friction", str(DATA / "friction.csv"))["mu"]),
        V("0.333", lambda: fit("friction", str(DATA / "friction.csv"))["uncertainty"]["mu"][
            "ci95"][0]),
        V("0.397", lambda: fit("friction", str(DATA / "friction.csv"))["uncertainty"]["mu"][
            "ci95"][1]),
    )),
    Row("fit-oedometer", "identification", "| 4.2.2 | M (*synthetic*", (
        V("21.92", lambda: fit("oedometer", str(DATA / "oedometer.csv"))["M"]),
        V("21.44", lambda: fit("oedometer", str(DATA / "oedometer.csv"))["uncertainty"]["M"][
            "ci95"][0]),
        V("22.41", lambda: fit("oedometer", str(DATA / "oedometer.csv"))["uncertainty"]["M"][
            "ci95"][1]),
    )),
    Row("fit-triaxial", "identification", "| 4.2.4 | E (*synthetic*", (
        V("14.95", lambda: fit("triaxial", str(DATA / "triaxial.csv"))["E"]),
        V("13.50", lambda: fit("triaxial", str(DATA / "triaxial.csv"))["uncertainty"]["E"][
            "ci95"][0]),
        V("16.39", lambda: fit("triaxial", str(DATA / "triaxial.csv"))["uncertainty"]["E"][
            "ci95"][1]),
    )),
    Row("fit-failure", "identification", "phi, c (*synthetic*", (
        V("37.34", lambda: fit("failure", str(DATA / "failure.csv"))["phi_deg"]),
        V("36.10", lambda: fit("failure", str(DATA / "failure.csv"))["uncertainty"]["phi_deg"][
            "ci95"][0]),
        V("38.59", lambda: fit("failure", str(DATA / "failure.csv"))["uncertainty"]["phi_deg"][
            "ci95"][1]),
        V("0", lambda: fit("failure", str(DATA / "failure.csv"))["cohesion"]),
        V("0.0104", lambda: fit("failure", str(DATA / "failure.csv"))["uncertainty"]["cohesion"][
            "ci95"][1]),
    )),
    Row("fit-flowmeter", "identification", "W, D (*synthetic*", tuple(
        V(printed, functools.partial(lambda key, i: (
            fit("flowmeter", str(DATA / "flowmeter.csv"))[key] if i is None else
            fit("flowmeter", str(DATA / "flowmeter.csv"))["uncertainty"][key]["ci95"][i]),
            key, i))
        for printed, key, i in (("0.2806", "W", None), ("0.2790", "W", 0), ("0.2812", "W", 1),
                                ("7.223", "D", None), ("7.156", "D", 0), ("7.269", "D", 1)))),
    Row("fit-cap-comparison", "identification", "erratum, Fig 4.9 vs the cap of eq 4.14", (
        V("11.35", lambda: 100 * _cap_fit()["cap_comparison"][
            "flowmeter_cap_axial_strain_at_peak"]),
        V("2.00", lambda: 100 * _cap_fit()["cap_comparison"]["measured_axial_strain_at_peak"]),
        V("5.67", lambda: _cap_fit()["cap_comparison"]["strain_ratio_flowmeter_over_measured"]),
        V("0.101", lambda: _cap_fit()["cap_comparison"]["peak_axial_stress_MPa"]),
    )),
    Row("fit-cap-calibration", "identification", "6.2 (cap calibrated on Fig 4.9)", tuple(
        V(printed, functools.partial(lambda key, i: (
            _cap_fit()["cap_calibration"][key] if i is None else
            _cap_fit()["cap_calibration"]["uncertainty"][key]["ci95"][i]), key, i))
        for printed, key, i in (("0.01669", "W", None), ("0.01664", "W", 0), ("0.01674", "W", 1),
                                ("43.69", "D", None), ("43.36", "D", 0), ("44.02", "D", 1)))
        + (V("0.0165", lambda: _cap_fit()["cap_comparison"]["eps_vp_at_0.1MPa"]["oedometer"]),
           V("0.144", lambda: _cap_fit()["cap_comparison"]["eps_vp_at_0.1MPa"]["flowmeter"]),
           V("8.8", lambda: _cap_fit()["cap_comparison"]["eps_vp_at_0.1MPa"]["ratio"]))),
    # ----------------------------------------------------------------------- FEM
    Row("fem-long-column", "fem", "FE (ABAQUS, 50 x 350 CAX4)", (
        V("1.07", lambda: 100 * _long()["section_sigma_z_mean_max_rel"]),
        V("1.95", lambda: 100 * _long()["wall_tau_max_rel"]),
        V("1.82", lambda: 100 * _long()["wall_tau_l2_rel"]),
        V("1.05", lambda: 100 * _long()["wall_sigma_r_max_rel"]),
        V("0.74", lambda: 100 * _long()["fields_rms_over_sigma0"]["sigma_z"]),
    ), slow=True, physics=_long_column_balance),
    Row("fem-long-column-q8", "fem", "| same, quadratic elements", tuple(
        V(printed, functools.partial(lambda key: 100 * _long_key(
            key, "--set", "mesh.element=q8", "--set", "mesh.nr=25", "--set", "mesh.nz=175"), key))
        for printed, key in zip(("1.00", "1.92", "1.79", "1.06"), LONG_KEYS, strict=True)),
        slow=True),
    Row("fem-long-column-penalty", "fem", "| same, penalty contact (ABAQUS-like)", tuple(
        V(printed, functools.partial(
            lambda key: 100 * _long_key(key, "--contact", "penalty"), key))
        for printed, key in zip(("0.92", "2.19", "2.13", "1.07"), LONG_KEYS, strict=True)),
        slow=True),
    Row("fem-long-column-force-balance", "fem", "long column force balance", (
        V("441.79", lambda: cli("fem", "long-column")["reaction_top"]),
        V("16.69", lambda: cli("fem", "long-column")["reaction_bottom"]),
        V("425.09", lambda: cli("fem", "long-column")["wall_friction_force"]),
        V("1.7e-15", lambda: cli("fem", "long-column")["force_balance_error"], "bound"),
    ), slow=True, physics=_long_column_balance),
    Row("fem-uniaxial-elastic", "fem", "elastic loading-end stress \"40 times\"", (
        V("0.267", lambda: cli("fem", "uniaxial-strain")["elastic"]["loading_end_sigma_z_mean"]),
        V("3.76", lambda: cli("fem", "uniaxial-strain")["elastic"]["ratio_to_measured"]),
        V("0.071", lambda: cli("fem", "uniaxial-strain")["measured_loading_end_sigma_z"]),
    ), physics=_uniaxial_balance),
    Row("fem-uniaxial-cap", "fem", "cap \"within a few percent\" of 0.071 MPa", (
        V("0.00836", lambda: cli("fem", "uniaxial-strain")["loading_end_sigma_z_mean"]),
        V("0.118", lambda: cli("fem", "uniaxial-strain")["ratio_to_measured"]),
    )),
    Row("fem-uniaxial-penalty", "fem", "same with penalty contact (the thesis's 6.2.1 setting)", (
        V("0.00836", lambda: _us_penalty()["loading_end_sigma_z_mean"]),
        V("0.118", lambda: _us_penalty()["ratio_to_measured"]),
        V("0.267", lambda: _us_penalty()["elastic"]["loading_end_sigma_z_mean"]),
        V("3.76", lambda: _us_penalty()["elastic"]["ratio_to_measured"]),
    ), slow=True),
    Row("fem-newton-uniaxial", "fem", "Newton, cap step (not in the thesis)", (
        V("74", lambda: sum(s["iterations"] for s in cli("fem", "uniaxial-strain")["newton"])),
        V("20", lambda: len(cli("fem", "uniaxial-strain")["newton"])),
        V("17", lambda: cli("fem", "uniaxial-strain")["newton"][0]["iterations"]),
        V("3", lambda: max(s["iterations"] for s in cli("fem", "uniaxial-strain")["newton"][1:])),
        V("3", lambda: min(s["iterations"] for s in cli("fem", "uniaxial-strain")["newton"][1:])),
    )),
    # ------------------------------------------------------------ FEM mobilization
    Row("mobilization-fem-cap", "fem-mobilization", "FEM (cap) sigma_load, support", (
        V("0.027096", lambda: cap_fem_mobilize()["sigma_load"]),
        V("0.016264", lambda: cap_fem_mobilize("0.006MPa")["sigma_load"]),
        V("0.0054191", lambda: cap_fem_mobilize("0.002MPa")["sigma_load"]),
        V("0.699", lambda: cap_fem_mobilize()["sigma_load"] / janssen_mobilize()["sigma_load"]),
    ), slow=True),
    Row("mobilization-fem-elastic", "fem-mobilization", "FEM (elastic) sigma_load, same supports", (
        V("0.040417", lambda: elastic_fem_mobilize()["sigma_load"]),
        V("0.024250", lambda: elastic_fem_mobilize("0.006MPa")["sigma_load"]),
        V("0.0080834", lambda: elastic_fem_mobilize("0.002MPa")["sigma_load"]),
        V("1.042", lambda: elastic_fem_mobilize()["sigma_load"]
          / janssen_mobilize()["sigma_load"]),
    ), slow=True),
    Row("mobilization-fem-linear-cap", "fem-mobilization", "linear in the support stress", (
        V("0.6002", lambda: cap_fem_mobilize("0.006MPa")["sigma_load"]
          / cap_fem_mobilize()["sigma_load"]),
    ), slow=True, physics=_linear_in_support),
    Row("mobilization-fem-linear-elastic", "fem-mobilization", "linear in the support stress", (
        V("0.2000", lambda: elastic_fem_mobilize("0.002MPa")["sigma_load"]
          / elastic_fem_mobilize()["sigma_load"]),
        V("0.6000", lambda: elastic_fem_mobilize("0.006MPa")["sigma_load"]
          / elastic_fem_mobilize()["sigma_load"]),
    ), slow=True),
    Row("mobilization-fem-linear-cap-0.002", "fem-mobilization", "linear in the support stress", (
        V("0.2000", lambda: cap_fem_mobilize("0.002MPa")["sigma_load"]
          / cap_fem_mobilize()["sigma_load"]),
    ), slow=True),
    Row("mobilization-fem-force-control", "fem-mobilization", "force-controlled variant", (
        V("0.040549", lambda: elastic_force_controlled()["sigma_load"]),
        V("0.33", lambda: 100 * (elastic_force_controlled()["sigma_load"]
                                 / elastic_fem_mobilize()["sigma_load"] - 1)),
        V("0.027153", lambda: cap_force_controlled()["sigma_load"]),
        V("0.21", lambda: 100 * (cap_force_controlled()["sigma_load"]
                                 / cap_fem_mobilize()["sigma_load"] - 1)),
    ), slow=True, physics=_force_controlled_bracket),
    Row("mobilization-fem-force-balance", "fem-mobilization", "force balance at the mobilization", (
        V("8e-13", lambda: cap_fem_mobilize()["force_balance_error"], "bound"),
        V("2e-16", lambda: elastic_fem_mobilize()["force_balance_error"], "bound"),
    ), slow=True),
    Row("mobilization-fb-vs-elastic-fem", "fem-mobilization",
        "mobilization with the Fourier-Bessel K(z)", (
            V("0.040417", lambda: elastic_fem_mobilize()["sigma_load"]),
            V("0.12", lambda: 100 * (1 - cli("mobilize", "--method", "fourier-bessel")[
                "sigma_load"] / elastic_fem_mobilize()["sigma_load"])),
        ), slow=True),
    Row("mobilization-gap-held", "fem-mobilization",
        "experiments over the models: held column", (
            V("0.11894", lambda: _held_k0_nc()["sigma_load"]),
            V("0.11827", lambda: _held_k0_nc()["slice_history"]["sigma_load"]),
            V("3.07", lambda: _held_k0_nc()["sigma_load"]
              / janssen_mobilize()["sigma_load"]),
        ), physics=_held_column_closed_form),
    Row("mobilization-gap-dilation", "fem-mobilization",
        "experiments over the models: dilating wall", (
            V("0.13144", lambda: janssen_mobilize(*DILATING_005)["sigma_load"]),
            V("3.39", lambda: janssen_mobilize(*DILATING_005)["sigma_load"]
              / janssen_mobilize()["sigma_load"]),
        ), physics=_dilating_janssen_closed_form),
    # ------------------------------------------------------------------- studies
    Row("study-same-day-scatter", "studies", "same-day scatter of the mobilization force", (
        V("33.5", lambda: 100 * _scatter()["summary"]["force"]["cov"]),
        V("6.1", lambda: _scatter()["summary"]["force"]["max_over_min"]),
        V("256", lambda: _scatter()["summary"]["force"]["n"]),
    ), slow=True, physics=_cov_is_std_over_mean),
    Row("study-spring-force", "studies", "reliability-based spring force, P = 95 %", (
        V("294", lambda: _scatter()["spring_force"]["value"]),
        V("263", lambda: _scatter()["spring_force"]["ci_low"]),
        V("325", lambda: _scatter()["spring_force"]["ci_high"]),
        V("171", lambda: janssen_mobilize()["force"]),
    ), slow=True),
    Row("study-between-day-scatter", "studies", "between-day scatter (thesis: up to 150 %)", (
        V("64", lambda: 100 * _humidity()["summary"]["force"]["cov"]),
        V("18", lambda: _humidity()["summary"]["force"]["max_over_min"]),
        V("64", lambda: _humidity()["summary"]["force"]["n"]),
    ), slow=True),
    Row("study-sobol", "studies", "Sobol' indices of the force", (
        V("0.72", lambda: _sobol()["loading.support"]["S1"]),
        V("0.73", lambda: _sobol()["loading.support"]["ST"]),
        V("0.23", lambda: _sobol()["wall.mu"]["S1"]),
        V("0.24", lambda: _sobol()["wall.mu"]["ST"]),
        V("0.045", lambda: _sobol()["material.nu"]["S1"]),
        V("1280", lambda: len(study("sobol", "--samples", "256")["results"])),
    ), slow=True, physics=_sobol_indices_consistent),
    Row("study-sobol-nu-total", "studies", "Sobol' indices of the force", (
        V("0.055", lambda: _sobol()["material.nu"]["ST"]),
    ), slow=True),
)


def _dp_constants() -> tuple[float, float]:
    from granucol.constitutive import drucker_prager_constants

    return drucker_prager_constants(math.radians(37), 0)


def _dp_fit() -> dict[str, Any]:
    return fit("drucker-prager", "--phi", "37deg", "--cohesion", "0MPa")


def _cap_fit() -> dict[str, Any]:
    return fit("oedometer", str(DATA / "oedometer.csv"), "--calibrate-cap")


def _long() -> dict[str, Any]:
    return cli("fem", "long-column")["fourier_bessel"]


def _long_key(key: str, *options: str) -> float:
    return cli("fem", "long-column", *options)["fourier_bessel"][key]


def _us_penalty() -> dict[str, Any]:
    return cli("fem", "uniaxial-strain", "--contact", "penalty")


def _scatter() -> dict[str, Any]:
    return study("montecarlo", "--case", "alumina-pmma-scatter")


def _humidity() -> dict[str, Any]:
    return study("montecarlo", "--case", "alumina-pmma-humidity", "--samples", "64")


def _sobol() -> dict[str, Any]:
    return study("sobol", "--samples", "256")["sobol"]
