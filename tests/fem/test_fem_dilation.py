"""The dilating wall (granucol.fem.dilation): closed forms, tangent, Newton rate, plain path.

A closed wall node's constraint is u_r = -g_dil, g_dil = min(tan(psi) kappa, Delta r), kappa
the node's sliding along the wall. A column translated rigidly along a frictionless wall is
pushed in uniformly by g_dil: u_r = -g_dil r / R is exact in the bilinear elements, so the
wall pressure is the elastic cylinder's closed form to round-off.
"""

import dataclasses
import math

import numpy as np
import pytest

from granucol.constitutive import LinearElastic
from granucol.fem import (
    SLIP,
    Face,
    LoadPath,
    Problem,
    SolverOptions,
    System,
    WallContact,
    solve,
    structured_mesh,
)
from granucol.fem import dilation as dil
from granucol.fem.contact import WallSet
from granucol.janssen import cylinder_stress_rise, icp_stress_rise

E, NU = 15.0, 0.32
MAT = LinearElastic(E, NU)
LAM, G = E * NU / ((1 + NU) * (1 - 2 * NU)), E / (2 * (1 + NU))


def _wall_pressure(system, state):
    return state.lam_n / system.wall_area


def test_rigid_translation_between_platens_closes_the_cylinder_by_g_dil():
    """eps_z = 0 (both faces moved by d): sigma_r = 2 (lambda + G) g_dil / R at every step,
    before the limit (g_dil = tan(psi) d) and after it (Delta r)."""
    R, psi, dr = 10.0, 15.0, 0.02
    d = 2 * dr / math.tan(math.radians(psi))  # twice the slide that saturates the layer
    mesh = structured_mesh(R, 4.0, 3, 2)
    wall = WallContact(0.0, dilation_angle=psi, dilation_limit=dr)
    problem = Problem(mesh, MAT, wall=wall, top=Face.platen(d), bottom=Face.platen(-d))
    system = System(problem)
    result = solve(problem, LoadPath.steps(4), system=system)
    assert result.converged, result.message
    r = mesh.nodes[:, 0]
    for step in result.steps:
        g = min(math.tan(math.radians(psi)) * step.t * d, dr)
        st = step.state
        np.testing.assert_allclose(st.sliding, step.t * d, rtol=1e-12)
        np.testing.assert_allclose(st.u[0::2], -g * r / R, atol=1e-13)  # u_r = -g r / R
        expected = 2 * (LAM + G) * g / R
        assert expected == pytest.approx(cylinder_stress_rise(E, NU, R, g, axial="strain"))
        np.testing.assert_allclose(_wall_pressure(system, st), expected, rtol=1e-11)
        np.testing.assert_allclose(st.stress[:, 1], -2 * LAM * g / R, rtol=1e-10)  # sigma_z
    # the closed form is 1 / (1 - 2 nu) times the ICP cavity's 2 G Delta r / R
    assert cylinder_stress_rise(E, NU, R, dr, axial="strain") == pytest.approx(
        icp_stress_rise(E, NU, R, dr) / (1 - 2 * NU), rel=1e-14
    )


def test_free_column_on_a_platen_closes_by_delta_r_at_unchanged_axial_stress():
    """sigma_z = 0 (top free, the bottom platen moves it along the wall past the limit):
    sigma_r = E Delta r / ((1 - nu) R), the slice model's Delta sigma_r at a given sigma_z,
    (1 + nu) / (1 - nu) times the ICP expression 4 G Delta r / D."""
    R, psi, dr = 10.0, 20.0, 0.01
    mesh = structured_mesh(R, 6.0, 3, 3)
    wall = WallContact(0.0, dilation_angle=psi, dilation_limit=dr)
    problem = Problem(mesh, MAT, wall=wall, top=Face.free(), bottom=Face.platen(-0.5))
    system = System(problem)
    result = solve(problem, LoadPath.steps(1), system=system)
    assert result.converged, result.message
    st = result.last.state
    expected = cylinder_stress_rise(E, NU, R, dr, axial="stress")
    assert expected == pytest.approx(E * dr / ((1 - NU) * R), rel=1e-14)
    np.testing.assert_allclose(_wall_pressure(system, st), expected, rtol=1e-10)
    np.testing.assert_allclose(st.stress[:, 1], 0.0, atol=1e-12)
    ratio = expected / icp_stress_rise(E, NU, R, dr)
    assert ratio == pytest.approx((1 + NU) / (1 - NU), rel=1e-14)


def _mu(p):
    return 0.3 + 2.0 * np.asarray(p)


