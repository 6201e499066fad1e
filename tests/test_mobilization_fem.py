"""FE mobilization (thesis 6.3.2b): onset detection, both controls, physics of the result."""

import json
import math

import numpy as np
import pytest

from granucol import mobilization
from granucol.cases import load_case
from granucol.fem import Face, LoadPath, Problem, WallContact, solve
from granucol.fem.problems import material_of, mesh_from_case

COARSE = {"mesh.nr": 8, "mesh.nz": 16, "material.model": "elastic"}


def _case(**over):
    return load_case().with_overrides({**COARSE, **over})


def _assert_coulomb_wall(r, mu=0.36):
    """At the onset the free wall slips at the Coulomb limit, resisting the push."""
    slipping = np.array(r.wall["status"]) == "slip"
    assert slipping.sum() >= len(slipping) - 2  # corners held by faces excepted
    tau, sigma_r = np.asarray(r.wall["tau"]), np.asarray(r.wall["sigma_r"])
    sign = 1.0 if r.direction == "down" else -1.0
    np.testing.assert_allclose(tau[slipping], sign * mu * sigma_r[slipping], rtol=1e-8)


@pytest.fixture(scope="module")
def reference():
    return mobilization.fem_mobilization(_case())


def test_displacement_and_force_control_agree(reference):
    by_force = mobilization.fem_mobilization(_case(), control="force")
    # rigid platen (uniform u_z) vs uniform top traction: the same up to the top condition
    assert by_force.sigma_load == pytest.approx(reference.sigma_load, rel=1e-2)
    # beyond the force-controlled onset there is no equilibrium: a top stress 1 % above it
    # cannot be carried, while the onset itself was
    case = _case()
    mesh = mesh_from_case(case, case.column.length, mobilization.MOBILIZATION_MESH)
    problem = Problem(mesh, material_of(case), wall=WallContact(case.wall.mu),
                      top=Face.traction(1.0), bottom=Face.traction(case.loading.support,
                                                                   ramp=False))  # fmt: skip
    s = by_force.sigma_load
    below = solve(problem, LoadPath(t_end=s, dt=s / 4, dt_min=s / 400))
    above = solve(problem, LoadPath(t_end=1.01 * s, dt=1.01 * s / 4, dt_min=s / 400))
    assert below.converged and not above.converged


def test_onset_is_rigid_sliding_with_balanced_forces(reference):
    r = reference
    assert r.rigid_ratio >= mobilization.RIGID_RATIO
    # every free wall node slips at the Coulomb limit, friction resisting the downward motion
    wall = r.wall
    status = np.array(wall["status"])
    slipping = status == "slip"
    assert slipping.sum() >= len(status) - 2  # corners held by faces excepted
    ratio = np.asarray(wall["tau"])[slipping] / np.asarray(wall["sigma_r"])[slipping]
    np.testing.assert_allclose(ratio, 0.36, rtol=1e-8)
    # the loaded-end force = support force + total wall friction (weightless)
    friction = float(np.sum(wall["friction_force"]))
    area = math.pi * 37.5**2
    assert r.force == pytest.approx(0.010 * area + friction, rel=1e-8)
    # the stress field over the loaded face carries sigma_load (nodal recovery, 2 pi r dr; the
    # rim of the rigid platen at the rough wall, a stress singularity, limits the agreement)
    surface = r.loading_surface
    radius = np.asarray(surface["r"])
    mean = np.trapezoid(np.asarray(surface["sigma_z"]) * 2 * np.pi * radius, radius) / area
    assert mean == pytest.approx(r.sigma_load, rel=5e-2)


def test_fem_close_to_janssen_and_above_it(reference):
    # an elastic column on an exact Coulomb wall carries sigma_r / sigma_z above nu/(1-nu)
    # near the wall, so it needs a little more force than Janssen with K = nu/(1-nu)
    janssen = mobilization.janssen_mobilization(_case())["sigma_load"]
    assert 1.0 < reference.sigma_load / janssen < 1.10


def test_linear_in_the_support_stress(reference):
    low = mobilization.fem_mobilization(_case(**{"loading.support": 0.002}))
    mid = mobilization.fem_mobilization(_case(**{"loading.support": 0.006}))
    # elasticity and Coulomb friction are positively homogeneous: sigma_load ~ sigma_sup
    assert low.sigma_load / reference.sigma_load == pytest.approx(0.2, rel=2e-3)
    assert mid.sigma_load / reference.sigma_load == pytest.approx(0.6, rel=2e-3)


