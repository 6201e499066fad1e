"""What ``granucol dem janssen|mobilize`` print and write beside the JSON: the text, the
netCDF datasets with the profiles, the seed scatter and the progress line."""

from __future__ import annotations

import math

from granucol.cli.common import Outputs, console, print_written


class Bar:
    """The progress line: the grains, the simulated time and the bottom force."""

    def __init__(self, bar, label: str, grains: int | None = None):
        self.bar, self.label, self.grains = bar, label, grains
        self.task = bar.add_task(label, total=None)

    def __call__(self, sample) -> None:
        grains = f"{self.grains:,} grains, " if self.grains else ""
        self.bar.update(
            self.task,
            advance=1,
            description=(
                f"{self.label}: {grains}{sample.time:.4f} s simulated, bottom {sample.bottom:.4g} N"
            ),
        )


def resumed_note(payload: dict) -> str:
    done = payload.get("resumed") or []
    return f" (resumed: {', '.join(done)} read from --out)" if done else ""


def _fmt(value, spec: str = ".4g") -> str:
    return "n/a" if value is None or not math.isfinite(value) else format(value, spec)


def render_scatter(con, scatter: dict | None, keys: list[tuple[str, str]]) -> None:
    if not scatter:
        return
    con.print(
        f"  seed scatter over {scatter['n']} packings (seeds "
        f"{', '.join(str(s) for s in scatter['seeds'])}):"
    )
    for key, label in keys:
        s = scatter[key]
        con.print(
            f"    {label}: mean {_fmt(s['mean'])}, std {_fmt(s['std'])} "
            f"({_fmt(100 * s['relative_spread'], '.1f')} %), range "
            f"[{_fmt(s['min'])}, {_fmt(s['max'])}]"
        )


def janssen_dataset(result, case_name: str):
    import numpy as np

    from granucol.dem.outputs import samples_dataset, with_profiles

    samples = result.samples
    ds = samples_dataset(
        samples, np.arange(len(samples)), "output", {"test": "dem janssen", "case": case_name}
    )
    profile = result.stages[0].profile
    wall = result.wall_fields()
    attrs = {k: wall[k] for k in ("K", "wall_friction", "mu_K_wall", "coordination_number")}
    attrs["mu_K"] = result.mu_K
    return with_profiles(
        ds,
        {"full": profile} if profile is not None else {},
        {k: v for k, v in attrs.items() if math.isfinite(v)},
    )


def mobilize_dataset(result, case_name: str):
    from granucol.dem.outputs import samples_dataset, with_profiles

    ds = samples_dataset(
        result.samples,
        result.displacement,
        "displacement",
        {"test": "dem mobilize", "case": case_name, "push_speed_mm_s": result.speed},
    )
    if len(result.wall_normal) == len(result.displacement):
        ds["wall_normal_force"] = ("displacement", result.wall_normal)
    attrs = {
        "wall_radial_stress_rise": result.wall_stress_rise("onset"),
        "wall_radial_stress_rise_mobilized": result.wall_stress_rise("mobilized"),
    }
    return with_profiles(ds, result.profiles, {k: v for k, v in attrs.items() if math.isfinite(v)})


def render_janssen(payload: dict, case, outputs: Outputs) -> None:
    con = console()
    lo, hi = payload["mu_K_ci"]
    cf = payload["closed_form"]
    con.print(
        f"DEM Janssen test of '{case.name}': {payload['particles']} grains, "
        f"R = {case.column.radius:g} mm, d = {case.dem.diameter:g} mm"
    )
    con.print(
        f"  Janssen length {payload['janssen_length']:.4g} mm, mu K = "
        f"{payload['mu_K']:.4f} [{lo:.4f}, {hi:.4f}] (95 %); closed form with "
        f"K = {cf['K']:.4f}, mu = {cf['mu']:g}: mu K = {cf['mu_K_assumed']:.4f}"
    )
    con.print(
        f"  the wall: K = sigma_r / sigma_z = {_fmt(payload['K'])}, wall friction "
        f"tau / sigma_r = {_fmt(payload['wall_friction'])} (mu K of the wall "
        f"{_fmt(payload['mu_K_wall'])}); packing fraction "
        f"{payload['packing_fraction']:.3f}, coordination number "
        f"{_fmt(payload['coordination_number'], '.2f')}"
    )
    con.print(f"{'height [mm]':>12} {'mass [g]':>10} {'apparent [g]':>13}")
    curve = payload["curve"]
    for h, m, a in zip(curve["height"], curve["mass"], curve["apparent_mass"], strict=True):
        con.print(f"{h:12.2f} {m:10.3f} {a:13.3f}")
    con.print(
        f"  force balance {payload['force_balance_error']:.1e} (engine), "
        f"{payload['static_balance_error']:.1e} (static); max overlap "
        f"{100 * payload['max_overlap']:.2f} % of d; unit weight "
        f"{payload['unit_weight_source']}" + resumed_note(payload)
    )
    render_scatter(
        con,
        payload.get("seed_scatter"),
        [("mu_K", "mu K"), ("K", "K"), ("wall_friction", "wall friction")],
    )
    print_written(outputs)


