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

The mobilization force F_mob is read where the piston force has stopped
rising (:mod:`granucol.dem.plateau`: the largest force up to the end of the
first ``plateau_travel`` of push, 0.5 d by default, over which it did not rise
by more than 2 %); the push runs until that travel is covered after the onset
of continuous sliding (the first output after which the far end keeps pace
with the piston: its slip relative to the tube grows by at least 80 % of the
push, within a stick-slip tolerance of 0.5 % of d, for the rest of the run),
or to ``max_displacement``. The stick-slip band is the 5-95 % range of the
piston force after the onset. The wall's profiles (:mod:`granucol.dem.profiles`)
are kept before the push, at the onset and at F_mob.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granucol.dem.column import QUASI_STATIC_SKIN, Column, Packing, Sample
from granucol.dem.mobilize_result import MobilizeTest
from granucol.dem.params import DemParameters
from granucol.dem.plateau import (
    KEEP_PACE,
    PLATEAU_RISE,
    PLATEAU_TRAVEL,
    PlateauSearch,
    mobilized,
    sliding_onset,
)
from granucol.dem.profiles import Probes, Profile

STICK_SLIP = 0.005  # of d
#: outputs between the checks of the stopping rule
CHECK_EVERY = 5

__all__ = ["KEEP_PACE", "STICK_SLIP", "MobilizeTest", "default_speed", "mobilize_test",
           "seating_force", "sliding_onset"]


@dataclass(frozen=True)
class _Push:
    """How a push runs and stops (mm, mm/s)."""

    speed: float
    max_displacement: float
    slide: float  # least push after the onset of sliding
    travel: float  # the F_mob rule's travel
    rise: float  # and its tolerance
    on_block: object = None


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
                  plateau_travel: float | None = None, plateau_rise: float = PLATEAU_RISE,
                  threads: int = 1, on_block=None, output_every: int = 200) -> MobilizeTest:
    """Push the column up from the bottom (``up``: the tube slides down at ``speed`` mm/s,
    ``top_stress`` the dead load on top, ``preload`` applied through it first) or down from
    the top (``down``: ``preload`` MPa applied and ``release`` of it removed through the top
    plate, then the bottom held by ``support`` MPa, or taken away when ``support`` is None,
    and the plate pushed down at ``speed``). The push stops once F_mob is decided
    (``plateau_travel`` mm, default 0.5 d, without a rise above ``plateau_rise``) and the
    column slides, or at ``max_displacement`` (default 0.03 L + 1.5 d)."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    travel = PLATEAU_TRAVEL * p.diameter if plateau_travel is None else plateau_travel
    if max_displacement is None:
        max_displacement = 0.03 * packing.height + 1.5 * p.diameter
    push = _Push(speed=default_speed(p, packing, inertial) if speed is None else speed,
                 max_displacement=max_displacement,
                 slide=0.1 * p.diameter if slide is None else slide, travel=travel,
                 rise=plateau_rise, on_block=on_block)
    if direction == "up":
        result = _push_up(p, packing, top_stress, preload, push, threads, output_every)
    else:
        result = _push_down(p, packing, support, preload, release, push, threads,
                            output_every)
    result.plateau_travel, result.plateau_rise = travel, plateau_rise
    return result


def _push_up(p, packing, top_stress, preload, push: _Push, threads, output_every
             ) -> MobilizeTest:
    area = p.area
    top_force = top_stress * area
    preload_force = preload * area
    plate = top_force > 0 or preload_force > 0
    history: list[dict] = []
    on_block = push.on_block
    with Column(p, packing.positions, packing.diameters, packing.solid_density, plate=plate,
                threads=threads, output_every=output_every, skin=QUASI_STATIC_SKIN,
                box_top=float(packing.positions[:, 2].max()) + 6 * p.diameter) as column:
        probes = Probes(column)
        if plate:
            stages = [("preload", preload_force)] if preload_force > 0 else []
            stages.append(("top weight", top_force))
            for name, force in stages:
                column.set_plate_force(-force)
                sample = column.relax(max_time=0.5, min_time=0.05, on_block=on_block)
                history.append(_stage(name, force, sample, top_stress=force / area))
        else:
            column.relax(max_time=0.2, min_time=0.02, on_block=on_block)
        before = probes.profile(contacts=True)
        column.set_tube_velocity(-push.speed)
        z0 = column.sample().top_z
        run = _run(column, probes, push, lambda s: s.top_z - z0, lambda s: s.bottom)
        steps = int(column.session.lmp.extract_global("ntimestep"))
        dt = column.dt
    samples = run["samples"]
    return MobilizeTest(
        params=p, packing=packing, speed=push.speed, top_force=top_force,
        displacement=np.array(run["u"]), piston=np.array([s.bottom for s in samples]),
        wall=np.array([-s.tube for s in samples]), top=np.array([-s.plate for s in samples]),
        slip=np.array(run["slip"]), samples=samples, onset=run["onset"], steps=steps,
        timestep=dt, history=history, direction="up", wall_normal=run["wall_normal"],
        profiles={"before": before, **run["profiles"]})


def _run(column: Column, probes: Probes, push: _Push, rise, piston) -> dict:
    """Run blocks at the push speed until F_mob is decided (:class:`PlateauSearch`) and the
    column slides continuously with ``push.slide`` of push after the onset, or to
    ``push.max_displacement``; ``rise(sample)`` is the far end's displacement along the push
    in the lab frame, ``piston(sample)`` the force. Returns the samples, the push ``u``, the
    ``slip``, the ``onset`` and the wall's ``profiles`` at the onset and at F_mob."""
    samples: list[Sample] = []
    profiles: list[Profile] = []
    forces: list[float] = []
    t0 = column.session.time
    u: list[float] = []
    slip: list[float] = []
    tol = STICK_SLIP * column.p.diameter
    search = PlateauSearch(push.travel, push.rise)
    while True:
        sample = column.run_block()
        samples.append(sample)
        profiles.append(probes.profile())
        forces.append(piston(sample))
        u.append(push.speed * (sample.time - t0))
        slip.append(rise(sample) + (u[-1] if column.tube_velocity else 0.0))
        if push.on_block is not None:
            push.on_block(sample)
        if u[-1] >= push.max_displacement:
            break
        if len(u) % CHECK_EVERY == 0 and search.check(u, forces) is not None and (
                sliding_onset(u, slip, tol, min_run=push.slide, force=forces) is not None):
            break
    onset = sliding_onset(np.array(u), np.array(slip), tol, min_run=min(push.slide, u[-1] / 4),
                          force=np.array(forces))
    peak = mobilized(u, forces, push.travel, push.rise)[0]
    states = {"mobilized": profiles[peak]}
    if onset is not None:
        states["onset"] = profiles[onset]
    return {"samples": samples, "u": u, "slip": slip, "onset": onset,
            "wall_normal": np.array([q.wall_normal.sum() for q in profiles]),
            "profiles": {k: states[k] for k in ("onset", "mobilized") if k in states}}


