"""Why the experiments are 3-5 times the models: each candidate mechanism side by side.

The thesis's mobilization tests gave loading-end stresses 3-5 times its Janssen, elastic and
cap models, scattered by 30 % within a day and 150 % between days (thesis section 6.3.3,
Figs 6.20-6.21). :func:`gap_table` computes, for a case, the mobilization stress of every
mechanism granucol models and its ratio to the support model (Janssen, thesis eq 6.7, at the
case's support stress), with the inputs each needs and which of them nobody measured:

* the support model: Janssen, FE elastic and FE cap;
* the held column: filled, preloaded by a spring, released fully, bottom free, for
  unloading-reloading Poisson ratios ``nu_ur`` in the granular range and preloads up to the
  thesis's crushing limit 0.2 MPa (FE and the slice model of
  :mod:`granucol.mobilization.history.slices`);
* a dilating wall: Delta r from 0 to 0.05 mm at psi = 15 deg (Janssen with the ICP rise
  4 G Delta r / D, FE elastic and FE cap);
* the DEM: the effective mu K of its push and of its Janssen test against the case's
  mu K, and what that exponent alone does to a column of the case's L / R.

:func:`verdict` then says, per mechanism, the largest ratio within its plausible inputs and
whether it reaches the measured band.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from granucol.results import Result

#: the measured mobilization stress over the models' (thesis section 6.3.3, Figs 6.20-6.21)
MEASURED_BAND = (3.0, 5.0)
#: the measured scatter: same day, different days (humidity) (thesis section 6.3.3)
MEASURED_SCATTER = (0.30, 1.50)
#: preloads of the held column (MPa): the thesis keeps stresses below 0.2 MPa (grain crushing)
PRELOADS = (0.1, 0.2)
#: unloading-reloading Poisson ratios: granular range 0.1-0.25, Hardening Soil default 0.2
NU_UR = (0.15, 0.2)
#: interface dilation Delta r (mm); about 0.02 mm for sand on a smooth shaft (ICP)
DILATION_LIMITS = (0.0, 0.01, 0.02, 0.05)
DILATION_ANGLE = 15.0
#: the mesh of the held-column rows (that of the stored history map)
HELD_MESH = {"mesh.nr": 8, "mesh.nz": 16}


@dataclass(frozen=True)
class GapRow:
    """One mechanism under one set of inputs: its sigma_load (MPa) and the ratio to the
    support model's. ``unmeasured`` names the inputs nobody measured for the thesis's tests."""

    mechanism: str
    model: str
    inputs: str
    unmeasured: str
    sigma_load: float | None
    ratio: float | None
    plausible: bool = True
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class GapTable(Result):
    """The rows of :func:`gap_table`, the reference (Janssen support model) and the verdict."""

    case: str
    reference: float
    rows: list[GapRow]
    verdicts: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"case": self.case, "reference_sigma_load": self.reference,
                "measured_band": list(MEASURED_BAND), "measured_scatter": list(MEASURED_SCATTER),
                "rows": [r.to_dict() for r in self.rows], "verdicts": self.verdicts,
                "units": {"sigma_load": "MPa", "reference_sigma_load": "MPa"}}


def _fem(case, overrides: dict[str, Any]) -> dict[str, Any]:
    from granucol.mobilization.fem import fem_mobilization

    return fem_mobilization(case.with_overrides(overrides)).to_dict()


def _mesh(case, fe_mesh: dict[str, int] | None) -> tuple[dict[str, int], str]:
    """The overrides and the label of the FE rows' mesh (None: the case's mobilization mesh)."""
    from granucol.mobilization.fem_result import MOBILIZATION_MESH

    if fe_mesh:
        return dict(fe_mesh), f"{fe_mesh['mesh.nr']} x {fe_mesh['mesh.nz']}"
    nr = case.mesh.nr or MOBILIZATION_MESH[0]
    nz = case.mesh.nz or MOBILIZATION_MESH[1]
    return {}, f"{nr} x {nz}"


def support_rows(case, reference: float, fe_mesh: dict[str, int] | None = None
                 ) -> list[GapRow]:
    """Janssen (eq 6.7), FE elastic and FE cap with the case's support stress."""
    mesh, label = _mesh(case, fe_mesh)
    support = f"support {case.loading.support:g} MPa"
    rows = [GapRow("support model", "Janssen (eq 6.7)", f"{support}, K {case.janssen.K}",
                   "the support stress", reference, 1.0)]
    for model in ("elastic", "cap"):
        s = _fem(case, {**mesh, "material.model": model})["sigma_load"]
        rows.append(GapRow("support model", f"FE {model} ({label})", support,
                           "the support stress", s, s / reference))
    return rows


