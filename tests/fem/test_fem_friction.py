"""Coulomb wall friction: force balance, Coulomb conditions, sliding, corner, ping-pong."""

import numpy as np
import pytest

from granucol.constitutive import LinearElastic
from granucol.fem import (
    OPEN,
    SLIP,
    STICK,
    Face,
    LoadPath,
    Problem,
    WallContact,
    solve,
    structured_mesh,
)
from granucol.fem.results import section_mean, wall_profile

MAT = LinearElastic(15.0, 0.32)
MU = 0.36


def _coulomb_ok(res, mu=MU, rtol=1e-7, start=None):
    """Every wall node satisfies Signorini + Coulomb at every step."""
    sysm = res.system
    prev = sysm.initial_state() if start is None else start
    for step in res.steps:
        st = step.state
        scale = max(np.abs(st.lam_n).max(), 1e-300)
        free = sysm.normal_free
        assert np.all(st.lam_n[free] >= -rtol * scale)
        assert np.all(st.u[sysm.wr][free] <= 1e-12)  # no penetration
        opened = st.status == OPEN
        assert np.all(st.lam_n[opened] == 0) and np.all(st.lam_t[opened] == 0)
        assert np.all(np.abs(st.lam_t) <= mu * np.maximum(st.lam_n, 0) + rtol * scale)
        slip = st.status == SLIP
        np.testing.assert_allclose(np.abs(st.lam_t[slip]), mu * st.lam_n[slip], rtol=rtol,
                                   atol=rtol * scale)  # fmt: skip
        # friction opposes the slip of the increment
        ds = st.u[sysm.wz] - prev.u[sysm.wz]
        assert np.all(st.lam_t[slip] * ds[slip] <= 1e-12 * scale * np.abs(ds).max())
        prev = st


@pytest.mark.parametrize("method", ["exact", "penalty"])
def test_force_balance_every_step_with_weight(method):
    mesh = structured_mesh(37.5, 150.0, 6, 30, grade_z=3.0, grade_r=2.0)
    problem = Problem(mesh, MAT, wall=WallContact(MU, method=method), top=Face.traction(0.1),
                      bottom=Face.support(), body_force=6.9e-6)  # fmt: skip
    res = solve(problem, LoadPath.steps(3))
    assert res.converged and len(res.steps) == 3
    for step in res.steps:
        # bookkeeping: the axial forces of the faces, the weight and the wall sum to zero (this
        # follows from Newton's stopping test; the other tests check physics instead)
        r = step.reactions
        lhs = r["top"] + r["weight"]
        np.testing.assert_allclose(lhs, r["bottom"] + r["wall_friction"], rtol=1e-8)
        assert r["wall_friction"] > 0  # the wall holds the column up
    if method == "exact":
        _coulomb_ok(res)


def test_janssen_like_decay_and_section_equilibrium():
    """d(pi R^2 mean sigma_z)/dz = -2 pi R tau_w: the slice balance of eq 2.6 in the FE field."""
    R = 37.5
    mesh = structured_mesh(R, 200.0, 8, 80)
    problem = Problem(mesh, MAT, wall=WallContact(MU), top=Face.traction(0.1, rough=True),
                      bottom=Face.support())  # fmt: skip
    res = solve(problem)
    step = res.last
    sec = section_mean(res.system, step.state.stress)
    wall = wall_profile(res.system, step)
    # force carried by the section at depth z = top force - wall friction above z
    friction_above = np.cumsum(wall["friction_force"])  # nodal forces, top first
    zc = 0.5 * (wall["z"][1:] + wall["z"][:-1])
    force_sec = np.interp(zc, sec["z"], sec["sigma_z_mean"]) * np.pi * R**2
    expected = step.reactions["top"] - friction_above[:-1]
    np.testing.assert_allclose(force_sec[5:-5], expected[5:-5], rtol=2e-3)
    # Janssen: decay close to exp(-2 mu K z / R) with K = nu / (1 - nu)
    K = MAT.nu / (1 - MAT.nu)
    z = sec["z"]
    sel = (z > 20) & (z < 150)
    janssen = 0.1 * np.exp(-2 * MU * K * z[sel] / R)
    np.testing.assert_allclose(sec["sigma_z_mean"][sel], janssen, rtol=0.05)
    # the wall slides down almost everywhere, friction = mu sigma_r there
    assert np.mean(step.state.status == SLIP) > 0.9
    _coulomb_ok(res)