def seating_force(p: DemParameters, packing: Packing) -> float:
    """N: the weight of one layer of grains, the least dead load that seats the top plate."""
    return packing.weight / max(packing.height, p.diameter) * p.diameter


def _history_down(column: Column, p, packing, preload, release, area, on_block
                  ) -> list[dict]:
    """Seat the plate, apply and release the preload through it; the stages."""
    seat = seating_force(p, packing)
    preload_force = preload * area
    residual = (1.0 - release) * preload_force
    column.set_plate_force(-seat)
    sample = column.relax(max_time=0.3, min_time=0.03, on_block=on_block)
    history = [_stage("seat", seat, sample, top_stress=seat / area)]
    if preload_force > 0:
        column.set_plate_force(-preload_force)
        sample = column.relax(max_time=0.5, min_time=0.05, on_block=on_block)
        history.append(_stage("preload", preload_force, sample, top_stress=preload))
        column.set_plate_force(-max(residual, seat))
        sample = column.relax(max_time=0.5, min_time=0.05, on_block=on_block)
        history.append(_stage("release", residual, sample, top_stress=residual / area))
    return history


def _far_end_down(column: Column, support, area, d, on_block) -> tuple[bool, Sample, dict]:
    """Hold the piston, then the bottom disc on the constant support, or the bottom taken
    away: (held, the last sample, the stage)."""
    before = column.sample()
    column.move_plate(0.0)  # the piston holds its place from here on
    if support is not None:
        column.set_disc_force(support * area)
        sample = column.relax(max_time=0.3, min_time=0.03, on_block=on_block)
        return True, sample, _stage("support", -sample.plate, sample,
                                    top_stress=-sample.plate / area,
                                    support_force=support * area)
    column.remove_bottom()
    sample = column.relax(max_time=0.3, min_time=0.05, on_block=on_block)
    drop = before.bottom_z - sample.bottom_z
    held = column.settled(sample) and drop < 0.5 * d
    return held, sample, _stage("bottom removed", -sample.plate, sample,
                                top_stress=-sample.plate / area, bottom_drop=drop, held=held)


def _push_down(p, packing, support, preload, release, push: _Push, threads, output_every
               ) -> MobilizeTest:
    area = p.area
    d = p.diameter
    with Column(p, packing.positions, packing.diameters, packing.solid_density, plate=True,
                disc=support is not None, threads=threads, output_every=output_every,
                skin=QUASI_STATIC_SKIN, box_top=float(packing.positions[:, 2].max()) + 6 * d,
                box_bottom=-(push.max_displacement + 4 * d)) as column:
        probes = Probes(column)
        history = _history_down(column, p, packing, preload, release, area, push.on_block)
        held, sample, stage = _far_end_down(column, support, area, d, push.on_block)
        history.append(stage)
        before = probes.profile(contacts=True)
        run = {"samples": [sample], "u": [0.0], "slip": [0.0], "onset": None, "profiles": {},
               "wall_normal": np.array([before.wall_normal.sum()])}
        if held:
            column.move_plate(-push.speed)
            zb = column.sample().bottom_z
            run = _run(column, probes, push, lambda s: zb - s.bottom_z, lambda s: -s.plate)
        steps = int(column.session.lmp.extract_global("ntimestep"))
        dt = column.dt
    samples = run["samples"]
    return MobilizeTest(
        params=p, packing=packing, speed=push.speed,
        top_force=0.0 if support is None else support * area,
        displacement=np.array(run["u"]), piston=np.array([-s.plate for s in samples]),
        wall=np.array([s.tube for s in samples]),
        top=np.array([s.disc + s.bottom for s in samples]), slip=np.array(run["slip"]),
        samples=samples, onset=run["onset"], steps=steps, timestep=dt, history=history,
        direction="down", held=held, wall_normal=run["wall_normal"],
        profiles={"before": before, **run["profiles"]})
