"""A study's results: one record per sample, as rows, an xarray Dataset or a CSV table.

Units come from the study method's declared outputs (:mod:`granucol.studies.methods`) and,
for the varied keys, from the case schema's dimensions (internal units).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from granucol.cases import dimension_of
from granucol.io import atomic_path
from granucol.studies.methods import output_units
from granucol.studies.samples import Sample

#: internal units of the case keys by dimension
KEY_UNITS = {"length": "mm", "stress": "MPa", "unit_weight": "N/mm^3", "angle": "deg",
             "inverse_stress": "1/MPa", "force": "N"}

#: the unit as a CSV header suffix, as in the other CSV files ("sigma_z_MPa", "length_mm");
#: dimensionless columns carry no suffix
_CSV_SUFFIX = {"mm": "_mm", "MPa": "_MPa", "N": "_N", "N/mm^3": "_N_per_mm3", "deg": "_deg",
               "1/MPa": "_per_MPa", "1": ""}


def csv_header(key: str, units: str | None) -> str:
    """``column.length`` in mm -> ``column_length_mm``; dimensionless -> bare name."""
    return key.replace(".", "_") + _CSV_SUFFIX.get(units or "1", "")


def key_units(key: str) -> str:
    return KEY_UNITS.get(dimension_of(key) or "", "1")


@dataclass
class StudyResult:
    kind: str
    method: str
    samples: list[Sample]
    outputs: list[dict[str, Any]]
    base: dict[str, Any]
    seed: int
    extra: dict[str, Any] = field(default_factory=dict)
    executor: str = "inline"  # "inline", "dask" or "processes": where the samples ran
    executor_reason: str = ""  # why there (the rule of granucol.studies.executors.decide)

    @property
    def output_names(self) -> list[str]:
        names: list[str] = []
        for o in self.outputs:
            for k in o.get("outputs", {}):
                if k not in names:
                    names.append(k)
        return names

    def column(self, name: str) -> np.ndarray:
        return np.array([o["outputs"][name] if o.get("ok") else np.nan for o in self.outputs])

    def errors(self) -> list[str | None]:
        """The reason of every failed sample (None where it succeeded)."""
        return [None if o.get("ok") else str(o.get("error") or "unknown failure")
                for o in self.outputs]

    def failures(self) -> list[tuple[Sample, str]]:
        return [(s, e) for s, e in zip(self.samples, self.errors(), strict=True)
                if e is not None]

    def rows(self) -> list[dict[str, Any]]:
        rows = []
        for s, o, error in zip(self.samples, self.outputs, self.errors(), strict=True):
            row = dict(s.overrides)
            for name in self.output_names:
                row[name] = o["outputs"].get(name) if o.get("ok") else None
            row["ok"] = error is None
            row["error"] = error
            rows.append(row)
        return rows

    def to_dataset(self):
        import xarray as xr

        from granucol import __version__

        data_vars = {name: ("sample", self.column(name)) for name in self.output_names}
        data_vars["ok"] = ("sample", np.array([bool(o.get("ok")) for o in self.outputs]))
        data_vars["error"] = ("sample", np.array([e or "" for e in self.errors()], dtype=str),
                              {"description": "why the sample failed ('' where it succeeded)"})
        coords: dict[str, Any] = {"sample": np.arange(len(self.samples)),
                                  "seed": ("sample", np.array([s.seed for s in self.samples],
                                                              dtype=np.int64))}
        for key in (self.samples[0].overrides if self.samples else {}):
            values = [s.overrides[key] for s in self.samples]
            attrs = {"units": key_units(key)}
            if all(isinstance(v, int | float) for v in values):
                coords[key] = ("sample", np.asarray(values, dtype=float), attrs)
            else:
                coords[key] = ("sample", np.asarray([str(v) for v in values]), attrs)
        ds = xr.Dataset(data_vars, coords=coords)
        for name in self.output_names:
            units = output_units(self.method, name)
            if units is not None:  # an undeclared output gets no unit rather than a guess
                ds[name].attrs["units"] = units
        ds.attrs.update({
            "kind": self.kind, "method": self.method, "seed": self.seed,
            "granucol_version": __version__,
            "case": json.dumps(self.base, sort_keys=True, default=str),
            "sign_convention": "compression-positive",
            **{k: json.dumps(v, default=str) if not isinstance(v, str | int | float) else v
               for k, v in self.extra.items()},
        })
        return ds


def _cell(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | float | np.number):
        return repr(float(value)) if math.isfinite(value) else ""  # exact float text
    return "" if value is None else str(value)


def write_csv_table(path: str | Path, result: StudyResult,
                    extra: Mapping[str, Sequence[Any]] | None = None) -> Path:
    """One row per sample: sample, seed, the varied keys, the outputs, ok and error.

    Header names carry the units; failed samples have empty output cells and their
    reason in ``error``; text values (e.g. a K rule) are written as they are.
    """
    keys = list(result.samples[0].overrides) if result.samples else []
    extra = dict(extra or {})
    outputs = result.output_names + [k for k in extra if k not in result.output_names]
    header = (["sample", "seed"] + [csv_header(k, key_units(k)) for k in keys]
              + [csv_header(k, output_units(result.method, k)) for k in outputs]
              + ["ok", "error"])
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for i, (s, row) in enumerate(zip(result.samples, result.rows(), strict=True)):
            values = [row.get(k) if k in row else extra[k][i] for k in outputs]
            writer.writerow([str(s.index), str(s.seed)] + [_cell(s.overrides[k]) for k in keys]
                            + [_cell(v) for v in values]
                            + ["true" if row["ok"] else "false", row["error"] or ""])
    return Path(path)