@pytest.mark.parametrize("rough", [False, True])
def test_sliding_block_force_equals_mu_times_normal_force(rough):
    """No bottom support: the column slides at exactly F = mu N (the platen corner included).

    The column is pressed into the tube (initial radial stress -p0, in equilibrium
    with free ends), then pushed down by the platen.
    """
    mesh = structured_mesh(37.5, 20.0, 6, 6)
    p0 = 0.01
    n_qp = mesh.n_elements * mesh.rule.order**2
    s0 = np.zeros((n_qp, 4))
    s0[:, 0] = s0[:, 2] = -p0
    problem = Problem(mesh, MAT, wall=WallContact(MU), top=Face.platen(0.2, rough=rough),
                      bottom=Face.free(), initial_stress=s0)  # fmt: skip
    res = solve(problem, LoadPath.steps(2))
    assert res.converged
    for step in res.steps:
        st, r = step.state, step.reactions
        closed = st.lam_n > 0
        assert np.all(st.status[closed] == SLIP)
        np.testing.assert_allclose(r["top"], MU * r["wall_normal"], rtol=1e-10)
        np.testing.assert_allclose(r["top"], r["wall_friction"], rtol=1e-10)
        assert r["bottom"] == 0.0
        assert r["wall_normal"] > 0.5 * p0 * 2 * np.pi * 37.5 * 20.0
    _coulomb_ok(res)


def test_mu_of_pressure():
    """mu(p) friction: slipping nodes carry mu(p) * lambda_n, force balance holds."""

    def mu(p):
        return 0.3 + 2.0 * np.asarray(p)

    mesh = structured_mesh(37.5, 60.0, 5, 20)
    problem = Problem(mesh, MAT, wall=WallContact(mu), top=Face.traction(0.1, rough=True),
                      bottom=Face.support())  # fmt: skip
    res = solve(problem)
    st = res.last.state
    p = st.lam_n / res.system.wall_area
    slip = st.status == SLIP
    assert slip.sum() > 10
    np.testing.assert_allclose(np.abs(st.lam_t[slip]), mu(p[slip]) * st.lam_n[slip], rtol=1e-9)
    stick = st.status == STICK
    assert np.all(np.abs(st.lam_t[stick]) <= mu(p[stick]) * st.lam_n[stick] * (1 + 1e-9))


def test_stick_zone_near_support_and_no_ping_pong():
    """Near the fixed bottom the wall sticks; the active set settles in a few iterations."""
    mesh = structured_mesh(37.5, 60.0, 6, 24)
    problem = Problem(mesh, MAT, wall=WallContact(1.5), top=Face.traction(0.1),
                      bottom=Face.support(rough=True))  # fmt: skip
    res = solve(problem, LoadPath.steps(4))
    assert res.converged
    for step in res.steps:
        assert step.iterations <= 12
    st = res.last.state
    assert np.any(st.status == STICK) and np.any(st.status == SLIP)
    _coulomb_ok(res, mu=1.5)


def test_separation_allowed():
    """Pulling the wall-side free: an axial tension on top opens the contact (no sticking)."""
    mesh = structured_mesh(10.0, 10.0, 3, 3)
    problem = Problem(mesh, MAT, wall=WallContact(MU), top=Face.platen(-0.05),
                      bottom=Face.support())  # fmt: skip
    res = solve(problem)
    assert res.converged
    st = res.last.state
    assert np.all(st.status[res.system.normal_free] == OPEN)
    assert np.all(st.lam_n == 0)
    assert np.all(st.u[res.system.wr] < 0)  # Poisson contraction away from the wall


def test_exact_and_penalty_agree():
    mesh = structured_mesh(37.5, 100.0, 5, 25)
    out = {}
    for method in ("exact", "penalty"):
        problem = Problem(mesh, MAT, wall=WallContact(MU, method=method, penalty=1e4),
                          top=Face.traction(0.1), bottom=Face.support())  # fmt: skip
        out[method] = solve(problem).last.reactions
    np.testing.assert_allclose(out["penalty"]["wall_friction"], out["exact"]["wall_friction"],
                               rtol=1e-3)  # fmt: skip


