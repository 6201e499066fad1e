"""The resumable store of a study: one JSON record per finished sample, written atomically.

A record's name is the sample's key (a hash of method, base case, overrides, seed and the
granucol version); a record that cannot be read back as its sample's result is reported
and recomputed, never trusted.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from granucol.errors import InputError
from granucol.io import write_json
from granucol.studies.samples import Sample


def check_store(store: str | Path | None) -> Path | None:
    path = Path(store) if store is not None else None
    if path is not None and path.exists() and not path.is_dir():
        raise InputError(f"{path} exists and is not a folder", field="store")
    return path


def write_record(path: Path, method: str, sample: Sample, result: dict[str, Any]) -> None:
    from granucol import __version__

    try:
        write_json(path, {"method": method, "overrides": sample.overrides,
                          "seed": sample.seed, "granucol_version": __version__,
                          "result": result})
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}", field="store") from None


def read_record(path: Path, method: str, sample: Sample
                ) -> tuple[dict[str, Any] | None, str | None]:
    """A stored result of ``sample`` and None, or None and what is wrong with the record."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"unreadable: {exc}"
    except ValueError:
        return None, "not valid JSON"
    if not isinstance(record, dict):
        return None, "not a JSON object"
    stored = json.loads(json.dumps({"overrides": sample.overrides, "seed": sample.seed},
                                   default=str))
    if (record.get("method") != method or record.get("seed") != stored["seed"]
            or record.get("overrides") != stored["overrides"]):
        return None, "it belongs to another sample"
    result = record.get("result")
    if not isinstance(result, dict) or not isinstance(result.get("ok"), bool):
        return None, "no result"
    if result["ok"]:
        outputs = result.get("outputs")
        if not isinstance(outputs, dict) or not all(
                v is None or (isinstance(v, int | float) and not isinstance(v, bool))
                for v in outputs.values()):
            return None, "its outputs are not numbers"
        return {"ok": True, "outputs": {k: math.nan if v is None else float(v)  # JSON null = NaN
                                        for k, v in outputs.items()}}, None
    if not isinstance(result.get("error"), str):
        return None, "a failed sample without its reason"
    return {"ok": False, "error": result["error"]}, None
