"""A folder of lab files -> fitted material -> a case file (``granucol fit all``).

The folder holds any of the standard file names (``friction.csv``,
``oedometer.csv``, ``triaxial.csv``, ``failure.csv``, ``flowmeter.csv``,
``weight_volume.csv``); each present file is fitted, and the case file gets
the keys those fits determine, inheriting everything else from a base case:

==================  =======================================  ====================
case key            from                                     file
==================  =======================================  ====================
material.E          unloading slope, eq 4.7                  triaxial.csv
material.nu         E and M, inverted eq 4.6                 triaxial + oedometer
material.phi        Mohr-Coulomb envelope                    failure.csv
material.cohesion   Mohr-Coulomb envelope (c >= 0)           failure.csv
material.cap.W, D   eq 4.14 on the integrated air flow       flowmeter.csv
material.k0_nc      average sigma_r / sigma_z (cap R for it)  friction.csv
wall.mu             eq 4.1, average of mu(axial stress)      friction.csv
material.unit_weight  eq 2.27 (dry density times g)          weight_volume.csv
==================  =======================================  ====================
"""

from __future__ import annotations

import datetime as _dt
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from granucol.cases import Case, load_case
from granucol.errors import InputError
from granucol.identification import elastic, failure, friction, hardening, weight_volume
from granucol.identification.stats import Estimate
from granucol.io import atomic_path

FILES = {
    "friction": "friction.csv",
    "oedometer": "oedometer.csv",
    "triaxial": "triaxial.csv",
    "failure": "failure.csv",
    "flowmeter": "flowmeter.csv",
    "weight_volume": "weight_volume.csv",
}


@dataclass
class LabFit:
    folder: Path
    fits: dict[str, Any] = field(default_factory=dict)
    nu: Estimate | None = None
    cap_calibration: Any = None  # cap.CapCalibration against the oedometer curve
    cap_comparison: dict[str, Any] | None = None
    cap_from: str = "flowmeter"  # which W, D go into the case file
    dp_matching: str | None = None  # written to the case when chosen explicitly
    k0_nc: Any = None  # k0_nc.K0ncStep: K of friction.csv and the cap's R for it

    def case_values(self) -> dict[str, tuple[Any, str, Estimate | None, str]]:
        """dotted key -> (TOML value, unit suffix, estimate, source file)."""
        out: dict[str, tuple[Any, str, Estimate | None, str]] = {}
        f = self.fits
        if "triaxial" in f:
            out["material.E"] = (f["triaxial"].modulus.value, "MPa", f["triaxial"].modulus,
                                 FILES["triaxial"])
        if self.nu is not None:
            out["material.nu"] = (self.nu.value, "", self.nu,
                                  f"{FILES['triaxial']} + {FILES['oedometer']}")
        if "failure" in f:
            mc = f["failure"]
            out["material.phi"] = (mc.phi_deg.value, "deg", mc.phi_deg, FILES["failure"])
            out["material.cohesion"] = (mc.cohesion.value, "MPa", mc.cohesion, FILES["failure"])
        if self.cap_from == "oedometer" and self.cap_calibration is not None:
            cc = self.cap_calibration
            src = f"{FILES['oedometer']} (cap calibrated with the material-point driver)"
            out["material.cap.W"] = (cc.W.value, "", cc.W, src)
            out["material.cap.D"] = (cc.D.value, "1/MPa", cc.D, src)
            if cc.fit_R:
                out["material.cap.R"] = (cc.R.value, "", cc.R, src)
        elif "flowmeter" in f:
            h = f["flowmeter"]
            out["material.cap.W"] = (h.W.value, "", h.W, FILES["flowmeter"])
            out["material.cap.D"] = (h.D.value, "1/MPa", h.D, FILES["flowmeter"])
        if self.k0_nc is not None and self.k0_nc.calibration is not None:
            out["material.k0_nc"] = (self.k0_nc.k0_nc.value, "", self.k0_nc.k0_nc,
                                     self.k0_nc.source)
        if "friction" in f:
            out["wall.mu"] = (f["friction"].mu.value, "", f["friction"].mu, FILES["friction"])
        if self.dp_matching is not None:
            out["material.dp_matching"] = (self.dp_matching, "", None, "--matching")
        if "weight_volume" in f:
            wv = f["weight_volume"]
            out["material.unit_weight"] = (wv.density_g_per_cm3.value, "g/cm^3",
                                           wv.density_g_per_cm3, FILES["weight_volume"])
        return out

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {name: fit.to_dict() for name, fit in self.fits.items()}
        if self.nu is not None:
            d["poisson"] = {"nu": self.nu.value, "uncertainty": {"nu": self.nu.to_dict()}}
        if self.cap_calibration is not None:
            d["cap_calibration"] = self.cap_calibration.to_dict()
            d["cap_comparison"] = self.cap_comparison
        if self.k0_nc is not None:
            d["k0_nc"] = self.k0_nc.to_dict()
        d["cap_from"] = self.cap_from
        d["files"] = {name: str(self.folder / FILES[name]) for name in self.fits}
        values = self.case_values()
        d["case_keys"] = {k: v[0] for k, v in values.items()}
        # the unit of each case_keys value as written to the case file ("" = dimensionless);
        # material.unit_weight is a density in g/cm^3 there (times g on loading)
        d["case_key_units"] = {k: v[1] for k, v in values.items()}
        return d


