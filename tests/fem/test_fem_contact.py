"""The wall laws on their own: Signorini-Coulomb conditions, set changes, linearizations.

Each law is driven directly (no Newton loop) on a small elastic column, whose
out-of-balance force g = K u - f is linear in u, so the laws' Newton matrices
can be checked against finite differences of their residuals.
"""

import numpy as np
import pytest

from granucol.constitutive import LinearElastic
from granucol.fem import (
    OPEN,
    SLIP,
    STICK,
    ExactCoulomb,
    Face,
    PenaltyCoulomb,
    Problem,
    System,
    WallContact,
    structured_mesh,
)
from granucol.fem.contact import REVERSAL_SLIP, WallSet

MAT = LinearElastic(15.0, 0.32)


def _mu(p):
    return 0.3 + 2.0 * np.asarray(p)


def _system(method="exact", mu=_mu, top=None):
    mesh = structured_mesh(10.0, 12.0, 2, 4)
    top = top or Face.traction(0.1)
    return System(Problem(mesh, MAT, wall=WallContact(mu, method=method, penalty=10.0), top=top,
                          bottom=Face.support()))  # fmt: skip


def _g(system, u, t=1.0):
    start = system.initial_state()
    return system.evaluate(u, start, t).g


def _wall_state(system, u_wall_r, u_wall_z, start=None):
    """A displacement with the given wall-node u_r, u_z (the rest zero)."""
    u = np.zeros(system.n_dofs) if start is None else start.u.copy()
    u[system.wr] = u_wall_r
    u[system.wz] = u_wall_z
    return u


def test_laws_are_chosen_by_the_wall_method():
    assert isinstance(_system("exact").contact, ExactCoulomb)
    assert isinstance(_system("penalty").contact, PenaltyCoulomb)
    no_wall = System(Problem(structured_mesh(10.0, 12.0, 2, 4), MAT))
    assert no_wall.contact.dofs.nodes.size == 0  # the exact law over no nodes: no contact
    sys_ = _system()
    # the scaling is the mean diagonal stiffness of the wall's u_r rows (N/mm)
    K = sys_.asm.stiffness(np.broadcast_to(MAT.elastic_tangent(), (sys_.asm.n_qp, 4, 4)))
    assert sys_.contact.c == pytest.approx(np.mean(K.diagonal()[sys_.wr]), rel=1e-14)


# ------------------------------------------------------------------ exact Coulomb


def test_exact_forces_are_reactions_and_slip_nodes_carry_mu_of_p_lambda_n():
    sys_ = _system()
    law = sys_.contact
    n = sys_.wall_nodes.size
    rng = np.random.default_rng(0)
    g = rng.normal(size=sys_.n_dofs)
    g[sys_.wr] = -np.abs(g[sys_.wr])  # compressive reactions
    status = np.array([OPEN, STICK, SLIP] * n)[:n]
    sigma = np.where(np.arange(n) % 2, 1.0, -1.0)
    lam_n, lam_t = law.wall_forces(g, WallSet(status, sigma, np.zeros(n, np.int64)))
    closed = status != OPEN
    np.testing.assert_array_equal(lam_n[~closed], 0.0)
    np.testing.assert_array_equal(lam_t[~closed], 0.0)
    np.testing.assert_array_equal(lam_n[closed], -g[sys_.wr][closed])
    stick = (status == STICK) & sys_.tangent_free
    np.testing.assert_array_equal(lam_t[stick], g[sys_.wz][stick])
    slip = (status == SLIP) & sys_.tangent_free
    p = lam_n / sys_.wall_area
    np.testing.assert_allclose(lam_t[slip], sigma[slip] * _mu(p[slip]) * lam_n[slip], rtol=1e-14)