def held_rows(case, reference: float, preloads: Sequence[float] = PRELOADS,
              nu_ur: Sequence[float] = NU_UR) -> list[GapRow]:
    """The held free-bottom column after a full release, FE (8 x 16) and the slice model, for
    the case's cap and the cap shaped to K0_nc = the Janssen K (``material.k0_nc``)."""
    from granucol.janssen.column import column_from_case

    k0 = column_from_case(case).K
    caps: list[tuple[str, dict[str, Any]]] = [("case's cap", {})]
    caps.append((f"cap at k0_nc = {k0:.3g}", {"material.k0_nc": round(float(k0), 4)}))
    rows = []
    for label, cap in caps:
        for nu in nu_ur:
            for p in preloads:
                over = {**HELD_MESH, **cap, "material.model": "cap", "material.nu": nu,
                        "history.preload": p, "history.release": 1.0, "history.bottom": "free"}
                d = _fem(case, over)
                sl = d["slice_history"]
                inputs = f"{label}, nu_ur {nu:g}, preload {p:g} MPa released, bottom free"
                unmeasured = "preload history, nu_ur" + (", K0_nc" if cap else "")
                for model, s, held in (("FE cap (8 x 16)", d["sigma_load"], d["held"]),
                                       ("slice model", sl["sigma_load"], sl["held"])):
                    value = s if held else 0.0
                    rows.append(GapRow("held column", model, inputs, unmeasured, value,
                                       value / reference, note="" if held else "not held"))
    return rows


def dilation_rows(case, reference: float, limits: Sequence[float] = DILATION_LIMITS,
                  angle: float = DILATION_ANGLE, fe_mesh: dict[str, int] | None = None
                  ) -> list[GapRow]:
    """A dilating wall: Janssen with the ICP rise and FE elastic / cap with the dilating
    contact, Delta r over ``limits`` (mm) at psi = ``angle`` (deg)."""
    from granucol.mobilization.janssen import janssen_mobilization

    mesh, label = _mesh(case, fe_mesh)
    rows = []
    for dr in limits:
        over = {"wall.dilation_angle": angle, "wall.dilation_limit": dr}
        inputs = f"psi {angle:g} deg, Delta r {dr:g} mm"
        unmeasured = "psi, Delta r, the support stress"
        j = janssen_mobilization(case.with_overrides(over))["sigma_load"]
        rows.append(GapRow("dilating wall", "Janssen + 4 G Delta r / D", inputs, unmeasured,
                           j, j / reference, plausible=dr <= 0.05))
        for model in ("elastic", "cap"):
            s = _fem(case, {**mesh, **over, "material.model": model})["sigma_load"]
            rows.append(GapRow("dilating wall", f"FE {model} ({label})", inputs, unmeasured, s,
                               s / reference, plausible=dr <= 0.05))
        # a preloaded cap column reloads elastically, but its wall dilated during the preload
        pre = {**HELD_MESH, **over, "material.model": "cap", "history.preload": PRELOADS[0],
               "history.release": 1.0}
        s = _fem(case, pre)["sigma_load"]
        rows.append(GapRow("dilating wall", "FE cap (8 x 16), preloaded",
                           f"{inputs}, preload {PRELOADS[0]:g} MPa released first",
                           unmeasured + ", preload history", s, s / reference,
                           plausible=dr <= 0.05))
    return rows