def fit_folder(
    folder: str | Path,
    tube_radius: float,
    volume: float | None = None,
    matching: str = "outer",
    n_bootstrap: int = 200,
    calibrate: Any = None,
    cap_from: str = "flowmeter",
    base: Case | None = None,
) -> LabFit:
    """Fit every standard file present in ``folder`` (at least one must be).

    ``calibrate``: None, or a base case whose material supplies what the lab files
    do not (E, nu, phi, c, R, X0) for the cap calibration on ``oedometer.csv``; the
    fitted E, nu, phi, c are used where their files are present. ``cap_from``
    ("flowmeter" or "oedometer") picks the W, D written to the case file. With
    ``friction.csv`` the K0_nc step (:mod:`.k0_nc`) solves the cap's R for its K with the
    fitted parameters, the others from ``base`` (default: the bundled reference case).
    """
    if cap_from not in ("flowmeter", "oedometer"):
        raise InputError(f"must be flowmeter or oedometer, got {cap_from!r}", field="cap_from")
    if cap_from == "oedometer" and calibrate is None:
        raise InputError("oedometer needs a base case to calibrate the cap (calibrate)",
                         field="cap_from")
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"not a folder: {folder}", field="folder")
    present = {name: folder / fname for name, fname in FILES.items()
               if (folder / fname).is_file()}
    if not present:
        raise InputError(
            f"no lab files in {folder} (expected any of {', '.join(FILES.values())})",
            field="folder",
        )
    lab = LabFit(folder)
    loaders = {
        "friction": lambda p: friction.load_friction(p, tube_radius),
        "oedometer": elastic.load_oedometer,
        "triaxial": elastic.load_triaxial,
        "failure": lambda p: failure.load_failure(p, matching),
        "flowmeter": lambda p: hardening.load_flowmeter(p, volume, n_bootstrap),
        "weight_volume": weight_volume.load_weight_volume,
    }
    for name, path in present.items():
        lab.fits[name] = loaders[name](path)
    if "triaxial" in lab.fits and "oedometer" in lab.fits:
        lab.nu = elastic.poisson_estimate(lab.fits["triaxial"].modulus,
                                          lab.fits["oedometer"].modulus)
    lab.cap_from = cap_from
    if calibrate is not None:
        _calibrate_cap(lab, calibrate)
    if "friction" in lab.fits:
        _k0_nc_step(lab, base or calibrate or load_case(), matching)
    return lab


