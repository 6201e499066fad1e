"""The study methods: each a function ``Case -> outputs`` that declares its outputs' units.

A study evaluates one registered method per sample. The registry :data:`METHODS` maps a
name to a :class:`StudyMethod`; every method declares the outputs it returns with their
units (``"1"``: dimensionless), and the datasets and CSV tables of a study take the units
from that declaration, never from a guess.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from granucol.dem import DEM_OUTPUT_UNITS
from granucol.errors import InputError
from granucol.studies.history_pair import HISTORY_MAP_OUTPUTS

MOBILIZATION = {"sigma_load": "MPa", "force": "N"}


@dataclass(frozen=True)
class StudyMethod:
    """One analysis of a study: ``function(case)`` returns at least the declared ``outputs``."""

    name: str
    function: Callable[[Any], Mapping[str, Any]]
    outputs: Mapping[str, str]  # output name -> units
    #: the case key a Monte Carlo draws anew for every sample (``dem.seed``: a packing), so
    #: that the scatter of the method itself is sampled; None: the method is deterministic
    seed_key: str | None = None
    #: raises :class:`~granucol.errors.InputError` when the method cannot run here (an
    #: optional engine that is not installed), before a study evaluates any sample
    check: Callable[[], Any] | None = None
    #: every sample takes seconds or more (a DEM run): a study shares them out at once
    #: instead of timing the first one alone while the other cores wait
    long_samples: bool = False

    def __call__(self, case: Any) -> dict[str, float]:
        values = self.function(case)
        missing = [k for k in self.outputs if k not in values]
        if missing:  # a defect of the method, not of the user's input
            raise KeyError(f"study method {self.name!r} returned no {', '.join(missing)}")
        return {k: float(values[k]) for k in self.outputs}


def _janssen(case) -> dict[str, Any]:
    from granucol.mobilization import janssen_mobilization

    return janssen_mobilization(case).to_dict()


def _fourier_bessel(case) -> dict[str, Any]:
    from granucol.mobilization import fourier_bessel_mobilization

    return fourier_bessel_mobilization(case).to_dict()


def _fem(case) -> dict[str, Any]:
    """The FE mobilization; with a load history (granucol.mobilization.history) a column that is not
    held is a physical answer (``held = 0``, ``sigma_load = 0``), not a failed sample, and
    ``locked_in_wall_normal_force`` is the wall normal force left after the release (NaN
    when the case states no history)."""
    import math

    from granucol.mobilization import fem_mobilization

    result = fem_mobilization(case)
    return {"sigma_load": result.sigma_load, "force": result.force,
            "force_balance_error": result.force_balance_error,
            "newton_iterations": result.newton_iterations,
            "held": float(getattr(result, "held", True)),
            "locked_in_wall_normal_force": float(getattr(
                result, "locked_in_wall_normal_force", math.nan))}


def _history_map(case) -> dict[str, Any]:
    """One cell of the held-column map (granucol.studies.history_pair): the FE history and
    the slice model with the locked-in lateral stress, side by side."""
    from granucol.studies.history_pair import history_pair

    return history_pair(case)


def _dem(case) -> dict[str, Any]:
    """One DEM mobilization (granucol.dem): the push in the case's ``loading.direction``
    (``up`` from the bottom with ``loading.support`` as the top weight, or ``down`` from the
    top), a packing poured with ``dem.seed``."""
    from granucol.dem import dem_mobilization

    return dem_mobilization(case)


def _dem_check() -> None:
    from granucol.dem import load_lammps

    load_lammps()  # LammpsMissing (an InputError) names the install line


#: the range of ``dem.seed`` (LAMMPS's random seeds are positive 32-bit integers)
PACKING_SEEDS = (1, 900_000_000)


def packing_seed(sample_seed: int) -> int:
    """The ``dem.seed`` of a Monte Carlo sample: its independent stream mapped into the
    range LAMMPS accepts."""
    low, high = PACKING_SEEDS
    return low + int(sample_seed) % (high - low + 1)


METHODS: dict[str, StudyMethod | Callable[[Any], Mapping[str, Any]]] = {
    "janssen": StudyMethod("janssen", _janssen, MOBILIZATION),
    "fourier-bessel": StudyMethod("fourier-bessel", _fourier_bessel, MOBILIZATION),
    "fem": StudyMethod("fem", _fem, {**MOBILIZATION, "force_balance_error": "1",
                                     "newton_iterations": "1", "held": "1",
                                     "locked_in_wall_normal_force": "N"}),
    "dem": StudyMethod("dem", _dem, DEM_OUTPUT_UNITS, seed_key="dem.seed", check=_dem_check,
                       long_samples=True),
    "history-map": StudyMethod("history-map", _history_map, HISTORY_MAP_OUTPUTS),
}

#: the units of every output some registered method declares (for callers that only
#: know an output's name, e.g. an extra column of a table)
OUTPUT_UNITS: dict[str, str] = {"sigma_load_janssen": "MPa"}
for _method in list(METHODS.values()):
    OUTPUT_UNITS.update(getattr(_method, "outputs", {}))


def method_function(name: str) -> Callable[[Any], Mapping[str, Any]]:
    """The registered method ``name`` (a :class:`StudyMethod`, or a plain function)."""
    if name not in METHODS:
        raise InputError(f"must be one of {', '.join(METHODS)}, got {name!r}", field="method")
    return METHODS[name]


def seed_key(name: str) -> str | None:
    """The case key that a Monte Carlo of method ``name`` draws per sample (or None)."""
    return getattr(method_function(name), "seed_key", None)


def check_method(name: str) -> None:
    """Raise :class:`~granucol.errors.InputError` when method ``name`` cannot run here."""
    check = getattr(method_function(name), "check", None)
    if check is not None:
        check()


def output_units(method: str, name: str) -> str | None:
    """The declared units of output ``name`` of ``method``; None when nobody declares it.

    A plain function in :data:`METHODS` declares nothing: its outputs get the units that
    the registered methods declare for the same names.
    """
    declared = getattr(METHODS.get(method), "outputs", None) or {}
    return declared.get(name, OUTPUT_UNITS.get(name))
