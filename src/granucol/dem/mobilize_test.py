"""``dem mobilize``: the mobilization test on grains, pushed from the bottom or the top.

``up``, the upside-down test of thesis Fig 4.14: the column rests on the
bottom (the piston) with a dead weight on top (a rigid plate;
``loading.support`` x area when ``history.bottom`` is "support", plus the
part of ``history.preload`` not released). The tube slides down past the
fixed piston at a constant speed, which is the push from the bottom seen
from the piston.

``down``, the top push (Fig 6.16): a rigid plate on top is the piston. The
column was filled onto a bottom; ``history.preload`` is applied through the
plate as a dead load and ``history.release`` of it removed, then the plate
is held where it is and the bottom becomes what the continuum assumes at the
far end: with "support" a rigid disc held by the constant force
``loading.support`` x area (fixed until then), with "free" nothing (the
bottom plane is taken away and the column hangs on the wall). The plate then
moves down at a constant speed; the tube does not move, so the wall contacts
keep their history.

Forces on the grains are compression-positive here: piston force F = wall
friction + far-end force + weight (up) or - weight (down) at every output, up
to the inertia of the grains.

The mobilization force is the piston force at the onset of continuous
sliding: the first output after which the far end of the column keeps pace
with the piston (its slip relative to the tube grows by at least 80 % of the
push, within a stick-slip tolerance of 0.5 % of d) for the rest of the run.
The stick-slip band is the 5-95 % range of the piston force after the onset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.dem.column import Column, Packing, Sample
from granucol.dem.params import DemParameters
from granucol.results import Result

KEEP_PACE = 0.8
STICK_SLIP = 0.005  # of d


@dataclass
class MobilizeTest(Result):
    """The push on grains; ``to_dict()`` is the JSON of ``granucol dem mobilize`` (without
    ``resumed`` and the half-speed check, which belong to the command)."""

    params: DemParameters
    packing: Packing
    speed: float  # mm/s
    top_force: float  # N, the far end's constant load (top weight for up, support for down)
    displacement: np.ndarray  # mm
    piston: np.ndarray  # N
    wall: np.ndarray  # N (friction on the grains, + against the push)
    top: np.ndarray  # N (the far-end load on the grains, + against the push)
    slip: np.ndarray  # mm, the far end of the column relative to the tube
    samples: list[Sample]
    onset: int | None
    steps: int
    timestep: float
    history: list[dict] = field(default_factory=list)
    direction: str = "up"
    held: bool = True  # False: the column slid out when its bottom was taken away
    seconds: float = math.nan  # wall time of the push (the fill not included)
    #: what was scaled down to run this column (granucol.dem.reduced_case), None: nothing
    reduction: dict[str, Any] | None = None

    @property
    def force(self) -> float:
        if not self.held:
            return 0.0
        return float(self.piston[self.onset]) if self.onset is not None else math.nan

    @property
    def sigma_load(self) -> float:
        return self.force / self.params.area

    @property
    def band(self) -> tuple[float, float]:
        if self.onset is None or self.onset + 1 >= len(self.piston):
            return (math.nan, math.nan)
        after = self.piston[self.onset:]
        return (float(np.percentile(after, 5)), float(np.percentile(after, 95)))

    @property
    def max_overlap(self) -> float:
        return max(s.max_overlap for s in self.samples)

    @property
    def weight(self) -> float:
        return self.samples[-1].weight

    @property
    def weight_term(self) -> float:
        """The weight as the piston sees it: against an upward push, with a downward one."""
        return self.weight if self.direction == "up" else -self.weight

    def inertial_number(self) -> float:
        """I = (v / d) d sqrt(rho_s / P): the shear rate of a slip layer one grain thick at the
        wall, P the mean axial stress at the onset (or the end)."""
        if not len(self.piston):
            return math.nan
        i = self.onset if self.onset is not None else len(self.piston) - 1
        pressure = 0.5 * (self.piston[i] + self.top_force) / self.params.area * 1e6  # Pa
        if pressure <= 0:
            return math.inf
        return self.speed * 1e-3 * math.sqrt(self.packing.solid_density / pressure)

    def static_residual(self) -> np.ndarray:
        """F - friction - far-end force -+ weight at every output (N): the grains' inertia."""
        return self.piston - self.wall - self.top - self.weight_term

    def balance_errors(self) -> tuple[float, float]:
        """Largest relative errors: engine force sum, and static balance F = friction +
        far-end force +- weight (the inertia of the grains), over the piston force."""
        scale = np.maximum(np.abs(self.piston), self.weight)
        engine = max((abs(s.bottom + s.tube + s.plate + s.disc - s.weight - s.total) / sc
                      for s, sc in zip(self.samples, scale, strict=True)), default=0.0)
        static = np.abs(self.static_residual()) / scale
        return float(engine), float(static.max(initial=0.0))

    def to_dict(self) -> dict[str, Any]:
        p = self.params
        engine, static = self.balance_errors()
        low, high = self.band
        far = "top_weight" if self.direction == "up" else "bottom_support"
        return {
            "particles": self.packing.particles,
            "force": self.force,
            "sigma_load": self.sigma_load,
            "curve": {"displacement": self.displacement.tolist(),
                      "force": self.piston.tolist(), "wall_friction": self.wall.tolist(),
                      "far_end_force": self.top.tolist(), "slip": self.slip.tolist()},
            "inertial_number": self.inertial_number(),
            "max_overlap": self.max_overlap,
            "direction": self.direction, "held": self.held,
            "reduced": self.reduction is not None, "reduction": self.reduction,
            "unit_weight_used": p.unit_weight, "unit_weight_source": p.unit_weight_source,
            "stick_slip_band": [low, high],
            "force_max": float(self.piston.max()) if len(self.piston) else 0.0,
            "sliding": self.onset is not None,
            "weight": self.weight, "far_end": far, "far_end_force_constant": self.top_force,
            "top_force": self.top_force if self.direction == "up" else 0.0,
            "support_force": self.top_force if self.direction == "down" else 0.0,
            "speed": self.speed,
            "force_balance_error": engine, "static_balance_error": static,
            "history": self.history, "height": self.packing.height,
            "radius": p.radius, "diameter": p.diameter,
            "stiffness": p.stiffness, "timestep": self.timestep, "steps": self.steps,
            "seed": p.seed,
            "units": {"force": "N", "sigma_load": "MPa", "displacement": "mm",
                      "speed": "mm/s", "max_overlap": "fraction of the mean diameter",
                      "height": "mm", "radius": "mm", "diameter": "mm", "stiffness": "N/mm",
                      "timestep": "s"},
        }


