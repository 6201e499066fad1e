"""``dem janssen``: the classic Janssen test on grains, and the fit of mu K.

The tube slides slowly upwards past the column (the bottom fixed), so that
the wall friction is mobilized upwards everywhere, as in a filled silo
(thesis section 2.2). The bottom force (the apparent weight) is measured
for a series of fill heights, obtained by removing the grains from the top
of one packing. Janssen's eq 2.12 with sigma_0 = 0 integrated over the
cross-section gives the apparent mass ratio

    M_app / M = (1 - exp(-a h)) / (a h),   a = 2 mu K / R,

with the Janssen length lambda = 1 / a; a is fitted by least squares and
mu K = a R / 2 with a 95 % confidence interval.

What the wall sees is measured apart (:mod:`granucol.dem.profiles`), as Landry et al.
(2003) separate K from the wall friction: in slices along the tube, averaged over each
stage's measuring time, the wall's radial stress sigma_r(z), its shear tau(z) and the
section's axial stress sigma_z(z) from the grains' contact virial. K = sigma_r / sigma_z
(the least-squares slope over the slices more than 2 d from the column's ends) and the
mobilized wall friction tau / sigma_r are reported for every stage; their product is the
wall's own mu K, beside the one fitted to the apparent masses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, stats

from granucol import janssen as janssen_closed_form
from granucol.dem.column import Column, Packing, Sample
from granucol.dem.packing import packing_fraction
from granucol.dem.params import DemParameters
from granucol.dem.profiles import Probes, Profile
from granucol.results import Result

#: slices nearer the column's ends than this (in d) are left out of K and the wall friction
ENDS = 2.0


@dataclass
class JanssenStage:
    height: float  # mm (flat-top equivalent)
    particles: int
    weight: float  # N
    bottom_force: float  # N, compression-positive
    wall_force: float  # N, friction carried by the tube (upwards on the grains)
    samples: list[Sample] = field(default_factory=list)
    profile: Profile | None = None  # the stage's slices, averaged over its measuring time

    @property
    def apparent_mass_ratio(self) -> float:
        return self.bottom_force / self.weight

    def wall(self, diameter: float) -> dict[str, float]:
        """K, the mobilized wall friction, their product and the coordination number over
        the slices more than ENDS d from the column's ends."""
        q = self.profile
        if q is None:
            return {"K": math.nan, "wall_friction": math.nan, "mu_K_wall": math.nan,
                    "coordination_number": math.nan}
        inner = q.interior(ENDS * diameter)
        k, mu = q.lateral_ratio(inner), q.wall_friction(inner)
        return {"K": k, "wall_friction": mu, "mu_K_wall": k * mu,
                "coordination_number": q.coordination(inner)}


@dataclass
class JanssenTest(Result):
    """The Janssen test on grains; ``to_dict()`` is the JSON of ``granucol dem janssen``."""

    params: DemParameters
    packing: Packing
    stages: list[JanssenStage]
    decay_rate: float  # 1/mm
    decay_rate_ci: tuple[float, float]
    wall_speed: float  # mm/s
    steps: int
    timestep: float
    snapshots: list = field(default_factory=list)
    seconds: float = math.nan  # wall time of the test (the fill not included)

    @property
    def janssen_length(self) -> float:
        return math.inf if self.decay_rate <= 0 else 1.0 / self.decay_rate

    @property
    def mu_K(self) -> float:
        return self.decay_rate * self.params.radius / 2.0

    @property
    def mu_K_ci(self) -> tuple[float, float]:
        lo, hi = self.decay_rate_ci
        return (lo * self.params.radius / 2.0, hi * self.params.radius / 2.0)

    @property
    def samples(self) -> list[Sample]:
        return [s for stage in self.stages for s in stage.samples]

    @property
    def max_overlap(self) -> float:
        return max(s.max_overlap for s in self.samples)

    def balance_errors(self) -> tuple[float, float]:
        """Largest relative errors over all outputs: the engine's force sum (bottom + tube -
        weight against the total force on the grains) and the static balance (inertia)."""
        engine = max(abs(s.bottom + s.tube + s.plate + s.disc - s.weight - s.total) / s.weight
                     for s in self.samples)
        static = max(abs(st.bottom_force + st.wall_force - st.weight) / st.weight
                     for st in self.stages)
        return engine, static

    def wall_fields(self) -> dict[str, Any]:
        """K and the mobilized wall friction pooled over the interior slices of every
        stage (each stage's too), the coordination number, and the profiles of the full
        column (the first stage)."""
        d = self.params.diameter
        measured = [st.profile for st in self.stages if st.profile is not None]
        out: dict[str, Any] = {"K": math.nan, "wall_friction": math.nan,
                               "mu_K_wall": math.nan, "coordination_number": math.nan}
        if measured:
            pooled = Profile.concatenate(measured)
            inner = np.concatenate([q.interior(ENDS * d) for q in measured])
            k, mu = pooled.lateral_ratio(inner), pooled.wall_friction(inner)
            out.update(K=k, wall_friction=mu, mu_K_wall=k * mu,
                       coordination_number=pooled.coordination(inner))
        out["packing_fraction"] = self.packing.packing_fraction
        stages = [st.wall(d) for st in self.stages]
        out["stages_wall"] = {k: [w[k] for w in stages] for k in ("K", "wall_friction")}
        q = self.stages[0].profile
        if q is not None:
            profile = q.to_dict()
            edges = q.section_force()[q.occupied]  # N at each slice's lower edge
            upper = np.append(edges[1:], 0.0)
            profile["sigma_z_equilibrium"] = (0.5 * (edges + upper) / self.params.area
                                              ).tolist()
            out["profiles"] = profile
        return out

    def to_dict(self) -> dict[str, Any]:
        p = self.params
        engine, static = self.balance_errors()
        assumed = p.mu_K_assumed
        return {
            "particles": self.packing.particles,
            "janssen_length": self.janssen_length,
            "mu_K": self.mu_K,
            "mu_K_ci": list(self.mu_K_ci),
            **self.wall_fields(),
            "curve": {"height": [s.height for s in self.stages],
                      "mass": [s.weight / 9.80665 * 1e3 for s in self.stages],
                      "apparent_mass": [s.bottom_force / 9.80665 * 1e3 for s in self.stages],
                      "wall_force": [s.wall_force for s in self.stages],
                      "particles": [s.particles for s in self.stages]},
            "closed_form": {
                "mu_K_assumed": assumed, "K": p.K, "mu": p.wall_friction,
                "janssen_length_assumed": p.radius / (2 * assumed) if assumed > 0
                else math.inf,
                "apparent_mass_assumed": [
                    float(janssen_closed_form.sigma_z(s.height, 0.0, s.weight / (
                        p.area * s.height), p.K, p.wall_friction, p.radius)) * p.area
                    / 9.80665 * 1e3 for s in self.stages]},
            "unit_weight_used": p.unit_weight, "unit_weight_source": p.unit_weight_source,
            "max_overlap": self.max_overlap, "force_balance_error": engine,
            "static_balance_error": static, "wall_speed": self.wall_speed,
            "stiffness": p.stiffness, "timestep": self.timestep, "steps": self.steps,
            "seed": p.seed,
            "units": {"janssen_length": "mm", "height": "mm", "mass": "g", "wall_force": "N",
                      "wall_speed": "mm/s", "unit_weight_used": "N/mm^3",
                      "stiffness": "N/mm", "z": "mm", "sigma_r": "MPa", "tau": "MPa",
                      "sigma_z": "MPa", "sigma_z_equilibrium": "MPa"},
        }