def test_contact_scaling_is_unit_consistent():
    """The active-set predictors use c = stiffness of the wall dofs: a 1e4 stiffer material
    pushed 1e4 times less gives the same stresses, statuses and iteration counts."""
    mesh = structured_mesh(37.5, 50.0, 5, 8)
    out = []
    for scale in (1.0, 1e4):
        problem = Problem(
            mesh,
            LinearElastic(15.0 * scale, 0.32),
            wall=WallContact(MU),
            top=Face.platen(0.5 / scale, rough=True),
            bottom=Face.support(),
        )
        out.append(solve(problem, LoadPath.steps(2)))
    a, b = out
    np.testing.assert_allclose(b.last.state.stress, a.last.state.stress, rtol=1e-8, atol=1e-14)
    np.testing.assert_array_equal(b.last.state.status, a.last.state.status)
    assert [s.iterations for s in a.steps] == [s.iterations for s in b.steps]


def test_sliding_detector():
    from granucol.fem.results import sliding

    mesh = structured_mesh(37.5, 20.0, 4, 4)
    n_qp = mesh.n_elements * 4
    s0 = np.zeros((n_qp, 4))
    s0[:, 0] = s0[:, 2] = -0.01
    free = Problem(mesh, MAT, wall=WallContact(MU), top=Face.platen(0.1), bottom=Face.free(),
                   initial_stress=s0)  # fmt: skip
    res = solve(free)
    assert sliding(res.system, res.last)
    held = Problem(mesh, MAT, wall=WallContact(MU), top=Face.traction(0.1),
                   bottom=Face.support(rough=True))  # fmt: skip
    res = solve(held)
    assert not sliding(res.system, res.last)


def test_slip_reversal_on_unloading():
    """Load, then unload to half: near the top the column springs back up, the wall slip
    reverses there (friction now acts downwards) and the rest sticks."""
    mesh = structured_mesh(37.5, 80.0, 5, 20)
    wall = WallContact(MU)
    loaded = Problem(mesh, MAT, wall=wall, top=Face.traction(0.1), bottom=Face.support())
    first = solve(loaded)
    unload = Problem(mesh, MAT, wall=wall, top=Face.traction(0.05, ramp=False),
                     bottom=Face.support())  # fmt: skip
    start = first.last.state
    second = solve(unload, LoadPath(t_end=start.t + 1.0, dt=1.0), start=start)
    assert second.converged
    st = second.last.state
    ds = st.u[second.system.wz] - start.u[second.system.wz]
    up = (st.status == SLIP) & (ds < 0)
    assert up.sum() >= 2  # reversed slip near the top
    assert np.all(st.lam_t[up] > 0)  # friction now pushes down
    assert np.any(st.status == STICK)
    _coulomb_ok(second, start=start)
    # the reversed friction locks stress in: the bottom keeps more than a fresh loading to the
    # same top stress would give it (half of the first loading's, elasticity + Coulomb being
    # positively homogeneous)
    assert second.last.reactions["bottom"] > 0.5 * first.last.reactions["bottom"] * 1.01


def test_pushed_from_below_with_a_weight_on_top():
    """The upside-down test of Fig 4.14: bottom platen up, constant load on top; at sliding
    the push equals the top load plus the full wall friction mu N (friction now downwards)."""
    from granucol.fem.results import sliding

    mesh = structured_mesh(37.5, 30.0, 6, 8)
    problem = Problem(mesh, MAT, wall=WallContact(MU), top=Face.traction(0.005, ramp=False),
                      bottom=Face.platen(0.3))  # fmt: skip
    res = solve(problem, LoadPath.steps(3))
    assert res.converged
    step = res.last
    r = step.reactions
    assert sliding(res.system, step)
    assert r["wall_friction"] < 0  # the wall holds the column down
    np.testing.assert_allclose(r["bottom"], r["top"] + MU * r["wall_normal"], rtol=1e-9)
    # the push never exceeds the Coulomb limit top + mu N (it reaches it in the first step)
    for s in res.steps:
        limit = s.reactions["top"] + MU * s.reactions["wall_normal"]
        assert s.reactions["bottom"] <= limit * (1 + 1e-9)
    _coulomb_ok(res)
