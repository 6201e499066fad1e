"""Newton-Raphson: quadratic convergence on a cap-model step, cut-back, failure handling."""

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import LinearElastic
from granucol.errors import ConvergenceError
from granucol.fem import (
    SLIP,
    Face,
    LoadPath,
    Problem,
    SolverOptions,
    WallContact,
    iter_solve,
    solve,
    structured_mesh,
)
from granucol.fem.problems import material_of, uniaxial_strain

CASE = load_case("alumina-pmma", {"mesh.nr": 4, "mesh.nz": 5})


def _rates(residuals, ref):
    """log-ratio exponents p_k with r_{k+1} ~ r_k^p (relative to the force scale)."""
    r = np.array(residuals[1:]) / ref
    r = r[r > 1e-13]
    return np.log(r[1:]) / np.log(r[:-1])


def test_quadratic_convergence_cap_step():
    """Cap model with wall friction: the consistent tangent gives rate 2 once the set is fixed.

    Steps 2-4 keep their wall status (all slipping) and converge quadratically,
    slip coupling (unsymmetric rows) included.
    """
    mesh = structured_mesh(37.5, 50.0, 4, 5)
    material = material_of(CASE, "cap")
    problem = Problem(mesh, material, wall=WallContact(0.36), top=Face.platen(0.5),
                      bottom=Face.support())  # fmt: skip
    res = solve(problem, LoadPath.steps(4))
    assert res.converged
    ref = max(abs(res.last.reactions["top"]), 1e-300)
    for step in res.steps[1:]:
        rates = _rates(step.residuals, ref)
        assert rates.size >= 1
        assert rates[-1] > 1.7, step.residuals  # quadratic in the last iterations
    regimes = material.regime(res.last.state.state)
    assert np.any(regimes == 2)  # the cap is active
    # the converged wall is Coulomb's: slipping nodes carry mu x their normal force
    st = res.last.state
    slip = st.status == SLIP
    assert slip.sum() >= 3
    np.testing.assert_allclose(np.abs(st.lam_t[slip]), 0.36 * st.lam_n[slip], rtol=1e-9)


def test_uniaxial_cap_with_friction_force_balance():
    setup = uniaxial_strain(CASE, model="cap", steps=5)
    res = solve(setup.problem, setup.path)
    assert res.converged
    mu = CASE.wall.mu
    tops = [s.reactions["top"] for s in res.steps]
    assert np.all(np.diff(tops) > 0)  # the platen force grows with its displacement
    for step in res.steps:
        r = step.reactions
        # the wall holds part of the load, at most mu x the wall normal force (Coulomb)
        assert 0 < r["wall_friction"] <= mu * r["wall_normal"] * (1 + 1e-9)
    el = solve(*(lambda s: (s.problem, s.path))(uniaxial_strain(CASE, model="elastic")))
    # the cap is far softer than elasticity at the same platen displacement (Fig 6.12)
    assert res.last.reactions["top"] < 0.5 * el.last.reactions["top"]


class _Fragile(LinearElastic):
    """Elastic, but refuses strain increments larger than a limit (forces cut-backs)."""

    def __init__(self, limit):
        super().__init__(15.0, 0.32)
        self.limit = limit

    def update(self, stress, state, dstrain, tangent="consistent"):
        if np.abs(dstrain).max() > self.limit:
            raise ConvergenceError("increment too large")  # a material may also refuse so
        return super().update(stress, state, dstrain, tangent)


def test_cutback_and_growth():
    mesh = structured_mesh(10.0, 10.0, 2, 2)
    problem = Problem(mesh, _Fragile(2.5e-3), wall=WallContact(0.0), top=Face.platen(0.1),
                      bottom=Face.support())  # fmt: skip
    logs = []
    res = solve(problem, LoadPath(dt=1.0, dt_min=1e-3), log=logs.append)
    assert res.converged
    assert res.last.t == pytest.approx(1.0)
    assert sum(s.cutbacks for s in res.steps) >= 1 and logs
    np.testing.assert_allclose(res.last.state.stress[:, 1], -LinearElastic(15.0, 0.32).M * 0.01)


def test_failure_below_minimum_step_keeps_converged_steps():
    mesh = structured_mesh(10.0, 10.0, 2, 2)
    problem = Problem(mesh, _Fragile(1e-9), wall=WallContact(0.0), top=Face.platen(0.1),
                      bottom=Face.support())  # fmt: skip
    res = solve(problem, LoadPath(dt=0.5, dt_min=0.1))
    assert not res.converged
    assert "minimum increment" in res.message
    with pytest.raises(ConvergenceError):
        res.raise_if_failed()
    with pytest.raises(ConvergenceError):
        list(iter_solve(problem, LoadPath(dt=0.5, dt_min=0.1)))