def ratio_model(h: np.ndarray, a: float) -> np.ndarray:
    """(1 - exp(-a h)) / (a h), continuous at a = 0."""
    x = a * np.asarray(h, float)
    small = np.abs(x) < 1e-8
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 - x / 2, -np.expm1(-safe) / safe)


def fit_decay_rate(heights: np.ndarray, ratios: np.ndarray) -> tuple[float, tuple[float, float]]:
    """Least-squares a >= 0 of M_app/M = (1 - e^{-a h})/(a h), 95 % interval (t, dof n-1)."""
    heights = np.asarray(heights, float)
    ratios = np.asarray(ratios, float)
    guess = 1.0 / max(heights.mean(), 1e-9)
    popt, pcov = optimize.curve_fit(ratio_model, heights, ratios, p0=[guess],
                                    bounds=([0.0], [np.inf]))
    a = float(popt[0])
    dof = max(len(heights) - 1, 1)
    se = float(np.sqrt(pcov[0, 0])) if np.isfinite(pcov[0, 0]) else 0.0
    half = stats.t.ppf(0.975, dof) * se
    return a, (max(a - half, 0.0), a + half)


def _flat_height(positions: np.ndarray, diameters: np.ndarray, p: DemParameters,
                 phi: float) -> float:
    volume = float((math.pi / 6 * diameters**3).sum())
    return volume / (phi * p.area)


def janssen_test(p: DemParameters, packing: Packing, *, stages: int = 8,
                 wall_speed: float | None = None, relax_time: float = 0.05,
                 measure_time: float = 0.05, threads: int = 1, on_block=None,
                 snapshot=None) -> JanssenTest:
    """Apparent mass against fill height, from the full packing down to ~2 grain layers."""
    if stages < 3:
        raise ValueError("at least 3 stages are needed to fit a Janssen length")
    speed = wall_speed if wall_speed is not None else 0.05 * p.diameter / measure_time
    phi = packing.packing_fraction
    top = float(packing.positions[:, 2].max())
    cuts = np.linspace(top + 1e-9, 2.0 * p.diameter, stages)
    results: list[JanssenStage] = []
    with Column(p, packing.positions, packing.diameters, packing.solid_density,
                threads=threads) as column:
        column.set_tube_velocity(speed)
        probes = Probes(column)
        for cut in cuts:
            column.delete_above(float(cut))
            column.relax(max_time=relax_time, min_time=relax_time, on_block=on_block)
            samples, profiles = [], []
            start = column.session.time
            while column.session.time - start < measure_time - 1e-12:
                sample = column.run_block()
                samples.append(sample)
                profiles.append(probes.profile())
                if on_block is not None:
                    on_block(sample)
            profile = Profile.mean(profiles)
            profile.contacts = probes.profile(contacts=True).contacts
            x, dia, _ = column.state()
            results.append(JanssenStage(
                height=_flat_height(x, dia, p, phi), particles=len(dia),
                weight=column.weight,
                bottom_force=float(np.mean([s.bottom for s in samples])),
                wall_force=float(np.mean([s.tube for s in samples])), samples=samples,
                profile=profile))
            if snapshot is not None:
                snapshot(len(results) - 1, x, dia)
        steps = int(column.session.lmp.extract_global("ntimestep"))
        dt = column.dt
    h = np.array([s.height for s in results])
    ratio = np.array([s.apparent_mass_ratio for s in results])
    a, ci = fit_decay_rate(h, ratio)
    return JanssenTest(p, packing, results, a, ci, speed, steps, dt)


__all__ = ["JanssenTest", "JanssenStage", "fit_decay_rate", "janssen_test", "packing_fraction",
           "ratio_model"]
