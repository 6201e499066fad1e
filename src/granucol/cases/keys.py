"""Dotted case keys over the schema: lookup, unit dimension, display, TOML, messages.

Every function takes the root model class (or instance) it walks, so that this module
knows pydantic, not the sections of :mod:`granucol.cases.schema`.
"""

from __future__ import annotations

import json
import typing
from typing import Any

from pydantic import BaseModel, BeforeValidator, ValidationError

from granucol.errors import InputError
from granucol.units import UNIT_LABEL, format_quantity

_BARE_KEY = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


def _section(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def unit_of(model: type[BaseModel], name: str) -> str | None:
    """The unit dimension of field ``name`` of ``model`` ("length", ...), None if unitless."""
    extra = model.model_fields[name].json_schema_extra
    if isinstance(extra, dict) and "unit" in extra:
        return str(extra["unit"])
    return None


def _leaf(root: type[BaseModel], key: str, section_message: str) -> tuple[type[BaseModel], str]:
    """The model that holds the last part of ``key`` and that part's name."""
    model = root
    parts = key.strip().split(".")
    for i, part in enumerate(parts):
        if part not in model.model_fields:
            raise InputError("unknown key", field=key)
        child = _section(model.model_fields[part].annotation)
        is_last = i == len(parts) - 1
        if child is not None:
            if is_last:
                raise InputError(section_message, field=key)
            model = child
        elif not is_last:
            raise InputError("unknown key", field=key)
    return model, parts[-1]


def dimension_in(root: type[BaseModel], key: str) -> str | None:
    """The unit dimension of a dotted key of ``root``, None if unitless."""
    model, name = _leaf(root, key, "is a section; name one of its keys")
    return unit_of(model, name)


def set_dotted(root: type[BaseModel], data: dict[str, Any], key: str, value: Any) -> None:
    """Set dotted ``key`` in the nested dict ``data`` (a dump of a ``root`` instance)."""
    _leaf(root, key, "is a section; set one of its keys")
    *sections, name = key.strip().split(".")
    node = data
    for part in sections:
        node = node.setdefault(part, {})
    node[name] = value


def get_dotted(model: BaseModel, key: str) -> Any:
    """Value of a dotted key of ``model``."""
    node: Any = model
    for part in key.split("."):
        if not isinstance(node, BaseModel) or part not in type(node).model_fields:
            raise InputError("unknown key", field=key)
        node = getattr(node, part)
    return node


# ------------------------------------------------------------------ display


def display(model: BaseModel) -> dict[str, Any]:
    """Nested dict with every quantity as a string with its unit."""
    out: dict[str, Any] = {}
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            out[name] = display(value)
        elif isinstance(value, dict):
            out[name] = {k: v.model_dump(exclude_none=True) if isinstance(v, BaseModel) else v
                         for k, v in value.items()}
        elif isinstance(value, list | tuple):
            out[name] = [v.model_dump() if isinstance(v, BaseModel) else v for v in value]
        else:
            unit = unit_of(type(model), name)
            out[name] = format_quantity(value, unit) if unit and isinstance(value, float) else value
    return out


def _toml_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)  # a JSON string is a TOML basic string


def _toml_key(key: str) -> str:
    return key if key and set(key) <= _BARE_KEY else _toml_string(key)


def _toml_scalar(value: Any, unit: str | None) -> str | None:
    """One TOML value; None for a value TOML cannot hold (None: the key is left out)."""
    if value is None:
        return None
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        label = UNIT_LABEL.get(unit or "", "")
        return _toml_string(f"{value!r} {label}") if label else repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list | tuple):
        items = [_toml_scalar(v, None) for v in value]
        return "[" + ", ".join(i for i in items if i is not None) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def _toml_table(model: BaseModel, header: str, lines: list[str], array: bool = False) -> None:
    scalars, children = [], []
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            children.append((name, value))
        elif isinstance(value, dict):
            children.extend((f"{name}.{_toml_key(k)}", v) for k, v in value.items())
        elif isinstance(value, list) and value and isinstance(value[0], BaseModel):
            children.extend((name, [v]) for v in value)
        else:
            text = _toml_scalar(value, unit_of(type(model), name))
            if text is not None:
                scalars.append(f"{_toml_key(name)} = {text}")
    lines.append("")
    lines.append(f"[[{header}]]" if array else f"[{header}]")
    lines.extend(scalars)
    for name, child in children:
        if isinstance(child, list):  # one entry of an array of tables
            _toml_table(child[0], f"{header}.{name}", lines, array=True)
        else:
            _toml_table(child, f"{header}.{name}", lines)