def dem_push_mu_k(data: dict[str, Any]) -> float | None:
    """The effective mu K of a stored DEM push (its forces over the column lengths, fitted by
    the Janssen law with weight: :func:`granucol.mobilization.measurements.fit_measurements`)."""
    import numpy as np

    from granucol.cases import load_case
    from granucol.mobilization.measurements import Measurements, fit_measurements

    pushes = [m for m in data.get("mobilization", []) if m.get("held") and m["sigma_load"] > 0]
    if len(pushes) < 2:
        return None
    case = load_case(data["case"], {"column.radius": data["radius"],
                                    "material.unit_weight": data["unit_weight_used"],
                                    "loading.direction": data["direction"]})
    top = np.full(len(pushes), float(data["top_stress"]))
    found = Measurements(path="the stored DEM push", length=np.array([m["length"] for m in pushes]),
                         sigma_load=np.array([m["sigma_load"] for m in pushes]), support=top,
                         series=tuple("DEM" for _ in pushes))
    return float(fit_measurements(case, found).mu_K.value)


def dem_rows(case, reference: float, data: dict[str, Any] | None = None) -> list[GapRow]:
    """The DEM's effective mu K (push and Janssen test) and the factor exp(2 (mu K_DEM - mu K)
    L / R) it alone gives a column of the case's L / R, from the stored DEM run."""
    from granucol.dem.report_data import report_data

    data = data if data is not None else report_data(case)
    law = data["janssen_law"]
    assumed = float(law["mu_K_assumed"])
    slope = 2.0 * case.column.length / case.column.radius
    grains = f"{data['diameter']:g} mm grains, R {data['radius']:g} mm"
    # the stored run's grains are coarse: 2.5 per radius against the real grains' 20 in the
    # case's tube; its mu K is not a plausible one of the real column (the coarse-graining
    # study's line falls with d), so its rows do not enter the verdict
    per_radius = data["radius"] / data["diameter"]
    real = case.column.radius / case.dem.real_diameter
    rows = []
    for model, mu_k in (("DEM push (effective mu K)", dem_push_mu_k(data)),
                        ("DEM Janssen test", float(data["janssen_test"]["mu_K"]))):
        if mu_k is None:
            continue
        factor = math.exp(slope * (mu_k - assumed))
        rows.append(GapRow("DEM", model, f"{grains}, mu K {mu_k:.3f} against {assumed:.3f}",
                           "particle friction, grain size", reference * factor, factor,
                           plausible=per_radius >= real,
                           note=f"exp(2 (mu K_DEM - mu K) L / R) at L / R = "
                                f"{case.column.length / case.column.radius:g}; R / d = "
                                f"{per_radius:.3g} (the real grains: {real:.3g})"))
    rows += coarse_graining_rows(case, reference, assumed, slope)
    rise = _wall_stress_rise(data)
    if rise is not None:
        rows.append(GapRow("DEM", "DEM wall radial stress at the onset / before the push",
                           grains, "particle friction, grain size", None, None,
                           note=f"wall_radial_stress_rise = {rise:.3g}"))
    return rows


