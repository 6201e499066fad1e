"""Case files: TOML with units, validated into an immutable :class:`Case`.

A case is data only: it is read with :mod:`tomllib`, nothing in it is
evaluated or unpickled. Values may carry units ("3.75 cm", "0.1 MPa",
"37 deg", "0.69 g/cm^3"); plain numbers are in N, mm, MPa and degrees.
Inside a :class:`Case` every value is in internal units (N, mm, MPa);
angles stay in degrees (``phi``) with ``phi_rad`` for the mechanics.

A case file may start with ``base = "alumina-pmma"`` (a bundled name or a
path relative to the file) to inherit every value it does not set.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from granucol.errors import InputError
from granucol.units import format_quantity, to_internal

DEFAULT_CASE = "alumina-pmma"
#: largest magnitude of any quantity in internal units (keeps products like pi R^2 finite)
MAX_MAGNITUDE = 1e12

# ---------------------------------------------------------------- value types


def _quantity(dimension: str):
    def convert(value: Any) -> Any:
        try:
            number = to_internal(value, dimension)
        except InputError as exc:
            raise ValueError(exc.message) from None
        if abs(number) > MAX_MAGNITUDE:
            raise ValueError(f"out of range: |value| must be <= {MAX_MAGNITUDE:g}, got {number:g}")
        return number

    return BeforeValidator(convert)


Length = Annotated[float, _quantity("length"), Field(json_schema_extra={"unit": "length"})]
Stress = Annotated[float, _quantity("stress"), Field(json_schema_extra={"unit": "stress"})]
UnitWeight = Annotated[
    float, _quantity("unit_weight"), Field(json_schema_extra={"unit": "unit_weight"})
]
Angle = Annotated[float, _quantity("angle"), Field(json_schema_extra={"unit": "angle"})]
InverseStress = Annotated[
    float, _quantity("inverse_stress"), Field(json_schema_extra={"unit": "inverse_stress"})
]
Number = Annotated[float, _quantity("dimensionless")]


def _strict_int(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("expected an integer, got a boolean")
    if isinstance(value, float):
        if not value.is_integer():
            raise ValueError(f"expected an integer, got {value}")
        return int(value)
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            raise ValueError(f"expected an integer, got {value!r}") from None
    return value


Integer = Annotated[int, BeforeValidator(_strict_int)]

K_RULES = ("elastic", "rankine-active", "rankine-passive", "jaky", "en1991-4", "as3774")
MATERIAL_MODELS = ("elastic", "drucker-prager", "cap", "cap-thesis")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


# ------------------------------------------------------------------- sections


class Column(_Section):
    """Tube radius R and column length L (mm)."""

    radius: Length
    length: Length

    @field_validator("radius", "length")
    @classmethod
    def _positive(cls, value: float) -> float:
        if value <= 0:
            raise ValueError(f"must be > 0, got {value:g} mm")
        return value


class Cap(_Section):
    """Drucker-Prager cap (thesis 5.3, eq 4.14): eps_v^p = W [1 - exp(-D p_X)]."""

    W: Number = 0.28
    D: InverseStress = 7.25
    R: Number = 1.4
    X0: Stress = 0.0

    @field_validator("W", "D", "R")
    @classmethod
    def _positive(cls, value: float) -> float:
        if value <= 0:
            raise ValueError(f"must be > 0, got {value:g}")
        return value

    @field_validator("X0")
    @classmethod
    def _non_negative(cls, value: float) -> float:
        if value < 0:
            raise ValueError(f"must be >= 0 (compression-positive cap position), got {value:g}")
        return value


class Material(_Section):
    """Granular material. ``E`` in MPa, ``unit_weight`` in N/mm^3, ``phi`` in degrees."""

    model: Literal["elastic", "drucker-prager", "cap", "cap-thesis"] = "cap"
    E: Stress
    nu: Number
    unit_weight: UnitWeight = 0.0
    phi: Angle = 37.0
    cohesion: Stress = 0.0
    dp_matching: Literal["outer", "inner", "plane-strain"] = "outer"
    cap: Cap = Cap()

    @field_validator("E")
    @classmethod
    def _positive(cls, value: float) -> float:
        if value <= 0:
            raise ValueError(f"must be > 0, got {value:g} MPa")
        return value

    @field_validator("nu")
    @classmethod
    def _poisson(cls, value: float) -> float:
        if not -1.0 < value < 0.5:
            raise ValueError(f"must lie in (-1, 0.5), got {value:g}")
        return value

    @field_validator("unit_weight", "cohesion")
    @classmethod
    def _non_negative(cls, value: float) -> float:
        if value < 0:
            raise ValueError(f"must be >= 0, got {value:g}")
        return value

    @field_validator("phi")
    @classmethod
    def _angle(cls, value: float) -> float:
        if not 0.0 <= value < 90.0:
            raise ValueError(f"must lie in [0, 90) deg, got {value:g}")
        return value

    @property
    def phi_rad(self) -> float:
        return math.radians(self.phi)


class Wall(_Section):
    """Coulomb wall friction coefficient mu (eq 2.1)."""

    mu: Number

    @field_validator("mu")
    @classmethod
    def _non_negative(cls, value: float) -> float:
        if value < 0:
            raise ValueError(f"must be >= 0, got {value:g}")
        return value


class Loading(_Section):
    """Top surcharge, bottom (arching) support stress, direction of the push.

    ``down``: pushed from the top against a bottom support (Fig 6.16);
    ``up``: the upside-down test of Fig 4.14, pushed from the bottom with
    the support load (a weight) on top. Stresses compression-positive.
    """

    surcharge: Stress = 0.0
    support: Stress = 0.0
    direction: Literal["down", "up"] = "down"

    @field_validator("surcharge", "support")
    @classmethod
    def _non_negative(cls, value: float) -> float:
        if value < 0:
            raise ValueError(f"must be >= 0 (compression positive), got {value:g} MPa")
        return value


def _k_value(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("expected a number or a rule")
    if isinstance(value, str):
        text = value.strip().lower()
        if text in K_RULES:
            return text
        try:
            return float(text)
        except ValueError:
            raise ValueError(
                f"expected a number or one of {', '.join(K_RULES)}; got {value!r}"
            ) from None
    return value


class Janssen(_Section):
    """Lateral stress ratio K = sigma_r / sigma_z: a number or a rule (see janssen.k_value)."""

    K: Annotated[
        float
        | Literal["elastic", "rankine-active", "rankine-passive", "jaky", "en1991-4", "as3774"],
        BeforeValidator(_k_value),
    ] = "elastic"

    @field_validator("K")
    @classmethod
    def _positive(cls, value: float | str) -> float | str:
        if isinstance(value, float) and not (value > 0 and math.isfinite(value)):
            raise ValueError(f"must be > 0, got {value:g}")
        return value


class FourierBessel(_Section):
    """Fourier-Bessel series: number of terms N, sampling length L.

    L must exceed the column length; that is checked where the series is
    built, so that ``--set column.length=...`` works for every other command.
    """

    terms: Integer = 50
    sampling_length: Length = 200.0
    iterations: Integer = 2

    @field_validator("terms")
    @classmethod
    def _terms(cls, value: int) -> int:
        if value < 1:
            raise ValueError(f"must be >= 1, got {value}")
        return value

    @field_validator("iterations")
    @classmethod
    def _iterations(cls, value: int) -> int:
        if value < 0:
            raise ValueError(f"must be >= 0, got {value}")
        return value


class Distribution(_Section):
    """A parameter distribution for Monte Carlo and Sobol studies.

    ``normal`` and ``lognormal`` take ``mean`` and ``std`` of the variable
    itself (lognormal: of the variable, not of its logarithm); ``uniform``
    takes ``low`` and ``high``. Values may carry the unit of the key they vary.
    """

    distribution: Literal["normal", "lognormal", "uniform"]
    mean: float | str | None = None
    std: float | str | None = None
    low: float | str | None = None
    high: float | str | None = None

    @model_validator(mode="after")
    def _parameters(self) -> Distribution:
        need = ("low", "high") if self.distribution == "uniform" else ("mean", "std")
        for name in need:
            if getattr(self, name) is None:
                raise ValueError(f"{name}: required for a {self.distribution} distribution")
        return self


class Correlation(_Section):
    """Correlation coefficient between two varied keys (Gaussian copula)."""

    between: tuple[str, str]
    rho: Number

    @field_validator("rho")
    @classmethod
    def _rho(cls, value: float) -> float:
        if not -1.0 < value < 1.0:
            raise ValueError(f"must lie in (-1, 1), got {value:g}")
        return value


class Uncertainty(_Section):
    """Parameter distributions for ``granucol study montecarlo|sobol``."""

    samples: Integer = 200
    seed: Integer = 0
    parameters: dict[str, Distribution] = {}
    correlation: list[Correlation] = []

    @field_validator("seed")
    @classmethod
    def _seed(cls, value: int) -> int:
        if not 0 <= value <= 2**63 - 1:
            raise ValueError(f"must be an integer in [0, 2^63 - 1], got {value}")
        return value

    @field_validator("samples")
    @classmethod
    def _samples(cls, value: int) -> int:
        if not 2 <= value <= 10_000_000:
            raise ValueError(f"must lie in [2, 10000000], got {value}")
        return value


class FEMesh(_Section):
    """FE mesh (granucol fem): elements in r and z (None: the problem's thesis default),
    element type, integration, grading (largest/smallest element, finest at wall / loaded end)."""

    nr: Integer | None = None
    nz: Integer | None = None
    element: Literal["q4", "q8", "q9"] = "q4"
    integration: Literal["full", "reduced"] = "full"
    grade_r: Number = 1.0
    grade_z: Number = 1.0

    @field_validator("nr", "nz")
    @classmethod
    def _count(cls, value: int | None) -> int | None:
        if value is not None and value < 1:
            raise ValueError(f"must be >= 1, got {value}")
        return value

    @field_validator("grade_r", "grade_z")
    @classmethod
    def _grade(cls, value: float) -> float:
        if not 1.0 <= value <= 1e3:
            raise ValueError(f"must lie in [1, 1000] (largest / smallest element), got {value:g}")
        return value


class Case(_Section):
    """A validated, immutable analysis case in internal units (N, mm, MPa)."""

    name: str = "unnamed"
    description: str = ""
    column: Column
    material: Material
    wall: Wall
    loading: Loading = Loading()
    janssen: Janssen = Janssen()
    fourier_bessel: FourierBessel = FourierBessel()
    uncertainty: Uncertainty = Uncertainty()
    mesh: FEMesh = FEMesh()

    # ---------------------------------------------------------------- overrides
    def with_overrides(self, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]]) -> Case:
        """A new Case with dotted keys replaced, e.g. ``{"column.length": "225 mm"}``."""
        items = overrides.items() if isinstance(overrides, Mapping) else overrides
        data = self.model_dump()
        for key, value in items:
            _set_dotted(data, key, value)
        return validate_case(data)

    def get(self, key: str) -> Any:
        """Value of a dotted key in internal units."""
        node: Any = self
        for part in key.split("."):
            if not isinstance(node, BaseModel) or part not in type(node).model_fields:
                raise InputError("unknown key", field=key)
            node = getattr(node, part)
        return node

    def to_display(self) -> dict[str, Any]:
        """Nested dict with every quantity as a string with its unit."""
        return _display(self)


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.strip().split(".")
    model: type[BaseModel] = Case
    node = data
    for i, part in enumerate(parts):
        fields = model.model_fields
        if part not in fields:
            raise InputError("unknown key", field=key)
        annotation = fields[part].annotation
        is_last = i == len(parts) - 1
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            if is_last:
                raise InputError("is a section; set one of its keys", field=key)
            model = annotation
            node = node.setdefault(part, {})
        elif not is_last:
            raise InputError("unknown key", field=key)
        else:
            node[part] = value


def dimension_of(key: str) -> str | None:
    """The unit dimension of a dotted case key ("length", "stress", ...), None if unitless."""
    model: type[BaseModel] = Case
    parts = key.split(".")
    for i, part in enumerate(parts):
        if part not in model.model_fields:
            raise InputError("unknown key", field=key)
        annotation = model.model_fields[part].annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            if i == len(parts) - 1:
                raise InputError("is a section; name one of its keys", field=key)
            model = annotation
        elif i != len(parts) - 1:
            raise InputError("unknown key", field=key)
    return _unit_of(model, parts[-1])


def _unit_of(model: type[BaseModel], name: str) -> str | None:
    extra = model.model_fields[name].json_schema_extra
    if isinstance(extra, dict) and "unit" in extra:
        return str(extra["unit"])
    return None


def _display(model: BaseModel) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            out[name] = _display(value)
            continue
        if isinstance(value, dict):
            out[name] = {k: v.model_dump(exclude_none=True) if isinstance(v, BaseModel) else v
                         for k, v in value.items()}
            continue
        if isinstance(value, list | tuple):
            out[name] = [v.model_dump() if isinstance(v, BaseModel) else v for v in value]
            continue
        unit = _unit_of(type(model), name)
        out[name] = format_quantity(value, unit) if unit and isinstance(value, float) else value
    return out


# -------------------------------------------------------------------- loading


def format_validation_error(error: ValidationError, prefix: str = "") -> InputError:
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
    elif message.startswith("Value error, "):
        message = message[len("Value error, ") :]
    if key is None and ":" in message:  # model-level check names its own key
        key, message = (s.strip() for s in message.split(":", 1))
    if prefix and key:
        key = f"{prefix}{key}"
    return InputError(message.replace("\n", " "), field=key)


def validate_case(data: Mapping[str, Any]) -> Case:
    try:
        return Case.model_validate(dict(data))
    except ValidationError as exc:
        raise format_validation_error(exc) from None


def bundled_cases() -> list[str]:
    files = resources.files(__name__)
    return sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"case file not found: {path}", field="--case") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read case file {path}: {exc}", field="--case") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path.name} is not valid TOML: {exc}", field="--case") from None


def _merge(base: dict[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def _raw(ref: str, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    path = Path(ref)
    if ref in bundled_cases() and not path.exists():
        text_path = resources.files(__name__).joinpath(f"{ref}.toml")
        data = tomllib.loads(text_path.read_text(encoding="utf-8"))
        data.setdefault("name", ref)
        path = Path(ref)
    elif path.suffix == ".toml" or path.exists() or "/" in ref:
        data = _read_toml(path)
        data.setdefault("name", path.stem)
    else:
        raise InputError(
            f"unknown case {ref!r} (bundled: {', '.join(bundled_cases())}; or give a .toml path)",
            field="--case",
        )
    base = data.pop("base", None)
    if base is not None:
        if not isinstance(base, str):
            raise InputError("must be a case name or path", field="base")
        if base in seen:
            raise InputError(f"circular base {base!r}", field="base")
        base_ref = base if base in bundled_cases() else str(path.parent / base)
        parent = _raw(base_ref, (*seen, ref))
        parent.pop("name", None)
        parent.pop("description", None)
        data = _merge(parent, data)
    return data


def load_case(ref: str | Path = DEFAULT_CASE, overrides: Mapping[str, Any] | None = None) -> Case:
    """Load a bundled case by name or a TOML file by path, then apply dotted overrides."""
    case = validate_case(_raw(str(ref)))
    return case.with_overrides(overrides) if overrides else case


def parse_set(items: Iterable[str]) -> list[tuple[str, str]]:
    """Parse ``key=value`` strings of ``--set``."""
    pairs = []
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"expected key=value, got {item!r}", field="--set")
        pairs.append((key.strip(), value.strip()))
    return pairs