def test_exponential_in_the_column_length():
    values = [mobilization.fem_mobilization(_case(**{"column.length": f"{x} mm",
                                                     "mesh.nz": int(x / 150 * 16)}))
              for x in (75, 150, 225)]
    logs = np.log([v.sigma_load for v in values])
    slopes = np.diff(logs) / 75.0
    # log sigma_load linear in L (Fig 6.21) within 5 %, slope near Janssen's 2 mu K / R
    assert slopes[1] == pytest.approx(slopes[0], rel=0.05)
    assert np.mean(slopes) == pytest.approx(2 * 0.36 * 0.32 / 0.68 / 37.5, rel=0.15)


def test_upside_down_weightless_equals_pushed_down(reference):
    up = mobilization.fem_mobilization(_case(**{"loading.direction": "up"}))
    assert up.sigma_load == pytest.approx(reference.sigma_load, rel=1e-6)


def test_upside_down_with_weight_needs_more_force(reference):
    up = mobilization.fem_mobilization(_case(**{"loading.direction": "up",
                                                "material.unit_weight": "0.69 g/cm^3"}))
    assert up.sigma_load > reference.sigma_load
    # pushed up, the wall holds the column down: tau < 0 on every slipping node, at mu sigma_r
    slipping = np.array(up.wall["status"]) == "slip"
    tau, sigma_r = np.asarray(up.wall["tau"]), np.asarray(up.wall["sigma_r"])
    np.testing.assert_allclose(tau[slipping], -0.36 * sigma_r[slipping], rtol=1e-8)
    janssen_up = mobilization.janssen_mobilization(
        _case(**{"loading.direction": "up", "material.unit_weight": "0.69 g/cm^3"}))
    dry = mobilization.janssen_mobilization(_case())
    # the weight adds about as much as Janssen says it does
    assert up.sigma_load - reference.sigma_load == pytest.approx(
        janssen_up["sigma_load"] - dry["sigma_load"], rel=0.15)


def test_mobilize_cli_both(cli, tmp_path):
    args = ["mobilize", "--method", "both", "--json", "--out", str(tmp_path)]
    for key, value in COARSE.items():
        args += ["--set", f"{key}={value}"]
    code, out, err = cli(*args)
    assert code == 0, err
    data = json.loads(out)
    fem = data["fem"]
    assert {"method", "sigma_load", "force", "support", "length", "force_balance_error",
            "curve", "wall_slip_fraction"} <= set(fem)
    assert set(fem["curve"]) >= {"top_displacement", "top_force", "bottom_displacement"}
    assert data["janssen"]["method"] == "janssen"
    names = {p.name for p in tmp_path.iterdir()}
    assert {"fig6_18_loading_surface.png", "fig6_19_wall_shear.png",
            "fig4_16_load_displacement.png", "mobilization_fem_curve.csv"} <= names


@pytest.mark.parametrize("args,field", [
    (["--control", "magic"], "--control"), (["--contact", "glue"], "--contact"),
    (["--tolerance", "0.5"], "--tolerance"), (["--set", "mesh.nr=0"], "mesh.nr"),
])
def test_mobilize_fem_bad_input(cli, args, field):
    code, out, err = cli("mobilize", "--method", "fem", *args, "--json")
    assert code == 2 and out == "" and field in err and len(err.strip().splitlines()) == 1


def test_mobilize_study_writes_netcdf_and_plots(cli, tmp_path):
    import xarray as xr

    args = ["mobilize", "study", "--method", "fem", "--scheduler", "inline",
            "--vary", "loading.support=0.002,0.010", "--out", str(tmp_path), "--json"]
    for key, value in COARSE.items():
        args += ["--set", f"{key}={value}"]
    code, out, err = cli(*args)
    assert code == 0, err
    data = json.loads(out)
    rows = data["results"]
    assert [r["loading.support"] for r in rows] == [0.002, 0.01]
    # linear in the support (Fig 6.20) and next to Janssen
    assert rows[0]["sigma_load"] / rows[1]["sigma_load"] == pytest.approx(0.2, rel=2e-3)
    assert all(1.0 < r["sigma_load"] / r["sigma_load_janssen"] < 1.1 for r in rows)
    with xr.open_dataset(data["dataset"], engine="h5netcdf") as ds:
        assert "sigma_load_janssen" in ds and ds["sigma_load"].size == 2
    assert (tmp_path / "mobilization_study_loading_support.png").exists()


