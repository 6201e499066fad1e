"""The general Janssen column: K(z), mu(sigma_r), spring design, and the case API."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.janssen.formulas import (
    ArrayLike,
    Direction,
    compressed_length,
    dilation_stress_rise,
    k_value,
    mobilization_stress,
    sigma_z,
)


# ---------------------------------------------------------- general column
@dataclass(frozen=True)
class JanssenColumn:
    """A Janssen column with constant or variable K and wall friction.

    ``K`` is a number or a function of depth z (mm); ``mu`` a number or a
    function of the wall normal stress sigma_r (MPa). Constant values use the
    closed forms; any function switches to integrating the slice ODE with
    scipy's DOP853 (rtol 1e-12).

    ``wall_stress_rise`` Delta sigma_r (MPa): a dilating wall's rise of the wall normal
    stress at failure, sigma_r = K sigma_z + Delta sigma_r where the push mobilizes the
    wall (:meth:`mobilization_stress`, :meth:`mobilization_profile`, and the spring design,
    which is the push's limit state); the profiles under a surcharge (:meth:`sigma_z`) do
    not dilate.
    """

    radius: float
    K: float | Callable[[np.ndarray], np.ndarray]
    mu: float | Callable[[np.ndarray], np.ndarray]
    unit_weight: float = 0.0
    wall_stress_rise: float = 0.0

    @property
    def is_constant(self) -> bool:
        return not callable(self.K) and not callable(self.mu)

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    def K_at(self, z: ArrayLike) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        return np.broadcast_to(self.K(z) if callable(self.K) else self.K, z.shape).astype(float)

    def mu_at(self, sigma_r_value: ArrayLike) -> np.ndarray:
        s = np.asarray(sigma_r_value, dtype=float)
        value = self.mu(s) if callable(self.mu) else self.mu
        return np.broadcast_to(value, s.shape).astype(float)

    # slice equilibrium, eq 2.10 with eq 2.11 and Coulomb friction
    def _rhs(self, sign: float, rise: float = 0.0) -> Callable[[float, np.ndarray], np.ndarray]:
        def rhs(z: float, s: np.ndarray) -> np.ndarray:
            K = float(self.K_at(z))
            sr = K * s + rise if rise else K * s
            mu = self.mu_at(sr)
            return self.unit_weight - sign * 2.0 / self.radius * mu * sr

        return rhs

    def _integrate(self, z_start: float, value: float, z_eval: np.ndarray, sign: float,
                   rise: float = 0.0):  # fmt: skip
        z_eval = np.asarray(z_eval, dtype=float)
        if z_eval.size == 0:
            return z_eval.copy()
        z_end = z_eval.max() if z_eval.max() > z_start else z_eval.min()
        if z_end == z_start:
            return np.full_like(z_eval, value)
        order = np.argsort(z_eval) if z_end > z_start else np.argsort(-z_eval)
        from scipy.integrate import solve_ivp  # only for a variable K or mu: keeps start-up fast

        scale = max(abs(value), self.unit_weight * self.radius, 1e-300)
        solution = solve_ivp(
            self._rhs(sign, rise),
            (z_start, z_end),
            [value],
            method="DOP853",
            t_eval=z_eval[order],
            rtol=1e-12,
            atol=1e-15 * scale,
        )
        if not solution.success:  # pragma: no cover - DOP853 on a smooth scalar ODE
            raise RuntimeError(f"Janssen ODE failed: {solution.message}")
        out = np.empty_like(z_eval)
        out[order] = solution.y[0]
        return out

    def sigma_z(self, z: ArrayLike, surcharge: float, direction: Direction = "down") -> np.ndarray:
        """Axial stress under a top stress; ``up`` reverses the wall friction."""
        return self._sigma_z(z, surcharge, direction, 0.0)

    def _sigma_z(self, z: ArrayLike, surcharge: float, direction: Direction,
                 rise: float) -> np.ndarray:  # fmt: skip
        """sigma_z with sigma_r = K sigma_z + ``rise`` at the wall (down: the closed form
        with the weight gamma - 2 mu rise / R)."""
        z = np.asarray(z, dtype=float)
        if self.is_constant and direction == "down":
            gamma = self.unit_weight
            if rise:
                gamma = gamma - 2.0 * self.mu * rise / self.radius
            return sigma_z(z, surcharge, gamma, self.K, self.mu, self.radius)
        sign = 1.0 if direction == "down" else -1.0
        flat = self._integrate(0.0, surcharge, z.ravel(), sign, rise)
        return flat.reshape(z.shape)

    def sigma_r(self, z: ArrayLike, surcharge: float, direction: Direction = "down") -> np.ndarray:
        return self.K_at(z) * self.sigma_z(z, surcharge, direction)

    def tau_w(self, z: ArrayLike, surcharge: float, direction: Direction = "down") -> np.ndarray:
        sr = self.sigma_r(z, surcharge, direction)
        return self.mu_at(sr) * sr

    def mobilization_stress(
        self, support: float, length: float, direction: Direction = "down"
    ) -> float:
        """Loading-end stress that mobilizes the column (eq 6.7 generalized)."""
        rise = self.wall_stress_rise
        if self.is_constant:
            return mobilization_stress(support, self.unit_weight, self.K, self.mu,
                                       self.radius, length, direction,
                                       wall_stress_rise=rise)  # fmt: skip
        if direction == "down":  # sigma_z(L) = support; integrate from the bottom up
            return float(self._integrate(length, support, np.array([0.0]), 1.0, rise)[0])
        return float(self._integrate(0.0, support, np.array([length]), -1.0, rise)[0])

    def mobilization_profile(
        self, z: ArrayLike, support: float, length: float, direction: Direction = "down"
    ) -> np.ndarray:
        """sigma_z(z) in the column at the onset of mobilization."""
        z = np.asarray(z, dtype=float)
        rise = self.wall_stress_rise
        if direction == "down":
            load = self.mobilization_stress(support, length, "down")
            return self._sigma_z(z, load, "down", rise)
        return self._sigma_z(z, support, "up", rise)

    def spring_design(
        self, min_stress: float, length: float, safety_factor: float = 1.0
    ) -> SpringDesign:
        """Smallest top stress keeping sigma_z >= min_stress over [0, L], times a safety factor.

        With the friction fully mobilized upwards (the spring pushes the bed
        down), sigma_z is monotonic in depth, so the minimum lies at the top
        or the bottom: sigma_0 >= max(sigma_min, stress that holds sigma_min
        at z = L), the latter being the mobilization stress with support
        sigma_min.
        """
        if not (min_stress >= 0 and math.isfinite(min_stress)):
            raise InputError(f"must be finite and >= 0, got {min_stress:g} MPa",
                             field="min_stress")
        if not (safety_factor >= 1.0 and math.isfinite(safety_factor)):
            raise InputError(f"must be finite and >= 1, got {safety_factor:g}",
                             field="safety_factor")
        if self.is_constant:
            required = max(min_stress, self.mobilization_stress(min_stress, length, "down"))
        else:
            required = self._spring_general(min_stress, length)
        design = safety_factor * required
        if not math.isfinite(required * self.area):
            raise InputError(f"the required top force overflows (top stress {required:g} MPa)",
                             field="min_stress")
        if not math.isfinite(design * self.area):
            raise InputError(f"the force with it overflows ({safety_factor:g} x "
                             f"{required * self.area:g} N)", field="safety_factor")
        return SpringDesign(
            min_stress=min_stress,
            safety_factor=safety_factor,
            top_stress_required=required,
            top_stress=design,
            force_required=required * self.area,
            force=design * self.area,
            length=length,
        )

    def _spring_general(self, min_stress: float, length: float) -> float:
        from scipy.optimize import brentq

        z = np.linspace(0.0, length, 401)

        def margin(top: float) -> float:
            return float(np.min(self.sigma_z(z, top)) - min_stress)

        low = min_stress
        if margin(low) >= 0:
            return low
        high = max(2.0 * low, 1e-6)
        while margin(high) < 0:
            high *= 2.0
            if high > 1e12:
                raise InputError("no top stress keeps the column compressed",
                                 field="min_stress")
        return float(brentq(margin, low, high, xtol=1e-14, rtol=1e-12))

    def compressed_length(
        self, top_stress: float, min_stress: float, max_length: float = 1e6
    ) -> float:
        """Length kept at sigma_z >= min_stress by a top stress (mm; inf if unbounded)."""
        if self.is_constant:
            return compressed_length(
                top_stress, min_stress, self.unit_weight, self.K, self.mu, self.radius
            )
        if top_stress < min_stress:
            return 0.0
        z = np.linspace(0.0, max_length, 20001)
        s = self.sigma_z(z, top_stress)
        below = np.nonzero(s < min_stress)[0]
        if below.size == 0:
            return math.inf
        i = below[0]
        from scipy.optimize import brentq

        return float(brentq(lambda d: float(self.sigma_z(d, top_stress)) - min_stress,
                            z[i - 1], z[i], xtol=1e-12))


@dataclass(frozen=True)
class SpringDesign:
    """Result of :meth:`JanssenColumn.spring_design` (MPa, N, mm)."""

    min_stress: float
    safety_factor: float
    top_stress_required: float
    top_stress: float
    force_required: float
    force: float
    length: float


def spring_design(
    min_stress: float,
    unit_weight: float,
    K: float,
    mu: float,
    radius: float,
    length: float,
    safety_factor: float = 1.0,
) -> SpringDesign:
    """Closed-form spring design for constant K and mu (see JanssenColumn.spring_design)."""
    column = JanssenColumn(radius, K, mu, unit_weight)
    return column.spring_design(min_stress, length, safety_factor)


# ------------------------------------------------------------------ bounds


# ------------------------------------------------------------------ case API
def case_k(case) -> float:
    """The case's ``janssen.K``: a number or a rule of :func:`k_value` on its material and
    wall (``k0_nc``: ``material.k0_nc``)."""
    m = case.material
    return k_value(case.janssen.K, nu=m.nu, phi_rad=m.phi_rad, mu=case.wall.mu,
                   k0_nc=getattr(m, "k0_nc", None))


def column_from_case(case, dilation: bool = False) -> JanssenColumn:
    """The constant-K, constant-mu Janssen column of a :class:`granucol.cases.Case`;
    ``dilation``: with the wall stress rise of its dilating wall
    (:func:`~granucol.janssen.formulas.dilation_stress_rise`, 0 where it does not dilate)."""
    K = case_k(case)
    rise = dilation_stress_rise(case) if dilation else 0.0
    return JanssenColumn(case.column.radius, K, case.wall.mu, case.material.unit_weight,
                         wall_stress_rise=rise)  # fmt: skip


def profile_values(case, z: ArrayLike | None = None, points: int = 101) -> dict[str, Any]:
    """The arrays of :func:`profile` (``z``, ``sigma_z``, ``sigma_r``, ``tau_w``) and ``K``,
    without xarray (a command that only prints them starts faster)."""
    column = column_from_case(case)
    z = np.linspace(0.0, case.column.length, points) if z is None else np.asarray(z, float)
    s_z = column.sigma_z(z, case.loading.surcharge)
    s_r = column.K_at(z) * s_z
    t_w = column.mu_at(s_r) * s_r
    return {"z": z, "sigma_z": s_z, "sigma_r": s_r, "tau_w": t_w, "K": column.K}


def profile(case, z: ArrayLike | None = None, points: int = 101):
    """sigma_z, sigma_r, tau_w along the depth as an xarray Dataset (Fig 2.9)."""
    import xarray as xr

    values = profile_values(case, z, points)
    z, s_z, s_r, t_w = values["z"], values["sigma_z"], values["sigma_r"], values["tau_w"]
    attrs = {"units": "MPa", "sign_convention": "compression-positive"}
    return xr.Dataset(
        {
            "sigma_z": ("z", s_z, {**attrs, "long_name": "axial stress (eq 2.12)"}),
            "sigma_r": ("z", s_r, {**attrs, "long_name": "radial wall stress (eq 2.13)"}),
            "tau_w": ("z", t_w, {**attrs, "long_name": "wall shear stress (eq 2.14)"}),
        },
        coords={"z": ("z", z, {"units": "mm", "long_name": "depth below the top"})},
        attrs={"K": values["K"], "mu": case.wall.mu, "radius_mm": case.column.radius,
               "surcharge_MPa": case.loading.surcharge,
               "unit_weight_N_per_mm3": case.material.unit_weight, "case": case.name},
    )
