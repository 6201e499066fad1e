"""granucol: granular material confined in a tube.

Janssen's analysis, the exact Fourier-Bessel elastic solution, Drucker-Prager
and cap plasticity, axisymmetric FEM with Coulomb wall friction and the
mobilization force. Units inside: N, mm, MPa, s.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from granucol.cases import Case, load_case

__version__ = "0.1.0"

__all__ = ["Case", "load_case", "__version__"]


def __getattr__(name: str) -> Any:
    # imported on first use (PEP 562): ``import granucol.cli`` need not read pydantic and pint
    if name in ("Case", "load_case"):
        from granucol import cases

        value = getattr(cases, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | {"Case", "load_case"})