def coarse_graining_rows(case, reference: float, assumed: float, slope: float,
                         study: dict[str, Any] | None = None) -> list[GapRow]:
    """The DEM's effective mu K at the real grains: a stored coarse-graining study's line in
    d (:mod:`granucol.studies.coarse_graining`; ``study``, else every stored one) read at
    ``dem.real_diameter``, and the factor exp(2 (mu K - mu K_case) L / R) it gives a column
    of the case's L / R."""
    from granucol.studies.coarse_graining import STORED, rolling_friction, stored_study

    studies = [study] if study is not None else [stored_study(name) for name in STORED]
    rows = []
    for one in (s for s in studies if s is not None):
        line = one["extrapolation"]["mu_K_effective"]
        coarse = max(one["per_diameter"], key=lambda row: row["diameter"])
        mu_k, (low, high) = line["value"], line["ci95"]
        factor = math.exp(slope * (mu_k - assumed))
        bounds = [math.exp(slope * (m - assumed)) for m in (low, high)]
        mu_r = rolling_friction(one)
        grains = f"rolling resistance {mu_r:g}" if mu_r else "smooth spheres"
        rows.append(GapRow(
            "DEM", f"DEM push at the real grains ({one['real_diameter']:g} mm), {grains}",
            f"mu K {mu_k:.3f} [{low:.3f}, {high:.3f}] against {assumed:.3f}",
            "the real grains extrapolated" + (", rolling resistance" if mu_r else ""),
            reference * factor, factor,
            note=f"coarse-graining line through R {one['radius']:g} mm, L "
                 f"{one['length']:g} mm, {' / '.join(f'{d:g}' for d in one['diameters'])} "
                 f"mm grains x {one['seeds']} seeds ({coarse['mu_K_effective']['mean']:.3f} "
                 f"with {coarse['diameter']:g} mm grains); exp(2 (mu K_DEM - mu K) L / R) at "
                 f"L / R = {case.column.length / case.column.radius:g}, 95 % "
                 f"{bounds[0]:.3g}-{bounds[1]:.3g}"))
    return rows


def _wall_stress_rise(data: dict[str, Any]) -> float | None:
    values = [m["wall_radial_stress_rise"] for m in data.get("mobilization", [])
              if m.get("wall_radial_stress_rise") is not None]
    return float(max(values)) if values else None


#: the models of the granular material itself (the elastic column and Janssen's prescribed
#: wall stress are bounds: a column that reloads elastically everywhere, a rigid rise)
MATERIAL_MODELS = ("FE cap", "slice model", "DEM")


def _largest(rows: Sequence[GapRow]) -> dict[str, Any] | None:
    ratios = [r for r in rows if r.plausible and r.ratio is not None]
    if not ratios:
        return None
    row = max(ratios, key=lambda r: r.ratio)
    return {"ratio": row.ratio, "by": row.model, "inputs": row.inputs,
            "unmeasured": row.unmeasured}


def verdict(rows: Sequence[GapRow]) -> list[dict[str, Any]]:
    """Per mechanism: the largest ratio over its plausible rows, by any model and by a model
    of the material (the cap, its slice model, the DEM), and whether each reaches the
    measured band's lower end (3)."""
    out = []
    for mechanism in dict.fromkeys(r.mechanism for r in rows):
        mine = [r for r in rows if r.mechanism == mechanism]
        best = _largest(mine)
        if best is None:
            continue
        material = _largest([r for r in mine if r.model.startswith(MATERIAL_MODELS)])
        out.append({"mechanism": mechanism, "largest_ratio": best["ratio"], "by": best["by"],
                    "inputs": best["inputs"], "unmeasured": best["unmeasured"],
                    "reaches_band": best["ratio"] >= MEASURED_BAND[0],
                    "material_model": material,
                    "material_model_reaches_band": (material is not None
                                                    and material["ratio"] >= MEASURED_BAND[0])})
    return out


def gap_table(case, *, dem: bool = True, fe_mesh: dict[str, int] | None = None,
              on_row: Callable[[str], None] | None = None) -> GapTable:
    """Every mechanism's mobilization stress and its ratio to Janssen's support model;
    ``fe_mesh`` (``{"mesh.nr": .., "mesh.nz": ..}``) for the support and dilating-wall FE rows
    (default the case's mobilization mesh; the held-column rows run on :data:`HELD_MESH`)."""
    from granucol.mobilization.janssen import janssen_mobilization

    reference = float(janssen_mobilization(case)["sigma_load"])
    rows: list[GapRow] = []
    steps: list[tuple[str, Callable[[], list[GapRow]]]] = [
        ("support model", lambda: support_rows(case, reference, fe_mesh)),
        ("held column", lambda: held_rows(case, reference)),
        ("dilating wall", lambda: dilation_rows(case, reference, fe_mesh=fe_mesh)),
    ]
    if dem:
        steps.append(("DEM", lambda: dem_rows(case, reference)))
    for name, step in steps:
        if on_row is not None:
            on_row(name)
        rows += step()
    return GapTable(case.name, reference, rows, verdict(rows))