def test_exact_set_update_open_stick_slip():
    """open where lambda_n + c u_r < 0; slip where |lambda_t - c s| > mu(p) lambda_n."""
    sys_ = _system(mu=0.5)
    law, start = sys_.contact, sys_.initial_state()
    n = sys_.wall_nodes.size
    c = law.c
    free = sys_.tangent_free & sys_.normal_free
    idx = np.flatnonzero(free)[:3]
    assert idx.size == 3
    g = np.zeros(sys_.n_dofs)
    u = np.zeros(sys_.n_dofs)
    g[sys_.wr] = -1.0  # lambda_n = 1 N everywhere
    u[sys_.wr[idx[0]]] = -2.0 / c  # pulled away: lambda_n + c u_r = -1 < 0
    g[sys_.wz[idx[1]]] = 0.4  # |lambda_t| = 0.4 < mu lambda_n = 0.5: stick
    g[sys_.wz[idx[2]]] = -0.6  # 0.6 > 0.5: slip, lambda_t negative
    start.status[:] = STICK  # an elastic column held by a face would start open
    wset = law.initial_set(start)
    assert np.all(wset.status == STICK)
    same, changed = law.next_set(True, u, g, wset, start, np.ones(1))
    assert changed and same is wset  # the first iterate keeps the converged set
    new, changed = law.next_set(False, u, g, wset, start, np.ones(1))
    assert changed
    assert new.status[idx[0]] == OPEN and new.status[idx[1]] == STICK
    assert new.status[idx[2]] == SLIP and new.sigma[idx[2]] == -1.0
    assert new.flips[idx[0]] == 1 and new.flips[idx[1]] == 0
    assert n == new.status.size


def test_exact_hysteresis_widens_after_repeated_flips():
    sys_ = _system(mu=0.5)
    law, start = sys_.contact, sys_.initial_state()
    k = np.flatnonzero(sys_.tangent_free & sys_.normal_free)[0]
    n = sys_.wall_nodes.size
    g = np.zeros(sys_.n_dofs)
    g[sys_.wr] = -1.0
    g[sys_.wz[k]] = 0.5 * (1 + 1e-7)  # just over the cone: within 1e3 x the band
    calm = WallSet(np.full(n, STICK), np.ones(n), np.zeros(n, np.int64))
    flippy = WallSet(np.full(n, STICK), np.ones(n), np.full(n, 3, np.int64))
    u = np.zeros(sys_.n_dofs)
    assert law.next_set(False, u, g, calm, start, np.ones(1))[0].status[k] == SLIP
    assert law.next_set(False, u, g, flippy, start, np.ones(1))[0].status[k] == STICK


def test_exact_constraints_close_the_wall_and_hold_stuck_nodes():
    sys_ = _system()
    law, start = sys_.contact, sys_.initial_state()
    start.u[sys_.wz] = 0.01 * np.arange(sys_.wall_nodes.size)  # where the increment began
    n = sys_.wall_nodes.size
    status = np.array([OPEN, STICK, SLIP] * n)[:n]
    mask = sys_.is_dirichlet.copy()
    target = np.full(sys_.n_dofs, 7.0)
    law.constrain(mask, target, WallSet(status, np.ones(n), np.zeros(n, np.int64)), start)
    closed = status != OPEN
    assert np.all(mask[sys_.wr[closed]]) and not np.any(mask[sys_.wr[~closed & sys_.normal_free]])
    np.testing.assert_array_equal(target[sys_.wr[closed & sys_.normal_free]], 0.0)
    stick = (status == STICK) & sys_.tangent_free
    assert np.all(mask[sys_.wz[stick]])
    np.testing.assert_array_equal(target[sys_.wz[stick]], start.u[sys_.wz[stick]])
    slip = (status == SLIP) & sys_.tangent_free
    assert not np.any(mask[sys_.wz[slip]])  # a slipping node moves freely along the wall


