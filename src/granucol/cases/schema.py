"""The sections of a case file as pydantic models, values in internal units (N, mm, MPa).

Value types parse units (:func:`granucol.units.to_internal`); ranges are pydantic
constraints (``Field(gt=0)``), whose messages :func:`granucol.cases.keys.format_validation_error`
words as ``must be > 0, got -10 mm``. A field's ``description`` is the hint added to that
message.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from granucol.cases.keys import (
    dimension_in,
    display,
    format_validation_error,
    get_dotted,
    set_dotted,
    to_toml,
)
from granucol.choices import K_RULES, DPMatching, KRule, MaterialModel
from granucol.errors import InputError
from granucol.units import to_internal

#: largest magnitude of any quantity in internal units (keeps products like pi R^2 finite)
MAX_MAGNITUDE = 1e12

# ---------------------------------------------------------------- value types


def _quantity(dimension: str) -> BeforeValidator:
    def convert(value: Any) -> Any:
        try:
            number = to_internal(value, dimension)
        except InputError as exc:
            raise ValueError(exc.message) from None
        if abs(number) > MAX_MAGNITUDE:
            raise ValueError(f"out of range: |value| must be <= {MAX_MAGNITUDE:g}, got {number:g}")
        return number

    return BeforeValidator(convert)


def _unit(dimension: str) -> Any:
    return Field(json_schema_extra={"unit": dimension})


Length = Annotated[float, _quantity("length"), _unit("length")]
Stress = Annotated[float, _quantity("stress"), _unit("stress")]
UnitWeight = Annotated[float, _quantity("unit_weight"), _unit("unit_weight")]
Angle = Annotated[float, _quantity("angle"), _unit("angle")]
InverseStress = Annotated[float, _quantity("inverse_stress"), _unit("inverse_stress")]
Stiffness = Annotated[float, _quantity("stiffness"), _unit("stiffness")]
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

PositiveLength = Annotated[Length, Field(gt=0)]
PositiveStress = Annotated[Stress, Field(gt=0)]
CompressiveStress = Annotated[Stress, Field(ge=0, description="compression positive")]
PositiveNumber = Annotated[Number, Field(gt=0)]
NonNegativeNumber = Annotated[Number, Field(ge=0)]
Fraction = Annotated[Number, Field(ge=0, le=1)]
Grading = Annotated[Number, Field(ge=1, le=1e3, description="largest / smallest element")]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


# ------------------------------------------------------------------- sections


class Column(_Section):
    """Tube radius R and column length L (mm)."""

    radius: PositiveLength
    length: PositiveLength


class Cap(_Section):
    """Drucker-Prager cap (thesis 5.3, eq 4.14): eps_v^p = W [1 - exp(-D p_X)]."""

    W: PositiveNumber = 0.28
    D: Annotated[InverseStress, Field(gt=0)] = 7.25
    R: PositiveNumber = 1.4
    X0: Annotated[Stress, Field(ge=0, description="compression-positive cap position")] = 0.0


class MaterialSection(_Section):
    """Granular material. ``E`` in MPa, ``unit_weight`` in N/mm^3, ``phi`` in degrees.

    ``k0_nc`` (optional): the oedometric loading ratio; set, the cap's R is solved for it
    (:mod:`granucol.constitutive.k0_nc`) and ``nu`` is an unloading-reloading ratio.
    """

    model: MaterialModel = "cap"
    E: PositiveStress
    nu: Annotated[Number, Field(gt=-1.0, lt=0.5)]
    unit_weight: Annotated[UnitWeight, Field(ge=0)] = 0.0
    phi: Annotated[Angle, Field(ge=0, lt=90)] = 37.0
    cohesion: Annotated[Stress, Field(ge=0)] = 0.0
    dp_matching: DPMatching = "outer"
    cap: Cap = Cap()
    k0_nc: Annotated[Number, Field(gt=0, lt=1, description="sigma_r / sigma_z of confined "
                                   "loading on the cap")] | None = None

    @field_validator("k0_nc")
    @classmethod
    def _k0_nc_reachable(cls, value: float | None, info: ValidationInfo) -> float | None:
        needed = ("E", "nu", "phi", "cohesion", "dp_matching", "cap")
        if value is None or any(name not in info.data for name in needed):
            return value  # an earlier field's own error is reported
        from granucol.constitutive.k0_nc import calibration

        d = info.data
        try:
            calibration(value, d["E"], d["nu"], math.radians(d["phi"]), d["cohesion"],
                        d["dp_matching"], d["cap"].W, d["cap"].D, d["cap"].R)
        except InputError as exc:
            raise ValueError(exc.message) from None
        return value

    @property
    def phi_rad(self) -> float:
        return math.radians(self.phi)


class Wall(_Section):
    """Coulomb wall friction coefficient mu (eq 2.1) and the dilation of the sheared layer.

    ``dilation_angle`` psi (deg) and ``dilation_limit`` Delta r (mm): where the wall slips,
    the layer at the wall dilates by tan(psi) |slip| up to Delta r, which the rigid tube
    prevents (docs/fem.md, "dilating wall"); both 0 (the default): no dilation.
    """

    mu: NonNegativeNumber
    dilation_angle: Annotated[Angle, Field(ge=0, lt=90)] = 0.0
    dilation_limit: Annotated[Length, Field(ge=0)] = 0.0


class Loading(_Section):
    """Top surcharge, bottom (arching) support stress, direction of the push.

    ``down``: pushed from the top against a bottom support (Fig 6.16);
    ``up``: the upside-down test of Fig 4.14, pushed from the bottom with
    the support load (a weight) on top. Stresses compression-positive.
    """

    surcharge: CompressiveStress = 0.0
    support: CompressiveStress = 0.0
    direction: Literal["down", "up"] = "down"


def _k_value(value: Any) -> Any:
    """A K rule by name, or a finite K > 0 (a number, possibly with a dimensionless unit)."""
    if isinstance(value, bool):
        raise ValueError("expected a number or a rule")
    if isinstance(value, str):
        text = value.strip().lower()
        if text in K_RULES:
            return text
        try:
            value = to_internal(text, "dimensionless")
        except InputError:
            raise ValueError(
                f"expected a number or one of {', '.join(K_RULES)}; got {value!r}"
            ) from None
    if isinstance(value, int | float) and not (value > 0 and math.isfinite(value)):
        raise ValueError(f"must be > 0, got {value:g}")
    return value


class Janssen(_Section):
    """Lateral stress ratio K = sigma_r / sigma_z: a number or a rule (see janssen.k_value)."""

    K: Annotated[float | KRule, BeforeValidator(_k_value)] = "elastic"


def _terms(value: int) -> int:
    # the bound lives with the series (it is a memory bound), not here
    from granucol.fourier_bessel import check_terms

    try:
        return check_terms(value)
    except InputError as exc:
        raise ValueError(exc.message) from None


class FourierBessel(_Section):
    """Fourier-Bessel series: number of terms N, sampling length L.

    L must exceed the column length; that is checked where the series is
    built, so that ``--set column.length=...`` works for every other command.
    """

    terms: Annotated[Integer, AfterValidator(_terms)] = 50
    sampling_length: Length = 200.0
    iterations: Annotated[Integer, Field(ge=0)] = 2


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
    rho: Annotated[Number, Field(gt=-1.0, lt=1.0)]


class Uncertainty(_Section):
    """Parameter distributions for ``granucol study montecarlo|sobol``."""

    samples: Annotated[Integer, Field(ge=2, le=10_000_000)] = 200
    seed: Annotated[Integer, Field(ge=0, le=2**63 - 1)] = 0
    parameters: dict[str, Distribution] = {}
    correlation: list[Correlation] = []


class FEMesh(_Section):
    """FE mesh (granucol fem): elements in r and z (None: the problem's thesis default),
    element type, integration, grading (largest/smallest element, finest at wall / loaded end)."""

    nr: Annotated[Integer, Field(ge=1)] | None = None
    nz: Annotated[Integer, Field(ge=1)] | None = None
    element: Literal["q4", "q8", "q9"] = "q4"
    integration: Literal["full", "reduced"] = "full"
    grade_r: Grading = 1.0
    grade_z: Grading = 1.0


def _dem_stiffness(value: Any) -> Any:
    if isinstance(value, str) and value.strip().lower() == "auto":
        return "auto"
    try:
        number = to_internal(value, "stiffness")
    except InputError as exc:
        raise ValueError(f"{exc.message} (or \"auto\")") from None
    if not 0 < number <= MAX_MAGNITUDE:
        raise ValueError(f"must be > 0, got {number:g} N/mm")
    return number


def _particle_friction(value: Any) -> Any:
    if isinstance(value, str) and value.strip().lower() == "calibrated":
        return "calibrated"
    try:
        number = to_internal(value, "dimensionless")
    except InputError as exc:
        raise ValueError(f"{exc.message} (or \"calibrated\")") from None
    if not 0 <= number <= MAX_MAGNITUDE:
        raise ValueError(f"must be >= 0, got {number:g}")
    return number


class Dem(_Section):
    """Discrete element cross-check (granucol.dem): grains, contacts and the random packing.

    ``diameter`` is the mean grain diameter, ``spread`` the half-width of the uniform
    size distribution relative to it (0.1: d +- 10 %). ``stiffness`` is the Hookean
    normal contact stiffness (N/mm) or ``"auto"``: derived from ``target_overlap`` (a
    fraction of the diameter) at the stress the column is expected to carry.
    """

    diameter: PositiveLength = 6.0
    # the material's own grains (alumina spheres 1.85 mm, thesis section 4.1): what the
    # coarse-graining study extrapolates to and the cost estimates quote
    real_diameter: PositiveLength = 1.85
    spread: Annotated[Number, Field(ge=0, lt=0.5)] = 0.1
    # a number, or "calibrated": the particle friction whose DEM triaxial test gives
    # material.phi, from the stored calibration (granucol.dem.triaxial_calibration)
    particle_friction: Annotated[
        Literal["calibrated"] | float, BeforeValidator(_particle_friction)
    ] = 0.5
    # grain-grain rolling resistance mu_r (the torque limit mu_r Fn R_eff; 0: smooth spheres):
    # what lets spheres reach the friction angle of real, not quite round grains
    rolling_friction: Annotated[Number, Field(ge=0, le=1)] = 0.0
    restitution: Annotated[Number, Field(gt=0, le=1)] = 0.3
    stiffness: Annotated[Literal["auto"] | float, BeforeValidator(_dem_stiffness)] = "auto"
    target_overlap: Annotated[
        Number, Field(gt=0, le=0.05, description="fraction of the diameter")
    ] = 0.005
    # the push's target inertial number (dem mobilize, dem export, the studies; the
    # --inertial-number option overrides it): quasi-static below about 1e-3
    inertial_number: Annotated[Number, Field(gt=0, le=0.1)] = 1e-3
    seed: Annotated[Integer, Field(ge=1, le=900_000_000)] = 1
    # packings (seeds seed, seed + 1, ...) whose scatter dem janssen / mobilize report
    seeds: Annotated[Integer, Field(ge=1, le=100, description="packings")] = 1
    # dem mobilize scales a bigger column down to this when set; 0 (default): the case's
    max_particles: Annotated[Integer, Field(ge=0, description="0: never reduce")] = 0
    # the most grains (estimated before any work) a dem command starts; 0: no limit
    grain_limit: Annotated[Integer, Field(ge=0, description="0: no limit")] = 20_000
    # MPI ranks of the dem commands (granucol.dem.ranks; --ranks overrides it)
    ranks: Annotated[Integer, Field(ge=1, le=4096, description="MPI ranks")] = 1


class History(_Section):
    """Load history before a mobilization test: preload a top stress, release a fraction.

    ``bottom = "support"`` keeps ``loading.support`` at the far end during the test;
    ``"free"`` takes the bottom support away after the history.
    """

    preload: CompressiveStress = 0.0
    release: Fraction = 1.0
    bottom: Literal["support", "free"] = "support"


class Case(_Section):
    """A validated, immutable analysis case in internal units (N, mm, MPa)."""

    name: str = "unnamed"
    description: str = ""
    column: Column
    material: MaterialSection
    wall: Wall
    loading: Loading = Loading()
    janssen: Janssen = Janssen()
    fourier_bessel: FourierBessel = FourierBessel()
    uncertainty: Uncertainty = Uncertainty()
    mesh: FEMesh = FEMesh()
    dem: Dem = Dem()
    history: History = History()

    def with_overrides(self, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]]) -> Case:
        """A new Case with dotted keys replaced, e.g. ``{"column.length": "225 mm"}``."""
        items = overrides.items() if isinstance(overrides, Mapping) else overrides
        data = self.model_dump()
        for key, value in items:
            set_dotted(Case, data, key, value)
        return validate_case(data)

    def get(self, key: str) -> Any:
        """Value of a dotted key in internal units."""
        return get_dotted(self, key)

    def to_display(self) -> dict[str, Any]:
        """Nested dict with every quantity as a string with its unit."""
        return display(self)

    def to_toml(self) -> str:
        """The case as a TOML case file, every quantity with its unit, exact to the last bit.

        ``load_case`` of the text gives back an equal Case (values in internal units are
        written with the shortest repr that reads back to the same float).
        """
        return to_toml(self)


def validate_case(data: Mapping[str, Any]) -> Case:
    """A :class:`Case` from nested plain data; errors name the first offending dotted key."""
    try:
        return Case.model_validate(dict(data))
    except ValidationError as exc:
        raise format_validation_error(exc, Case) from None


def dimension_of(key: str) -> str | None:
    """The unit dimension of a dotted case key ("length", "stress", ...), None if unitless."""
    return dimension_in(Case, key)