def to_toml(model: BaseModel) -> str:
    """``model`` as TOML: its plain keys first, then one table per section.

    Floats are written with the shortest repr that reads back to the same float, quantities
    with their unit label, so that validating the text gives back an equal model.
    """
    lines = []
    for name in type(model).model_fields:
        value = getattr(model, name)
        if not isinstance(value, BaseModel):
            text = _toml_scalar(value, unit_of(type(model), name))
            if text is not None:
                lines.append(f"{_toml_key(name)} = {text}")
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            _toml_table(value, name, lines)
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------- messages


def _field_at(
    root: type[BaseModel] | None, loc: list[str]
) -> tuple[type[BaseModel], str] | None:
    """The model and field name an error location points at (dict keys, list indices skipped)."""
    if root is None:
        return None
    model, skip = root, False
    for i, part in enumerate(loc):
        if skip:
            skip = False
            continue
        if part not in model.model_fields:
            return None
        if i == len(loc) - 1:
            return model, part
        annotation = model.model_fields[part].annotation
        child = _section(annotation)
        if child is None:  # a dict or list of sections: the next part is a key or an index
            args = [a for a in typing.get_args(annotation) if _section(a) is not None]
            if not args:
                return None
            child, skip = args[0], True
        model = child
    return None


def _number(value: Any) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


_BOUNDS = {"gt": ("> ", "("), "ge": (">= ", "["), "lt": ("< ", ")"), "le": ("<= ", "]")}


def _bound_message(root: type[BaseModel] | None, loc: list[str], error: dict[str, Any]) -> str:
    """``must be > 0, got -10 mm`` / ``must lie in (-1, 0.5), got 0.7`` from the field's bounds."""
    found = _field_at(root, loc)
    bounds: dict[str, Any] = dict(error.get("ctx") or {})
    convert, unit, hint = None, None, None
    if found is not None:
        model, name = found
        info = model.model_fields[name]
        # an optional field (``X | None``) keeps its constraints inside the union
        nested = [m for arg in typing.get_args(info.annotation)
                  for m in getattr(arg, "__metadata__", ())]
        for item in [*info.metadata, *nested]:
            for kind in _BOUNDS:
                if getattr(item, kind, None) is not None:
                    bounds[kind] = getattr(item, kind)
            if isinstance(item, BeforeValidator):
                convert = item.func
        unit, hint = unit_of(model, name), info.description
    lower = [k for k in ("gt", "ge") if k in bounds]
    upper = [k for k in ("lt", "le") if k in bounds]
    if lower and upper:
        lo, hi = lower[0], upper[0]
        text = (f"must lie in {_BOUNDS[lo][1]}{_number(bounds[lo])}, "
                f"{_number(bounds[hi])}{_BOUNDS[hi][1]}")
    else:
        kind = (lower or upper)[0]
        text = f"must be {_BOUNDS[kind][0]}{_number(bounds[kind])}"
    if hint:
        text += f" ({hint})"
    value = error.get("input")
    try:
        value = convert(value) if convert is not None else value
    except ValueError:
        pass
    if isinstance(value, int | float) and not isinstance(value, bool):
        label = UNIT_LABEL.get(unit or "", "")
        text += f", got {_number(value)}" + (f" {label}" if label else "")
    return text


def format_validation_error(
    error: ValidationError, root: type[BaseModel] | None = None, prefix: str = ""
) -> InputError:
    """One line naming the first offending dotted key."""
    first = error.errors()[0]
    loc = [str(p) for p in first["loc"] if not str(p).startswith(("function-", "literal["))]
    # unions report the tried branch in loc; keep only real field names
    loc = [p for p in loc if p not in ("float", "str", "int")]
    key = ".".join(loc) if loc else None
    kind = first["type"]
    message = first["msg"]
    if kind == "extra_forbidden":
        message = "unknown key"
    elif kind == "missing":
        message = "required key is missing"
    elif kind == "literal_error":
        message = message.replace("Input should be", "must be one of")
    elif kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        message = _bound_message(root, loc, first)
    elif message.startswith("Value error, "):
        message = message[len("Value error, ") :]
    if key is None and ":" in message:  # model-level check names its own key
        key, message = (s.strip() for s in message.split(":", 1))
    if prefix and key:
        key = f"{prefix}{key}"
    return InputError(message.replace("\n", " "), field=key)
