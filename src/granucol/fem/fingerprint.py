"""What identifies an FE run, for checkpoints: every input that changes the result.

A fingerprint is a flat mapping ``{dotted name: canonical text}`` of plain
data, so two of them can be compared item by item and a refused ``--resume``
can say what changed. Canonical means exact and stable across processes:
floats by ``repr`` (the shortest text that reads back to the same double, so
15 and 15.00004 differ), arrays by a SHA-256 of their dtype, shape and bytes,
objects by their class's qualified name and their attributes, never by
``repr`` (which may round, or hold a memory address). A callable (a
pressure-dependent wall friction mu(p)) is its qualified name plus its values
at fixed sample points; one whose values cannot be sampled is refused.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

#: contact pressures (MPa) at which a callable mu(p) is sampled
MU_SAMPLE_PRESSURES = (0.0, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 10.0)
_MAX_DEPTH = 6


class NotFingerprintable(TypeError):
    """An input that cannot be identified stably (a checkpoint of it would be unsafe)."""


def _array(value: np.ndarray) -> str:
    a = np.ascontiguousarray(value)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return f"array{a.shape}:{h.hexdigest()[:24]}"


def _callable(fn: Callable[..., Any]) -> str:
    name = f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', type(fn).__qualname__)}"
    try:
        values = np.asarray(fn(np.asarray(MU_SAMPLE_PRESSURES, dtype=float)), dtype=float)
    except Exception as exc:  # noqa: BLE001 - any failure means: cannot identify it
        raise NotFingerprintable(f"cannot sample {name} for a checkpoint ({exc})") from exc
    return f"callable {name} at p = {list(MU_SAMPLE_PRESSURES)}: {_canonical(values.ravel())}"


def _canonical(value: Any, depth: int = 0) -> str:
    """Exact, process-independent text of a value (see the module docstring)."""
    if depth > _MAX_DEPTH:
        raise NotFingerprintable(f"nested too deep: {type(value).__qualname__}")
    if value is None or isinstance(value, bool | str):
        return repr(value)
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        return repr(x) if math.isfinite(x) else str(x)
    if isinstance(value, np.ndarray):
        if value.size <= 16 and value.dtype.kind in "biuf":
            return f"[{', '.join(_canonical(v) for v in value.ravel().tolist())}]"
        return _array(value)
    if isinstance(value, list | tuple):
        return f"({', '.join(_canonical(v, depth + 1) for v in value)})"
    if isinstance(value, Mapping):
        items = sorted((str(k), _canonical(v, depth + 1)) for k, v in value.items())
        return "{" + ", ".join(f"{k}: {v}" for k, v in items) + "}"
    if _is_function(value):
        return f"function {value.__module__}.{getattr(value, '__qualname__', value.__name__)}"
    fields = _attributes(value)
    inner = ", ".join(f"{k}={_canonical(v, depth + 1)}" for k, v in fields.items())
    return f"{type(value).__module__}.{type(value).__qualname__}({inner})"


def _is_function(value: Any) -> bool:
    import types

    return isinstance(value, types.FunctionType | types.MethodType | types.BuiltinFunctionType
                      | np.ufunc)


def _attributes(obj: Any) -> dict[str, Any]:
    """Instance attributes and the plain class-level settings (e.g. ``local_maxit``)."""
    out: dict[str, Any] = {}
    for klass in reversed(type(obj).__mro__):
        for k, v in vars(klass).items():
            if k.startswith("_") or isinstance(v, property | staticmethod | classmethod):
                continue
            if isinstance(v, bool | int | float | str | tuple) or v is None:
                out[k] = v
    if dataclasses.is_dataclass(obj):
        out.update({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    elif hasattr(obj, "__dict__"):
        out.update({k: v for k, v in vars(obj).items() if not k.startswith("__")})
    elif hasattr(obj, "__slots__"):
        out.update({k: getattr(obj, k) for k in obj.__slots__ if hasattr(obj, k)})
    else:
        raise NotFingerprintable(f"cannot identify a {type(obj).__qualname__}")
    return dict(sorted(out.items()))


def _is_record(value: Any) -> bool:
    """An object to flatten attribute by attribute (a dataclass, a material)."""
    if isinstance(value, type) or _is_function(value):
        return False
    if isinstance(value, bool | int | float | str | tuple | list | dict | np.ndarray
                  | np.generic) or value is None:
        return False
    return dataclasses.is_dataclass(value) or hasattr(value, "__dict__")


def _flatten(prefix: str, value: Any, out: dict[str, str], depth: int = 0) -> None:
    """Objects one level per dot (``material.params.E``); leaves canonical."""
    if _is_record(value) and depth < _MAX_DEPTH:
        out[f"{prefix}.type"] = f"{type(value).__module__}.{type(value).__qualname__}"
        for k, v in _attributes(value).items():
            _flatten(f"{prefix}.{k}", v, out, depth + 1)
    else:
        out[prefix] = _canonical(value)


def fingerprint_components(
    problem: Any,
    path: Any = None,
    options: Any = None,
    solver: Mapping[str, Any] | None = None,
) -> dict[str, str]:
    """Every input of a run that changes its result: mesh, material, loads, path, options.

    ``problem`` is a :class:`granucol.fem.problem.Problem`; ``path`` the
    :class:`LoadPath`, ``options`` the :class:`SolverOptions` and ``solver``
    further settings of the discretization (linear solver, tangent).
    """
    out: dict[str, str] = {}
    mesh = problem.mesh
    out["mesh.nodes"] = _array(np.asarray(mesh.nodes))
    out["mesh.elements"] = _array(np.asarray(mesh.elements))
    _flatten("mesh.rule", mesh.rule, out)
    _flatten("material", problem.material, out)
    for name in ("top", "bottom"):
        _flatten(name, getattr(problem, name), out)
    if problem.wall is None:
        out["wall"] = "None"
    else:
        _flatten("wall", problem.wall, out)
        mu = problem.wall.mu
        if callable(mu):  # a function mu(p): its name and values (no memory address)
            out["wall.mu"] = _callable(mu)
    for name in ("body_force", "ramp_body_force", "prescribed", "initial_stress"):
        out[name] = _canonical(getattr(problem, name))
    if path is not None:
        _flatten("load_path", path, out)
    if options is not None:
        _flatten("options", options, out)
    for k, v in (solver or {}).items():
        out[f"solver.{k}"] = _canonical(v)
    return out


def fingerprint_hash(components: Mapping[str, str]) -> str:
    """SHA-256 (16 hex digits) of the sorted components."""
    text = json.dumps(dict(sorted(components.items())), separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def describe_changes(old: Mapping[str, str], new: Mapping[str, str], limit: int = 4) -> str:
    """``material.E (15.0 -> 15.00004), load_path.dt (...)``: what differs, for a message."""
    keys = sorted(set(old) | set(new))
    changed = [k for k in keys if old.get(k) != new.get(k)]

    def short(text: str | None) -> str:
        if text is None:
            return "absent"
        return text if len(text) <= 60 else text[:57] + "..."

    parts = [f"{k} ({short(old.get(k))} -> {short(new.get(k))})" for k in changed[:limit]]
    if len(changed) > limit:
        parts.append(f"and {len(changed) - limit} more")
    return ", ".join(parts)
