"""The mobilization force: the loading-end stress at which a column held by wall friction slides.

Thesis sections 3.6.3, 4.4 and 6.3, one route per module:

- :mod:`.janssen` Janssen's slice model (eq 6.7, generalized to a column with weight and to
  both directions; the model itself lives in :mod:`granucol.janssen`)
- :mod:`.fourier_bessel` the same slice equation with the K(z) of the Fourier-Bessel
  improvement (Fig 3.13)
- :mod:`.fem` the finite-element test (Figs 6.16-6.19), its result in :mod:`.fem_result`;
  a case with a load history goes to :mod:`granucol.mobilization.history`
- :mod:`.measurements` measured tests: the CSV format and a fit of the effective mu K
"""

from granucol.mobilization.fem import MobilizationRun, fem_mobilization
from granucol.mobilization.fem_result import (
    MOBILIZATION_MESH,
    RIGID_RATIO,
    FemMobilization,
    FemStep,
)
from granucol.mobilization.fourier_bessel import (
    FourierBesselMobilization,
    fourier_bessel_mobilization,
)
from granucol.mobilization.janssen import (
    JanssenMobilization,
    janssen_curves,
    janssen_estimate,
    janssen_mobilization,
)
from granucol.mobilization.measurements import (
    MEASUREMENT_COLUMNS,
    Measurements,
    MobilizationFit,
    fit_measurements,
    read_measurements,
    synthetic_measurements,
)

__all__ = ["MEASUREMENT_COLUMNS", "MOBILIZATION_MESH", "RIGID_RATIO", "FemMobilization",
           "FemStep", "FourierBesselMobilization", "JanssenMobilization", "Measurements",
           "MobilizationFit", "MobilizationRun", "fem_mobilization", "fit_measurements",
           "fourier_bessel_mobilization", "janssen_curves", "janssen_estimate",
           "janssen_mobilization", "read_measurements", "synthetic_measurements"]
