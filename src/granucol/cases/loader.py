"""Reading case files: TOML, ``base`` inheritance, dotted overrides, ``key=value`` pairs.

Errors about the case reference itself (a file that is missing, unreadable or not TOML)
name the field ``case``; malformed ``key=value`` pairs name ``overrides``. The command
line shows them as ``--case`` and ``--set``.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from granucol.errors import InputError

if TYPE_CHECKING:
    from granucol.cases.schema import Case

DEFAULT_CASE = "alumina-pmma"
_PACKAGE = "granucol.cases"  # the bundled .toml files are package data of granucol.cases
#: the largest case file read (bytes): the bundled ones are under 1 kB; a bigger file (or
#: a device such as /dev/zero) is refused after reading at most this much plus one byte
MAX_CASE_BYTES = 1 << 20
#: the longest ``base`` chain followed (a case, its base, the base's base, ...)
MAX_BASE_DEPTH = 32


def bundled_cases() -> list[str]:
    """Names of the case files shipped with granucol."""
    files = resources.files(_PACKAGE)
    return sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_CASE_BYTES + 1)  # bounded: never the whole of a huge file
        if len(raw) > MAX_CASE_BYTES:
            raise InputError(f"{path} is larger than {MAX_CASE_BYTES >> 20} MiB, the limit "
                             "for a case file (is it a case file?)", field="case")
        text = raw.decode("utf-8")
    except FileNotFoundError:
        raise InputError(f"case file not found: {path}", field="case") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read case file {path}: {exc}", field="case") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path.name} is not valid TOML: {exc}", field="case") from None


def _merge(base: dict[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def _identity(ref: str) -> str:
    """What a case reference stands for: a bundled name, or the resolved file."""
    path = Path(ref)
    if ref in bundled_cases() and not path.exists():
        return ref
    try:
        return str(path.resolve())
    except (OSError, RuntimeError):  # a symlink loop: read (and refused) as the file
        return str(path.absolute())


def _raw(ref: str, seen: tuple[tuple[str, str], ...] = ()) -> dict[str, Any]:
    """The plain data of case ``ref`` with its ``base`` chain merged in.

    ``seen`` holds (reference as written, identity) of the cases that led here; a base that
    is one of them (a loop), or a chain longer than :data:`MAX_BASE_DEPTH`, is refused
    naming the chain.
    """
    path = Path(ref)
    if ref in bundled_cases() and not path.exists():
        text_path = resources.files(_PACKAGE).joinpath(f"{ref}.toml")
        data = tomllib.loads(text_path.read_text(encoding="utf-8"))
        data.setdefault("name", ref)
    elif path.suffix == ".toml" or path.exists() or "/" in ref:
        data = _read_toml(path)
        data.setdefault("name", path.stem)
    else:
        raise InputError(
            f"unknown case {ref!r} (bundled: {', '.join(bundled_cases())}; or give a .toml path)",
            field="case",
        )
    here = (*seen, (ref, _identity(ref)))
    base = data.pop("base", None)
    if base is not None:
        if not isinstance(base, str):
            raise InputError("must be a case name or path", field="base")
        base_ref = base if base in bundled_cases() else str(path.parent / base)
        chain = " -> ".join([written for written, _ in here] + [base_ref])
        if _identity(base_ref) in {identity for _, identity in here}:
            raise InputError(f"the base chain loops: {chain}", field="base")
        if len(here) >= MAX_BASE_DEPTH:
            raise InputError(f"the base chain is longer than {MAX_BASE_DEPTH} cases: {chain}",
                             field="base")
        parent = _raw(base_ref, here)
        parent.pop("name", None)
        parent.pop("description", None)
        data = _merge(parent, data)
    return data


def load_case(ref: str | Path = DEFAULT_CASE, overrides: Mapping[str, Any] | None = None) -> Case:
    """Load a bundled case by name or a TOML file by path, then apply dotted overrides."""
    from granucol.cases.schema import validate_case  # pydantic: only once a case is read

    case = validate_case(_raw(str(ref)))
    return case.with_overrides(overrides) if overrides else case


def parse_set(items: Iterable[str]) -> list[tuple[str, str]]:
    """Parse ``key=value`` strings (the command line's ``--set``) into override pairs."""
    pairs = []
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"expected key=value, got {item!r}", field="overrides")
        pairs.append((key.strip(), value.strip()))
    return pairs