def _k0_nc_step(lab: LabFit, base: Case, matching: str) -> None:
    from granucol.identification.k0_nc import step_for_case

    names = {"material.E": "E", "material.nu": "nu", "material.phi": "phi",
             "material.cohesion": "cohesion", "material.cap.W": "W", "material.cap.D": "D"}
    fitted = {names[k]: v[0] for k, v in lab.case_values().items() if k in names}
    lab.k0_nc = step_for_case(lab.fits["friction"].K, base, matching, **fitted)


def _calibrate_cap(lab: LabFit, base_case: Case) -> None:
    from granucol.identification import cap
    from granucol.identification.tables import read_table

    if "oedometer" not in lab.fits:
        raise InputError(f"needs {FILES['oedometer']} in {lab.folder}", field="calibrate")
    m = base_case.material
    keys = lab.case_values()
    E = keys["material.E"][0] if "material.E" in keys else m.E
    nu = keys["material.nu"][0] if "material.nu" in keys else m.nu
    phi = keys["material.phi"][0] if "material.phi" in keys else m.phi
    coh = keys["material.cohesion"][0] if "material.cohesion" in keys else m.cohesion
    fixed = cap.ElasticPlastic(E, nu, phi, coh, m.dp_matching, m.cap.X0)
    if "flowmeter" in lab.fits:
        h = lab.fits["flowmeter"]
        W0, D0, source = h.W.value, h.D.value, FILES["flowmeter"]
    else:
        W0, D0, source = m.cap.W, m.cap.D, f"case {base_case.name}"
    table = read_table(lab.folder / FILES["oedometer"], elastic.OEDOMETER_COLUMNS, min_rows=4)
    lab.cap_calibration = cap.calibrate_cap(table, fixed, start=(W0, D0, m.cap.R))
    lab.cap_comparison = {"reference": source,
                          **cap.compare_with_flowmeter(lab.cap_calibration, W0, D0)}


# ------------------------------------------------------------------ case file


def _toml_value(value: Any, unit: str) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    text = f"{float(value):.6g}"
    return json.dumps(f"{text} {unit}") if unit else text


def case_toml(lab: LabFit, name: str, base: str = "alumina-pmma") -> str:
    """TOML text of a case inheriting ``base`` and setting the fitted keys (with units)."""
    values = lab.case_values()
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"# Written by `granucol fit all {lab.folder}` ({stamp}).",
        "# Keys fitted from the lab files are set below, each with its 95 % interval;",
        f"# every other key is inherited from the base case {base!r}.",
        f"base = {json.dumps(base)}",
        f"name = {json.dumps(name)}",
        "description = "
        + json.dumps(f"Material fitted from the lab data in {lab.folder} (granucol fit all)"),
    ]
    sections: dict[str, list[str]] = {}
    for key, (value, unit, est, source) in values.items():
        section, _, leaf = key.rpartition(".")
        note = f"  # {source}"
        if est is not None and est.method != "exact":
            lo, hi = est.ci95
            note += f"; 95 % interval [{lo:.4g}, {hi:.4g}] ({est.method})"
        if key == "material.unit_weight":
            note += "; the thesis's analyses are weightless: set 0 to reproduce them"
        sections.setdefault(section, []).append(f"{leaf} = {_toml_value(value, unit)}{note}")
    for section, body in sections.items():
        lines += ["", f"[{section}]", *body]
    return "\n".join(lines) + "\n"


def write_case(path: str | Path, lab: LabFit, base: str = "alumina-pmma") -> Case:
    """Write the case file atomically, after checking that ``load_case`` accepts it."""
    path = Path(path)
    if path.suffix != ".toml":
        raise InputError(f"must end in .toml, got {path.name!r}", field="path")
    if path.exists() and path.is_dir():
        raise InputError(f"{path} is a folder", field="path")
    text = case_toml(lab, path.stem, base)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
        case = load_case(tmp)  # validated before it is renamed into place
    return case
