"""Symbolic proofs for the Fourier-Bessel solution (thesis eqs 3.44-3.48, 3.55-3.56, 3.62-3.110).

Love's strain function is applied to one series term and to the polynomial
potential with sympy; the results are checked against the closed forms that
:mod:`granucol.fourier_bessel` evaluates (its module docstring), and shown to
satisfy the biharmonic equation, equilibrium (eqs 3.19-3.20), Hooke's law with
the strain-displacement relations (eqs 3.15-3.18, 3.21-3.24) and the
boundary conditions (eqs 3.87, 3.88, 3.92) - all tension-positive, as Love's
formulas are.
"""

from __future__ import annotations

import pytest

sp = pytest.importorskip("sympy")

r, z = sp.symbols("r z", positive=True)
alpha, R, G = sp.symbols("alpha R G", positive=True)
nu = sp.symbols("nu", real=True)
A, B, C, D = sp.symbols("A B C D", real=True)
x = sp.symbols("x", positive=True)
I0, I1 = sp.symbols("I0 I1", positive=True)


def lap(f):
    return sp.diff(f, r, 2) + sp.diff(f, r) / r + sp.diff(f, z, 2)


def love(Z):
    """Stresses (tension-positive) and 2G-scaled displacements from Love's function Z."""
    L2 = lap(Z)
    return {
        "sigma_r": sp.diff(nu * L2 - sp.diff(Z, r, 2), z),  # eq 3.44
        "sigma_theta": sp.diff(nu * L2 - sp.diff(Z, r) / r, z),  # eq 3.45
        "sigma_z": sp.diff((2 - nu) * L2 - sp.diff(Z, z, 2), z),  # eq 3.46
        "tau_rz": sp.diff((1 - nu) * L2 - sp.diff(Z, z, 2), r),  # eq 3.47
        "u_r": -sp.diff(Z, r, z) / (2 * G),  # eq 3.55
        "u_z": (2 * (1 - nu) * L2 - sp.diff(Z, z, 2)) / (2 * G),  # eq 3.56
    }


def to_i0_i1(expr):
    """I_k(x), k >= 2, by I_k = I_{k-2} - 2(k-1)/x I_{k-1}; then I0, I1 -> symbols."""
    expr = sp.sympify(expr).subs(r, x / alpha).doit()
    for _ in range(6):
        expr = expr.replace(
            lambda t: isinstance(t, sp.besseli) and t.args[0] >= 2,
            lambda t: (
                sp.besseli(t.args[0] - 2, t.args[1])
                - 2 * (t.args[0] - 1) / t.args[1] * sp.besseli(t.args[0] - 1, t.args[1])
            ),
        )
        expr = expr.replace(
            lambda t: isinstance(t, sp.besseli) and t.args[0] < 0,
            lambda t: sp.besseli(-t.args[0], t.args[1]),
        )
    return sp.expand(expr.subs({sp.besseli(0, x): I0, sp.besseli(1, x): I1}))


def is_zero(expr) -> bool:
    return sp.simplify(sp.expand(expr)) == 0


TERM = sp.cos(alpha * z) * (A * sp.besseli(0, alpha * r) + B * alpha * r * sp.besseli(1, alpha * r))

#: the closed forms evaluated by granucol.fourier_bessel (module docstring), x = alpha r
S, Co = sp.sin(alpha * z), sp.cos(alpha * z)
CLOSED = {
    "sigma_r": alpha**3 * S * (A * (I0 - I1 / x) + B * ((1 - 2 * nu) * I0 + x * I1)),
    "sigma_theta": alpha**3 * S * (A * I1 / x + B * (1 - 2 * nu) * I0),
    "sigma_z": alpha**3 * S * (-A * I0 - B * (2 * (2 - nu) * I0 + x * I1)),
    "tau_rz": alpha**3 * Co * (A * I1 + B * (x * I0 + 2 * (1 - nu) * I1)),
    "u_r": alpha**2 * S * (A * I1 + B * x * I0) / (2 * G),
    "u_z": alpha**2 * Co * (A * I0 + B * (4 * (1 - nu) * I0 + x * I1)) / (2 * G),
}


@pytest.fixture(scope="module")
def term_fields():
    return {name: to_i0_i1(expr) for name, expr in love(TERM).items()}


def test_term_is_biharmonic():
    """eq 3.57 for one term of the Fourier-Bessel potential (eq 3.62)."""
    assert is_zero(to_i0_i1(lap(lap(TERM))))


@pytest.mark.parametrize("name", list(CLOSED))
def test_term_closed_forms(term_fields, name):
    """Love's operators on the term give exactly the closed forms the module uses."""
    assert is_zero(term_fields[name] - CLOSED[name])


def _as_functions_of_r(expr):
    """Closed form (in I0, I1 of x) back to a function of r for differentiation."""
    return expr.subs({I0: sp.besseli(0, alpha * r), I1: sp.besseli(1, alpha * r)}).subs(
        x, alpha * r
    )


