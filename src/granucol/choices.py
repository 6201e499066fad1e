"""The names a case or a command offers for a choice: each list is written here once.

The case schema (:mod:`granucol.cases`), the command line and the analyses take
these names from here; ``docs/cases.md`` lists them (a test checks that it does).
"""

from __future__ import annotations

from typing import Literal, get_args

#: constitutive models of ``material.model`` (granucol.constitutive)
MaterialModel = Literal["elastic", "drucker-prager", "cap", "cap-thesis"]
MATERIAL_MODELS: tuple[str, ...] = get_args(MaterialModel)

#: Drucker-Prager cones matched to Mohr-Coulomb (``material.dp_matching``, eqs 5.15-5.17)
DPMatching = Literal["outer", "inner", "plane-strain"]
DP_MATCHINGS: tuple[str, ...] = get_args(DPMatching)

#: rules for the Janssen lateral stress ratio K (``janssen.K``; ``elastic`` is nu / (1 - nu))
KRule = Literal[
    "elastic", "rankine-active", "rankine-passive", "jaky", "en1991-4", "as3774", "k0_nc"
]
K_RULES: tuple[str, ...] = get_args(KRule)


def one_of(names: tuple[str, ...], sep: str = ", ") -> str:
    """``names`` joined for a message or a help text."""
    return sep.join(names)