def test_exact_slip_rows_and_their_linearization_match_finite_differences():
    """Slip rows g_z - sigma mu(p) lambda_n(u): the Newton matrix is their exact derivative
    (mu depends on the pressure, so the row combination is not trivial)."""
    sys_ = _system()
    law, start = sys_.contact, sys_.initial_state()
    n = sys_.wall_nodes.size
    rng = np.random.default_rng(1)
    u0 = rng.normal(scale=1e-3, size=sys_.n_dofs)
    u0[sys_.wr] = -np.abs(u0[sys_.wr]) - 0.05  # pressed: g_r < 0 at u0 with the load
    wset = WallSet(np.full(n, SLIP), np.where(np.arange(n) % 2, 1.0, -1.0), np.zeros(n, np.int64))

    def residual(u):
        return law.residual(u, _g(sys_, u), wset, start)[0]

    ev = sys_.evaluate(u0, start, 1.0)
    K = sys_.asm.stiffness(ev.tangent)
    law.add_tangent(K.data, u0, ev.g, wset, start)
    d = rng.normal(size=sys_.n_dofs)
    h = 1e-6
    fd = (residual(u0 + h * d) - residual(u0 - h * d)) / (2 * h)
    free = ~sys_.is_dirichlet  # the rows the Newton step solves
    np.testing.assert_allclose((K @ d)[free], fd[free], rtol=1e-6, atol=1e-8 * np.abs(fd).max())
    slip = (wset.status == SLIP) & sys_.tangent_free
    assert np.any(slip) and not np.allclose(residual(u0)[sys_.wz[slip]], ev.g[sys_.wz[slip]])


def test_exact_reverse_sends_slip_along_its_own_friction_through_stick():
    sys_ = _system()
    law, start = sys_.contact, sys_.initial_state()
    n = sys_.wall_nodes.size
    free = np.flatnonzero(sys_.tangent_free)
    u = np.zeros(sys_.n_dofs)
    u[sys_.wz[free[0]]] = 1e-3  # moves down (+z) ...
    sigma = np.ones(n)  # ... with lambda_t on the body also +z: along the motion, wrong
    u[sys_.wz[free[1]]] = -1e-3  # moves up against +z friction: right
    wset = WallSet(np.full(n, SLIP), sigma, np.zeros(n, np.int64))
    back = law.reverse(u, wset, start)
    assert back is not None
    assert back.status[free[0]] == STICK and back.status[free[1]] == SLIP
    assert back.flips[free[0]] == 1
    right = WallSet(np.full(n, SLIP), -sigma, np.zeros(n, np.int64))
    u[sys_.wz[free[1]]] = 1e-3
    assert law.reverse(u, right, start) is None


def test_early_reverse_takes_only_clear_wrong_slip_once_per_node():
    """Within the iterations (``early``) only slip along the friction force above 1 % of the
    wall's largest slip goes through stick, and a node reversed once is not again."""
    sys_ = _system()
    law, start = sys_.contact, sys_.initial_state()
    n = sys_.wall_nodes.size
    free = np.flatnonzero(sys_.tangent_free)
    u = np.zeros(sys_.n_dofs)
    sigma = np.ones(n)
    u[sys_.wz[free[0]]] = 1e-3  # along its friction force, the largest slip
    u[sys_.wz[free[1]]] = 0.5 * REVERSAL_SLIP * 1e-3  # along it too, but below 1 % of 1e-3
    u[sys_.wz[free[2]]] = 0.5e-3  # along it, clearly, but reversed once already
    flips = np.zeros(n, np.int64)
    flips[free[2]] = 2
    wset = WallSet(np.full(n, SLIP), sigma, flips)
    back = law.reverse(u, wset, start, early=True)
    assert back is not None
    assert back.status[free[0]] == STICK
    assert back.status[free[1]] == SLIP and back.status[free[2]] == SLIP
    # at convergence the same set reverses every node moving along its friction force
    final = law.reverse(u, wset, start)
    assert all(final.status[free[:3]] == STICK)


