"""Material parameters from laboratory tests (thesis 2.4 and chapter 4).

Each lab test has a CSV format whose header names carry the units
(docs/identification.md) and a fit that returns estimates with uncertainty:

- :mod:`.friction`: in-situ wall friction test, eq 4.1 -> mu (Figs 4.2-4.4)
- :mod:`.elastic`: unloading branches -> M (eq 4.5), E (eq 4.7); nu from E, M (eq 4.6)
- :mod:`.failure`: Mohr-Coulomb envelope phi, c >= 0 and Drucker-Prager alpha, k (Fig 4.12)
- :mod:`.hardening`: flowmeter test, eqs 4.12-4.14 -> cap hardening W, D (Fig 4.13)
- :mod:`.weight_volume`: void ratio, porosity, unit weight (eqs 2.23-2.30)
- :mod:`.lab`: a folder of lab files -> fitted keys -> a case file
- :mod:`.synthetic`: the seeded generator of the SYNTHETIC example data in ``data/``
- :mod:`.tables`: the CSV reader (units in headers, errors naming file, row, column)
"""

from __future__ import annotations

from granucol.identification.stats import Estimate

__all__ = ["Estimate"]
