"""The way to the real grains: the DEM's coarse-graining study, stored
(:mod:`granucol.studies.coarse_graining`), with its extrapolation to ``dem.real_diameter``.
A stored study: nothing of it enters the reproduction table, which holds numbers of this run."""

from __future__ import annotations

from granucol.cases import Case
from granucol.report.model import Section

#: the quantities of the tables, with their labels
LABELS = {"mu_K_effective": "effective mu K of the push", "force": "F_mob [N]",
          "force_onset": "onset force [N]",
          "wall_radial_stress_rise": "wall radial stress rise (onset / before)",
          "K_before": "K = sigma_r(wall) / sigma_z before the push",
          "packing_fraction": "packing fraction", "coordination_number": "coordination number"}


def _num(value, spec: str = ".4g") -> str:
    """A number of the stored JSON (NaN stored as null) for a table cell."""
    return "-" if value is None or value != value else format(value, spec)


def _interval(s: dict) -> str:
    if s["std"] is None or s["std"] != s["std"]:
        return _num(s["mean"])
    return f"{_num(s['mean'])} +- {_num(s['std'], '.2g')}"


def _grains(study: dict) -> str:
    from granucol.studies.coarse_graining import rolling_friction

    mu_r = rolling_friction(study)
    if not mu_r:
        return "smooth spheres"
    return f"rolling resistance mu_r = {mu_r:g} (the case's friction angle)"


def _tables(sec: Section, study: dict) -> None:
    """The per-diameter table, the extrapolation table and the figure of one study."""
    from granucol.plots.dem import coarse_graining as figure

    target = study["real_diameter"]
    grains = _grains(study)
    header = ["d [mm]", "R / d", "grains"] + [LABELS[k] for k in LABELS] + ["s (all seeds)"]
    body = [[f"{r['diameter']:g}", f"{study['radius'] / r['diameter']:.3g}",
             f"{r['particles']:.0f}"] + [_interval(r[k]) for k in LABELS]
            + [f"{r['seconds']:.0f}"] for r in study["per_diameter"]]
    sec.tables.append((f"{grains}: each diameter, mean +- standard deviation over the "
                       "packings", header, body))
    body = []
    for key, label in LABELS.items():
        line = study["extrapolation"][key]
        lo, hi = line["ci95"]
        s_lo, s_hi = line["slope_ci95"]
        known = s_lo is not None and s_hi is not None
        matters = ("yes" if (s_lo > 0 or s_hi < 0) else "not within the scatter") if known \
            else "-"
        body.append([label, _num(line["value"]), f"[{_num(lo)}, {_num(hi)}]",
                     f"{_num(line['slope'], '.3g')} [{_num(s_lo, '.3g')}, {_num(s_hi, '.3g')}]",
                     matters])
    sec.tables.append((f"{grains}: extrapolated to the real grains, d = {target:g} mm",
                       ["quantity", f"at {target:g} mm", "95 % interval",
                        "slope per mm [95 %]", "d matters"], body))
    sec.figures.append((f"{grains}: each packing's value against the grain diameter, the line "
                        f"in d and its value at {target:g} mm", figure(study)))


def dem_coarse_section(case: Case, quick: bool = False) -> Section:
    from granucol.studies.coarse_graining import STORED, stored_study

    studies = [s for s in (stored_study(name) for name in STORED) if s is not None]
    if not studies:
        return Section("The way to the real grains (DEM coarse graining)",
                       "The stored study has not been generated: python -m "
                       "granucol.studies.coarse_graining.")
    study = studies[0]
    target = study["real_diameter"]
    real = study["real_grains"]
    radius = study["radius"]
    diameters = ", ".join(f"{d:g}" for d in study["diameters"])
    ratios = ", ".join(f"{radius / d:.3g}" for d in study["diameters"])
    kinds = " and ".join(_grains(s) for s in studies)
    text = (
        f"The stored studies (python -m granucol.studies.coarse_graining NAME; the command "
        f"for any case: granucol dem coarse-grain), {kinds}: the reference tube "
        f"R = {radius:g} mm, shortened to L = {study['length']:g} mm so that its finest "
        f"grains run here, pushed {study['direction']} with no top weight at inertial number "
        f"{study['inertial_number']:g}, {study['seeds']} packings at each diameter "
        f"{diameters} mm (R / d = {ratios}; the real grains {radius / target:.3g}). Each "
        f"number is a least-squares line in d through every packing, read at d = {target:g} "
        f"mm with its 95 % interval (Student t); the slope's interval says whether the grain "
        f"size matters within the seed scatter. The real grains in the full reference "
        f"column: about {real['grains']:,} grains, {real['core_hours']:.3g} core-hours at the "
        f"measured throughput ({real['core_hours'] / 64:.3g} h on 64 ranks at perfect "
        f"scaling). The case's own L = {case.column.length:g} mm runs with granucol dem "
        f"coarse-grain --case {case.name} (or dem export on a cluster)."
    )
    sec = Section("The way to the real grains (DEM coarse graining)", text)
    for one in studies:
        _tables(sec, one)
    return sec