def test_a_creeping_first_increment_converges_through_the_early_reversal():
    """The first increment of a stress-free cap column under its whole support stress (225 mm,
    75 x 4: the mobilization test's fallback path) creeps with a node slipping along its own
    friction force. The second rescue, with the early reversal, converges whatever the BLAS
    rounding; the stage loop reaches it only after the plain rescue failed."""
    from granucol import load_case
    from granucol.fem import LoadPath, SolverOptions, iter_solve
    from granucol.mobilization.fem import MobilizationRun

    case = load_case().with_overrides({"loading.support": 0.010, "column.length": 225.0,
                                       "mesh.nr": 75, "mesh.nz": 4})  # fmt: skip
    run = MobilizationRun(case, "displacement", "exact", rough_platen=False)
    start = run.system.initial_state()
    t = 3.9086245995000836e-05  # the minimum increment the cut-backs reach
    path = LoadPath(t_end=t, dt=t, dt_max=t, dt_min=t)
    last = list(iter_solve(run.problem, path, SolverOptions(), start=start,
                           system=run.system))[-1]  # fmt: skip
    assert last.state.t == t
    state = last.state
    # Coulomb at the wall: no slip node moves along its friction force, |lambda_t| <= mu lambda_n
    s = state.u[run.system.wz] - start.u[run.system.wz]
    slip = (state.status == SLIP) & run.system.tangent_free
    assert np.all(np.sign(state.lam_t[slip]) * s[slip] <= 1e-9 * np.abs(s).max())
    mu = case.wall.mu
    assert np.all(np.abs(state.lam_t) <= mu * state.lam_n * (1 + 1e-9) + 1e-12)


# ------------------------------------------------------------------ penalty Coulomb


def test_penalty_normal_force_stick_and_return_map():
    sys_ = _system("penalty", mu=0.5)
    law, start = sys_.contact, sys_.initial_state()
    kn = 10.0 * law.c  # penalty factor x scaling
    idx = np.flatnonzero(sys_.tangent_free & sys_.normal_free)[:3]
    u = np.zeros(sys_.n_dofs)
    u[sys_.wr[idx]] = [-1e-3, 2e-3, 2e-3]  # away from the wall, pressed in, pressed in
    u[sys_.wz[idx]] = [0.0, 0.2e-3, 5e-3]  # a small slip (stick), a large slip
    lam_n, lam_t, status, sigma, _, k = law.trial(u, start)
    assert k == kn
    assert status[idx[0]] == OPEN and lam_n[idx[0]] == 0.0 and lam_t[idx[0]] == 0.0
    np.testing.assert_allclose(lam_n[idx[1:]], kn * 2e-3, rtol=1e-14)
    assert status[idx[1]] == STICK
    assert lam_t[idx[1]] == pytest.approx(-kn * 0.2e-3, rel=1e-14)  # elastic stick
    assert status[idx[2]] == SLIP
    assert lam_t[idx[2]] == pytest.approx(-0.5 * lam_n[idx[2]], rel=1e-14)  # on the cone


def test_penalty_linearization_matches_finite_differences():
    sys_ = _system("penalty")
    law, start = sys_.contact, sys_.initial_state()
    rng = np.random.default_rng(2)
    u0 = np.zeros(sys_.n_dofs)
    nodes = np.arange(sys_.wall_nodes.size)
    u0[sys_.wr] = 1e-3 * (1 + nodes)  # all pressed in
    u0[sys_.wz] = np.where(nodes % 2, 1e-2, 1e-7)  # slip and stick nodes
    wset = law.initial_set(start)

    def residual(u):
        return law.residual(u, _g(sys_, u), wset, start)[0]

    ev = sys_.evaluate(u0, start, 1.0)
    K = sys_.asm.stiffness(ev.tangent)
    law.add_tangent(K.data, u0, ev.g, wset, start)
    status = law.trial(u0, start)[2]
    assert np.any(status == SLIP) and np.any(status == STICK)
    d = rng.normal(size=sys_.n_dofs)
    h = 1e-9  # small enough to keep every node's status
    fd = (residual(u0 + h * d) - residual(u0 - h * d)) / (2 * h)
    np.testing.assert_array_equal(law.trial(u0 + h * d, start)[2], status)
    free = ~sys_.is_dirichlet  # the rows the Newton step solves
    np.testing.assert_allclose((K @ d)[free], fd[free], rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def test_penalty_node_held_by_a_rough_face_reports_its_reaction():
    sys_ = _system("penalty", top=Face.platen(0.1, rough=True))
    law, start = sys_.contact, sys_.initial_state()
    held = ~sys_.normal_free
    assert np.any(held)
    g = np.zeros(sys_.n_dofs)
    g[sys_.wr] = -3.0
    lam_n, _, status = law.forces(np.zeros(sys_.n_dofs), g, law.initial_set(start), start)
    np.testing.assert_array_equal(lam_n[held], 3.0)
    assert np.all(status[held] == STICK)