def sliding_onset(displacement: np.ndarray, slip: np.ndarray, tolerance: float,
                  keep_pace: float = KEEP_PACE, min_run: float = 0.0,
                  force: np.ndarray | None = None) -> int | None:
    """First index after which the slip keeps pace with the push for the rest of the record
    (slip_j - slip_i >= keep_pace (u_j - u_i) - tolerance for every j > i), with at least
    ``min_run`` of push after it and, given ``force``, a force there of at least 90 % of the
    median force after it (the force has stopped rising)."""
    u = np.asarray(displacement, float)
    s = np.asarray(slip, float)
    for i in range(len(u) - 1):
        if u[-1] - u[i] < min_run:
            return None
        if force is not None and force[i] < 0.9 * np.median(force[i:]):
            continue
        if np.all(s[i + 1:] - s[i] >= keep_pace * (u[i + 1:] - u[i]) - tolerance):
            return i
    return None


def default_speed(p: DemParameters, packing: Packing, inertial: float) -> float:
    """Push speed (mm/s) of inertial number ``inertial`` at the mean axial stress, taken as
    half the loaded end's, which expected_stress oversizes 4 x."""
    pressure = max(p.expected_stress / 8, 1e-9) * 1e6  # Pa
    return inertial * math.sqrt(pressure / packing.solid_density) * 1e3