def test_term_equilibrium_and_hooke():
    """eqs 3.19-3.20 and Hooke's law (3.21-3.24) with the strains of the displacements."""
    f = {k: _as_functions_of_r(v) for k, v in CLOSED.items()}
    E = 2 * G * (1 + nu)
    hoop = (f["sigma_r"] - f["sigma_theta"]) / r
    eq_r = sp.diff(f["sigma_r"], r) + sp.diff(f["tau_rz"], z) + hoop
    eq_z = sp.diff(f["tau_rz"], r) + sp.diff(f["sigma_z"], z) + f["tau_rz"] / r
    assert is_zero(to_i0_i1(eq_r))
    assert is_zero(to_i0_i1(eq_z))
    eps_r = (f["sigma_r"] - nu * (f["sigma_theta"] + f["sigma_z"])) / E
    eps_t = (f["sigma_theta"] - nu * (f["sigma_r"] + f["sigma_z"])) / E
    eps_z = (f["sigma_z"] - nu * (f["sigma_r"] + f["sigma_theta"])) / E
    assert is_zero(to_i0_i1(sp.diff(f["u_r"], r) - eps_r))
    assert is_zero(to_i0_i1(f["u_r"] / r - eps_t))
    assert is_zero(to_i0_i1(sp.diff(f["u_z"], z) - eps_z))
    assert is_zero(to_i0_i1(sp.diff(f["u_r"], z) + sp.diff(f["u_z"], r) - f["tau_rz"] / G))


def test_term_wall_conditions():
    """A_n from u_r(R, z) = 0 (eq 3.97); the wall shear is then 2(1-nu) a^3 I1(aR) B cos(a z).

    This is the corrected form of the garbled eqs 3.98-3.100 (thesis digest, errata).
    """
    X = sp.symbols("X", positive=True)
    J0, J1 = sp.symbols("J0 J1", positive=True)  # I0(X), I1(X) at the wall
    at_wall = {x: X, I0: J0, I1: J1}
    a_wall = sp.solve(sp.Eq(CLOSED["u_r"].subs(at_wall), 0), A)
    assert len(a_wall) == 1 and is_zero(a_wall[0] + B * X * J0 / J1)
    tau_wall = CLOSED["tau_rz"].subs(at_wall).subs(A, a_wall[0])
    assert is_zero(tau_wall - 2 * (1 - nu) * alpha**3 * J1 * B * sp.cos(alpha * z))
    # and the top: the series adds no axial stress at z = 0 (section 3.4.4)
    assert CLOSED["sigma_z"].subs(z, 0) == 0


def test_quarter_wave_cosines_orthogonal_and_transform():
    """cos(alpha_n z), alpha_n = (2n-1) pi / 2L, are orthogonal on [0, L] with norm L/2 (eq 3.95),
    and the closed-form transform of the Janssen shear (eq 3.91) is the module's formula."""
    n, m = sp.symbols("n m", integer=True, positive=True)
    L, beta = sp.symbols("L beta", positive=True)
    s = sp.symbols("s", positive=True)
    an = (2 * n - 1) * sp.pi / (2 * L)
    for i, j in ((1, 1), (1, 2), (2, 3), (3, 3)):
        val = sp.integrate(sp.cos(an.subs(n, i) * s) * sp.cos(an.subs(n, j) * s), (s, 0, L))
        assert sp.simplify(val - (L / 2 if i == j else 0)) == 0
    for i in (1, 2, 5):
        a_i = an.subs(n, i)
        b = 2 / L * sp.integrate(sp.exp(-beta * s) * sp.cos(a_i * s), (s, 0, L))
        closed = 2 / L * (beta + (-1) ** (i + 1) * a_i * sp.exp(-beta * L)) / (a_i**2 + beta**2)
        assert sp.simplify(b - closed) == 0


def test_polynomial_potential_is_uniform_confined_compression():
    """eqs 3.103-3.110: Z = C (z^3 - 3/2 z r^2) + D (r^2 + z^2) z with sigma_z(0) = -sigma_0
    (tension-positive) and u_r(R) = 0 is uniform confined compression."""
    sigma0 = sp.symbols("sigma_0", positive=True)
    Z = C * (z**3 - sp.Rational(3, 2) * z * r**2) + D * (r**2 + z**2) * z
    assert sp.simplify(lap(lap(Z))) == 0
    f = {k: sp.simplify(v) for k, v in love(Z).items()}
    sol = sp.solve(
        [sp.Eq(f["sigma_z"].subs(z, 0), -sigma0), sp.Eq(f["u_r"].subs(r, R), 0)], [C, D], dict=True
    )
    assert len(sol) == 1
    g = {k: sp.simplify(v.subs(sol[0])) for k, v in f.items()}
    E = 2 * G * (1 + nu)
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    assert sp.simplify(g["sigma_z"] + sigma0) == 0
    assert sp.simplify(g["sigma_r"] + nu / (1 - nu) * sigma0) == 0
    assert sp.simplify(g["sigma_theta"] + nu / (1 - nu) * sigma0) == 0
    assert g["tau_rz"] == 0 and g["u_r"] == 0
    assert sp.simplify(sp.diff(g["u_z"], z) + sigma0 / M) == 0