def test_generator_lets_a_driver_stop():
    mesh = structured_mesh(10.0, 10.0, 2, 2)
    problem = Problem(mesh, LinearElastic(15.0, 0.32), wall=WallContact(0.3),
                      top=Face.traction(0.1), bottom=Face.support())  # fmt: skip
    seen = []
    res = solve(
        problem, LoadPath.steps(5), on_step=lambda s: seen.append(s.t) or s.t >= 0.4 - 1e-12
    )
    assert len(res.steps) == 2 and res.converged
    steps = list(iter_solve(problem, LoadPath.steps(5), options=SolverOptions(rtol=1e-12)))
    assert [s.step for s in steps] == [1, 2, 3, 4, 5]
    np.testing.assert_allclose([s.t for s in steps], [0.2, 0.4, 0.6, 0.8, 1.0])


def test_numerical_tangent_matches_material_tangent():
    """Finite differences of the update reproduce the cap's algorithmic tangent: same answer,
    same quadratic convergence."""
    setup = uniaxial_strain(CASE, model="cap", steps=3)
    a = solve(setup.problem, setup.path)
    b = solve(setup.problem, setup.path, options=SolverOptions(tangent="numerical"))
    assert a.converged and b.converged
    np.testing.assert_allclose(b.last.state.stress, a.last.state.stress, rtol=1e-7, atol=1e-12)
    assert [s.iterations for s in b.steps] == pytest.approx([s.iterations for s in a.steps], abs=1)


def _mobilization_like(nr=6, nz=10, X0=0.0, cohesion=0.0):
    """The FE mobilization test in small (thesis 6.3.2b): constant support stress at the
    bottom applied at once to the stress-free column, the top platen pushed down, exact
    Coulomb wall, cap with the cap at the origin (X0 = 0, c = 0: no elastic domain)."""
    case = load_case("alumina-pmma", {"material.cap.X0": X0, "material.cohesion": cohesion})
    mesh = structured_mesh(case.column.radius, case.column.length, nr, nz)
    return Problem(mesh, material_of(case, "cap"), wall=WallContact(case.wall.mu),
                   top=Face.platen(1.0), bottom=Face.traction(case.loading.support, ramp=False),
                   )  # fmt: skip


@pytest.mark.parametrize(("X0", "cohesion"), [(0.0, 0.0), (0.03, 0.0), (0.0, 1e-3)])
def test_cap_mobilization_steps_converge_in_few_iterations(X0, cohesion):
    """Regression: the cap took 12-16 linearly converging iterations per increment, needed
    increments below 2.5e-3 mm and failed the first increment for X0 = 0.03 or c > 0. Causes:
    the elastic tangent at the zero increment of every first iteration (the cap's hardening is
    ~30x softer) and a line search switched off whenever the contact set changed. Now the
    unramped support is carried in the first increment without a cut-back and 0.05 mm platen
    increments converge in a few iterations, quadratically at the end."""
    problem = _mobilization_like(X0=X0, cohesion=cohesion)
    steps = list(iter_solve(problem, LoadPath(t_end=0.15, dt=0.05, dt_min=1e-3)))
    assert steps[0].cutbacks == 0  # the support at once, from the stress-free state
    assert sum(s.cutbacks for s in steps) <= 1
    assert steps[-1].t == pytest.approx(0.15)
    wz = 2 * problem.mesh.wall_nodes + 1
    prev_uz = np.zeros(wz.size)  # the stress-free start
    for step in steps:
        assert step.iterations <= 25, step.residuals  # was: no convergence (cut-backs, failure)
        st = step.state
        slip = st.status == SLIP
        np.testing.assert_allclose(np.abs(st.lam_t[slip]), 0.36 * st.lam_n[slip], rtol=1e-9)
        ds = st.u[wz] - prev_uz
        assert np.all(st.lam_t[slip] * ds[slip] <= 0)  # friction opposes the slip
        prev_uz = st.u[wz]
        ref = max(abs(step.reactions["top"]), 1e-300)
        r = np.array(step.residuals) / ref
        assert r[-1] <= max(r[-2] ** 1.5, 1e-12), step.residuals  # superlinear at the end