def _stage(name: str, top_force: float, sample: Sample, **extra) -> dict:
    return {"stage": name, "top_force": top_force, "bottom_reaction": sample.bottom + sample.disc,
            "wall_friction_force": sample.tube, **extra}


def mobilize_test(p: DemParameters, packing: Packing, *, direction: str = "up",
                  top_stress: float = 0.0, support: float | None = 0.0, preload: float = 0.0,
                  release: float = 1.0, speed: float | None = None, inertial: float = 1e-3,
                  max_displacement: float | None = None, slide: float | None = None,
                  threads: int = 1, on_block=None, output_every: int = 200) -> MobilizeTest:
    """Push the column up from the bottom (``up``: the tube slides down at ``speed`` mm/s,
    ``top_stress`` the dead load on top, ``preload`` applied through it first) or down from
    the top (``down``: ``preload`` MPa applied and ``release`` of it removed through the top
    plate, then the bottom held by ``support`` MPa, or taken away when ``support`` is None,
    and the plate pushed down at ``speed``)."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    speed = default_speed(p, packing, inertial) if speed is None else speed
    slide = 0.1 * p.diameter if slide is None else slide
    if max_displacement is None:
        max_displacement = 0.03 * packing.height + 0.5 * p.diameter
    if direction == "up":
        return _push_up(p, packing, top_stress, preload, speed, max_displacement, slide,
                        threads, on_block, output_every)
    return _push_down(p, packing, support, preload, release, speed, max_displacement, slide,
                      threads, on_block, output_every)


def _push_up(p, packing, top_stress, preload, speed, max_displacement, slide, threads,
             on_block, output_every) -> MobilizeTest:
    area = p.area
    top_force = top_stress * area
    preload_force = preload * area
    plate = top_force > 0 or preload_force > 0
    history: list[dict] = []
    with Column(p, packing.positions, packing.diameters, packing.solid_density, plate=plate,
                threads=threads, output_every=output_every,
                box_top=float(packing.positions[:, 2].max()) + 6 * p.diameter) as column:
        if plate:
            stages = [("preload", preload_force)] if preload_force > 0 else []
            stages.append(("top weight", top_force))
            for name, force in stages:
                column.set_plate_force(-force)
                sample = column.relax(max_time=0.5, min_time=0.05, on_block=on_block)
                history.append(_stage(name, force, sample, top_stress=force / area))
        else:
            column.relax(max_time=0.2, min_time=0.02, on_block=on_block)
        column.set_tube_velocity(-speed)
        z0 = column.sample().top_z
        samples, u, slip, onset = _push(column, speed, max_displacement, slide, on_block,
                                        lambda s: s.top_z - z0, lambda s: s.bottom)
        steps = int(column.session.lmp.extract_global("ntimestep"))
        dt = column.dt
    return MobilizeTest(
        params=p, packing=packing, speed=speed, top_force=top_force,
        displacement=np.array(u), piston=np.array([s.bottom for s in samples]),
        wall=np.array([-s.tube for s in samples]), top=np.array([-s.plate for s in samples]),
        slip=np.array(slip), samples=samples, onset=onset, steps=steps, timestep=dt,
        history=history, direction="up")


def _push(column: Column, speed: float, max_displacement: float, slide: float, on_block,
          rise, piston) -> tuple[list[Sample], list[float], list[float], int | None]:
    """Run blocks at the push ``speed`` until the onset of continuous sliding has been
    followed by ``slide`` mm of push, or ``max_displacement``; ``rise(sample)`` is the far
    end's displacement along the push in the lab frame, ``piston(sample)`` the force."""
    samples: list[Sample] = []
    t0 = column.session.time
    u: list[float] = []
    slip: list[float] = []
    tol = STICK_SLIP * column.p.diameter
    while True:
        sample = column.run_block()
        samples.append(sample)
        u.append(speed * (sample.time - t0))
        slip.append(rise(sample) + (u[-1] if column.tube_velocity else 0.0))
        if on_block is not None:
            on_block(sample)
        if u[-1] >= max_displacement:
            break
        if len(u) % 5 == 0:
            forces = np.array([piston(s) for s in samples])
            if sliding_onset(np.array(u), np.array(slip), tol, min_run=slide,
                             force=forces) is not None:
                break
    onset = sliding_onset(np.array(u), np.array(slip), tol, min_run=min(slide, u[-1] / 4),
                          force=np.array([piston(s) for s in samples]))
    return samples, u, slip, onset