def test_newton_matrix_is_the_derivative_of_the_reduced_residual():
    """With u_r = -g_dil(u_z) eliminated on the slipping nodes, the Newton matrix on the
    free dofs (u_z column coupled to the u_r column) is the derivative of the residual of
    the free dofs, mu(p) included; without the coupling it is not."""
    mesh = structured_mesh(10.0, 12.0, 2, 4)
    wall = WallContact(_mu, dilation_angle=20.0, dilation_limit=0.008)
    system = System(Problem(mesh, MAT, wall=wall, top=Face.platen(0.05), bottom=Face.support()))
    law, start, t = system.contact, system.initial_state(), 0.5
    n = system.wall_nodes.size
    start.sliding = np.linspace(0.0, 0.03, n)  # upper nodes below the limit, the lowest at it
    wset = WallSet(np.full(n, SLIP), np.full(n, -1.0), np.zeros(n, np.int64))

    def constrained(u):
        mask = system.is_dirichlet.copy()
        target = system.dirichlet_target(u, t)
        law.constrain(mask, target, wset, start)
        return np.where(mask, target, u), mask

    rng = np.random.default_rng(3)
    u0 = rng.normal(scale=1e-3, size=system.n_dofs)
    u0[system.wz] = np.linspace(0.004, 0.001, n)  # slipping down, the friction up (sigma -1)
    u0, mask = constrained(u0)
    free = ~mask
    slope = law.dilation(u0[system.wz], wset, start)[1]
    coupled = dil.coupled(system.dofs, wset)
    assert np.count_nonzero(slope[coupled]) >= 2 and np.any(slope[coupled] == 0.0)

    def residual(v):
        u = u0.copy()
        u[free] = v
        u, _ = constrained(u)
        return law.residual(u, system.evaluate(u, start, t).g, wset, start)[0][free]

    ev = system.evaluate(u0, start, t)
    d = rng.normal(size=int(free.sum()))
    h = 1e-7
    fd = (residual(u0[free] + h * d) - residual(u0[free] - h * d)) / (2 * h)
    K = system.asm.stiffness(ev.tangent)
    law.add_tangent(K.data, u0, ev.g, wset, start)
    jd = K.toarray()[np.ix_(free, free)] @ d
    np.testing.assert_allclose(jd, fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())
    plain = system.asm.stiffness(ev.tangent)  # the slip rows' combination alone
    dataclasses.replace(law, wall=WallContact(_mu)).add_tangent(plain.data, u0, ev.g, wset,
                                                                start)  # fmt: skip
    missing = np.abs(plain.toarray()[np.ix_(free, free)] @ d - fd).max()
    assert missing > 1e-3 * np.abs(fd).max()
    # the step completes u_r by -g' du_z on the coupled nodes, nothing elsewhere
    du = rng.normal(size=system.n_dofs)
    done = law.complete_step(du, u0, wset, start)
    np.testing.assert_array_equal(np.delete(done, system.wr), np.delete(du, system.wr))
    np.testing.assert_allclose(done[system.wr], du[system.wr] - slope * coupled * du[system.wz],
                               rtol=1e-15)  # fmt: skip


def _push(couple: bool):
    mesh = structured_mesh(10.0, 40.0, 4, 16)
    wall = WallContact(lambda p: 0.3 + 20.0 * np.asarray(p), dilation_angle=20.0,
                       dilation_limit=0.05)  # fmt: skip
    problem = Problem(mesh, MAT, wall=wall, top=Face.platen(0.2),
                      bottom=Face.traction(0.01, ramp=False))  # fmt: skip
    system = System(problem)
    system.increment_log = []
    opts = SolverOptions(max_iterations=40, rescue_iterations=0)
    if couple:
        return solve(problem, LoadPath.steps(4, dt_min=1e-3), opts, system=system), system
    saved = dil.couple_columns, dil.complete_step
    dil.couple_columns = lambda *a: None
    dil.complete_step = lambda du, dofs, slope: du
    try:
        return solve(problem, LoadPath.steps(4, dt_min=1e-3), opts, system=system), system
    finally:
        dil.couple_columns, dil.complete_step = saved


def test_newton_converges_quadratically_with_the_dilation_in_the_tangent():
    """A platen push on a wall with mu(p) that dilates below its limit all along: with
    d g_dil / d u_z in the linearization the increments end in quadratic steps (measured
    15, 6, 4, 4 iterations); a tangent without it converges linearly (rate about 0.6) and
    the run stops at the minimum increment."""
    result, system = _push(couple=True)
    assert result.converged, result.message
    assert sum(s.iterations for s in result.steps) <= 32
    for log in system.increment_log[1:]:
        r = np.array(log.residuals) / log.force_scale
        quadratic = [r[k + 1] <= 2.0 * r[k] ** 2 for k in range(len(r) - 1)
                     if 1e-6 < r[k] < 1e-1 and r[k + 1] > 1e-14]  # fmt: skip
        assert any(quadratic), r
    last = result.last.state
    assert np.all(last.sliding[system.tangent_free] > 0)
    slid = math.tan(math.radians(20.0)) * last.sliding
    assert np.any(slid < 0.05)  # still dilating: the coupling was active
    plain, _ = _push(couple=False)
    assert not plain.converged


def test_no_dilation_is_the_plain_contact_law():
    """psi = 0 or Delta r = 0: no column slots, no coupling, the same numbers bit for bit."""
    mesh = structured_mesh(10.0, 40.0, 4, 16)

    def run(**dilation):
        wall = WallContact(0.3, **dilation)
        problem = Problem(mesh, MAT, wall=wall, top=Face.platen(0.2),
                          bottom=Face.traction(0.01, ramp=False))  # fmt: skip
        system = System(problem)
        assert system.contact.col_r.size == 0 and not wall.dilating
        return solve(problem, LoadPath.steps(3), system=system).last.state

    base = run()
    for dilation in ({"dilation_angle": 15.0}, {"dilation_limit": 0.02}):
        other = run(**dilation)
        np.testing.assert_array_equal(other.u, base.u)
        np.testing.assert_array_equal(other.lam_n, base.lam_n)
        np.testing.assert_array_equal(other.lam_t, base.lam_t)


def test_dilation_inputs_are_checked():
    with pytest.raises(ValueError, match="exact contact"):
        WallContact(0.3, method="penalty", dilation_angle=10.0, dilation_limit=0.01)
    with pytest.raises(ValueError, match="dilation_angle"):
        WallContact(0.3, dilation_angle=90.0, dilation_limit=0.01)
    with pytest.raises(ValueError, match="dilation_limit"):
        WallContact(0.3, dilation_angle=10.0, dilation_limit=-0.01)
    assert not WallContact(0.3, method="penalty", dilation_limit=0.01).dilating