def _force_line(payload: dict) -> str:
    lo, hi = payload["stick_slip_band"]
    state = "onset of continuous sliding" if payload["sliding"] else "NO continuous sliding"
    stopped = (
        "stopped rising"
        if payload["force_plateau"]
        else "still rising at the end of the push: the largest force"
    )
    if payload["reduced"]:
        force = (
            f"reduced column's force {payload['reduced_column_force']:.4g} N (not the "
            f"case's: sigma_load scaled at equal L/R gives about "
            f"{payload['case_force_estimate']:.4g} N)"
        )
    else:
        force = f"F_mob = {payload['force']:.4g} N"
    return (
        f"  {force} ({stopped}, at u = {payload['mobilized_displacement']:.3g} mm; "
        f"{state}: {_fmt(payload['force_onset'])} N there), sigma_load = "
        f"{payload['sigma_load']:.4g} MPa, stick-slip band [{lo:.4g}, {hi:.4g}] N"
    )


def render_mobilize(payload: dict, run, case_name: str, reduction, outputs: Outputs) -> None:
    con = console()
    far = (
        f"pushed up, top weight {payload['top_force']:.4g} N"
        if payload["direction"] == "up"
        else f"pushed down, bottom support {payload['support_force']:.4g} N"
        if run.history.bottom == "support"
        else "pushed down, free bottom"
    )
    con.print(
        f"DEM mobilization of '{case_name}' ({far}): {payload['particles']} grains, "
        f"R = {payload['radius']:g} mm, L = {payload['length']:g} mm (DEM height "
        f"{payload['height']:.1f} mm), d = {payload['diameter']:g} mm, weight "
        f"{payload['weight']:.4g} N"
    )
    if reduction is not None:
        con.print(
            f"  reduced: R {reduction['column.radius'][0]:g} -> "
            f"{reduction['column.radius'][1]:g} mm, L {reduction['column.length'][0]:g}"
            f" -> {reduction['column.length'][1]:g} mm ({reduction['reason']})"
        )
    if not payload["held"]:
        con.print(
            "  the column is not held: it slid out when its bottom was taken away (F_mob = 0)"
        )
    con.print(_force_line(payload))
    before = payload["wall_stress_profile"].get("before", {})
    con.print(
        f"  the wall: sigma_r before the push {_fmt(before.get('sigma_r_mean'))} MPa "
        f"(K = {_fmt(before.get('K'), '.3f')}), rise at the onset "
        f"{_fmt(payload['wall_radial_stress_rise'], '.3f')}, at F_mob "
        f"{_fmt(payload['wall_radial_stress_rise_mobilized'], '.3f')}"
    )
    con.print(
        f"  push {payload['speed']:.3g} mm/s, inertial number "
        f"{payload['inertial_number']:.2e}, max overlap "
        f"{100 * payload['max_overlap']:.2f} % of d, static balance "
        f"{payload['static_balance_error']:.1e}" + resumed_note(payload)
    )
    if "force_half_speed" in payload:
        con.print(
            f"  half speed: F_mob = {payload['force_half_speed']:.4g} N "
            f"({100 * payload['speed_effect']:+.1f} %), inertial number "
            f"{payload['inertial_number_half_speed']:.2e}"
        )
    render_scatter(
        con,
        payload.get("seed_scatter"),
        [
            ("force", "F_mob [N]"),
            ("wall_radial_stress_rise", "wall stress rise"),
            ("K_before", "K before the push"),
        ],
    )
    print_written(outputs)