def test_fourier_bessel_k_profile_reproduces_the_elastic_fem(reference):
    # two independent routes to the elastic column on a Coulomb wall: the exact series with
    # the K(z) improvement (chapter 3) in the slice equation, and the FE contact solution
    fb = mobilization.fourier_bessel_mobilization(_case())
    assert fb["sigma_load"] == pytest.approx(reference.sigma_load, rel=1e-2)


@pytest.mark.parametrize("model", ["cap", "drucker-prager"])
def test_plastic_mobilization_is_linear_in_the_support_and_balanced(model):
    over = {"material.model": model, "mesh.nr": 6, "mesh.nz": 10}
    high = mobilization.fem_mobilization(_case(**over))
    low = mobilization.fem_mobilization(_case(**{**over, "loading.support": 0.002}))
    # cohesionless cone with the cap at the origin: no stress scale, so positively homogeneous
    assert low.sigma_load / high.sigma_load == pytest.approx(0.2, rel=5e-3)
    assert high.rigid_ratio >= mobilization.RIGID_RATIO
    _assert_coulomb_wall(high)
    janssen = mobilization.janssen_mobilization(_case(**over))["sigma_load"]
    if model == "cap":
        # the associated cap has K0 ~ 0.33 < nu/(1-nu): less wall pressure, less friction
        assert 0.5 < high.sigma_load / janssen < 0.9
    else:
        # the cone is not reached at these stresses: Drucker-Prager behaves elastically
        elastic = mobilization.fem_mobilization(_case(**{**over, "material.model": "elastic"}))
        assert high.sigma_load == pytest.approx(elastic.sigma_load, rel=1e-6)


# ------------------------------------------------------------------ convergence over a grid
GRID_SUPPORTS = (0.002, 0.004, 0.008, 0.010, 0.012)  # MPa
GRID_LENGTHS = (75.0, 125.0, 175.0, 225.0, 250.0)  # mm


def _grid(model, mesh):
    sigma = np.empty((len(GRID_SUPPORTS), len(GRID_LENGTHS)))
    for i, s in enumerate(GRID_SUPPORTS):
        for j, length in enumerate(GRID_LENGTHS):
            case = load_case().with_overrides({"loading.support": s, "column.length": length,
                                               "mesh.nr": mesh[0], "mesh.nz": mesh[1],
                                               "material.model": model})  # fmt: skip
            r = mobilization.fem_mobilization(case)  # raises if it does not converge
            assert r.rigid_ratio >= mobilization.RIGID_RATIO
            assert r.force > s * math.pi * case.column.radius**2  # the wall holds back
            sigma[i, j] = r.sigma_load
    # more support, or a longer column, needs more force to mobilize
    assert np.all(np.diff(sigma, axis=0) > 0), sigma
    assert np.all(np.diff(sigma, axis=1) > 0), sigma
    return sigma


@pytest.mark.parametrize("model", ["elastic", "cap"])
def test_every_point_of_a_support_length_grid_converges_coarse(model):
    sigma = _grid(model, (6, 8))
    if model == "elastic":  # positively homogeneous: linear in the support stress
        per_support = sigma / np.asarray(GRID_SUPPORTS)[:, None]
        np.testing.assert_allclose(per_support, np.broadcast_to(per_support[0], sigma.shape),
                                   rtol=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["elastic", "cap"])
def test_every_point_of_a_support_length_grid_converges_full_mesh(model):
    _grid(model, mobilization.MOBILIZATION_MESH)


@pytest.mark.parametrize("support_first", [True, False])
def test_first_increment_that_must_reverse_a_slip_converges(support_first, monkeypatch):
    """0.010 MPa on a 225 mm cap column with the 75 radial elements of the reference mesh.

    Without the support stage (its fallback path, forced here) the whole support stress acts
    in the first increment, so a cut-back does not make it easier; its first converged state
    slips along its own friction force near the top and needs a second Newton pass after the
    reversal (``SolverOptions.rescue_iterations``). It used to end in exit 3. With the
    support stage (the default) that increment does not arise.
    """
    if not support_first:
        from granucol.mobilization.fem import MobilizationRun

        monkeypatch.setattr(MobilizationRun, "supported_start",
                            lambda run: run.system.initial_state())
    case = load_case().with_overrides({"loading.support": 0.010, "column.length": 225.0,
                                       "mesh.nr": 75, "mesh.nz": 4})  # fmt: skip
    r = mobilization.fem_mobilization(case)
    assert r.rigid_ratio >= mobilization.RIGID_RATIO
    _assert_coulomb_wall(r)
    janssen = mobilization.janssen_mobilization(case)["sigma_load"]
    assert 0.010 < r.sigma_load < janssen  # the cap carries less than Janssen's K (docs)