def seating_force(p: DemParameters, packing: Packing) -> float:
    """N: the weight of one layer of grains, the least dead load that seats the top plate."""
    return packing.weight / max(packing.height, p.diameter) * p.diameter


def _push_down(p, packing, support, preload, release, speed, max_displacement, slide, threads,
               on_block, output_every) -> MobilizeTest:
    area = p.area
    preload_force = preload * area
    residual = (1.0 - release) * preload_force
    seat = seating_force(p, packing)
    history: list[dict] = []
    held = True
    d = p.diameter
    with Column(p, packing.positions, packing.diameters, packing.solid_density, plate=True,
                disc=support is not None, threads=threads, output_every=output_every,
                box_top=float(packing.positions[:, 2].max()) + 6 * d,
                box_bottom=-(max_displacement + 4 * d)) as column:
        column.set_plate_force(-seat)
        sample = column.relax(max_time=0.3, min_time=0.03, on_block=on_block)
        history.append(_stage("seat", seat, sample, top_stress=seat / area))
        if preload_force > 0:
            column.set_plate_force(-preload_force)
            sample = column.relax(max_time=0.5, min_time=0.05, on_block=on_block)
            history.append(_stage("preload", preload_force, sample, top_stress=preload))
            column.set_plate_force(-max(residual, seat))
            sample = column.relax(max_time=0.5, min_time=0.05, on_block=on_block)
            history.append(_stage("release", residual, sample,
                                  top_stress=residual / area))
        before = column.sample()
        column.move_plate(0.0)  # the piston holds its place from here on
        if support is not None:
            column.set_disc_force(support * area)
            sample = column.relax(max_time=0.3, min_time=0.03, on_block=on_block)
            history.append(_stage("support", -sample.plate, sample,
                                  top_stress=-sample.plate / area,
                                  support_force=support * area))
        else:
            column.remove_bottom()
            sample = column.relax(max_time=0.3, min_time=0.05, on_block=on_block)
            drop = before.bottom_z - sample.bottom_z
            held = column.settled(sample) and drop < 0.5 * d
            history.append(_stage("bottom removed", -sample.plate, sample,
                                  top_stress=-sample.plate / area, bottom_drop=drop,
                                  held=held))
        samples: list[Sample] = []
        u: list[float] = []
        slip: list[float] = []
        onset = None
        if held:
            column.move_plate(-speed)
            zb = column.sample().bottom_z
            samples, u, slip, onset = _push(column, speed, max_displacement, slide, on_block,
                                            lambda s: zb - s.bottom_z, lambda s: -s.plate)
        else:
            samples = [sample]
            u, slip = [0.0], [0.0]
        steps = int(column.session.lmp.extract_global("ntimestep"))
        dt = column.dt
    return MobilizeTest(
        params=p, packing=packing, speed=speed,
        top_force=0.0 if support is None else support * area,
        displacement=np.array(u), piston=np.array([-s.plate for s in samples]),
        wall=np.array([s.tube for s in samples]),
        top=np.array([s.disc + s.bottom for s in samples]), slip=np.array(slip),
        samples=samples, onset=onset, steps=steps, timestep=dt, history=history,
        direction="down", held=held)
