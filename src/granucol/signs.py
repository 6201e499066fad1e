"""The one place where sign conventions meet.

Tensors in :mod:`granucol.constitutive` and :mod:`granucol.fem` are
tension-positive (as ABAQUS and MOOSE). Column results reported to users
(Janssen, Fourier-Bessel, mobilization, wall stresses) are
compression-positive, as in the thesis. Convert only with these functions.
"""

from __future__ import annotations

import numpy as np

COMPRESSION_POSITIVE = "compression-positive"
TENSION_POSITIVE = "tension-positive"


def compression_from_tension(stress_tension_positive: np.ndarray | float) -> np.ndarray | float:
    """Normal or shear stress, tension-positive -> compression-positive (a sign flip)."""
    return -np.asarray(stress_tension_positive) if np.ndim(stress_tension_positive) else -float(
        stress_tension_positive
    )


def tension_from_compression(stress_compression_positive: np.ndarray | float) -> np.ndarray | float:
    """Normal or shear stress, compression-positive -> tension-positive (a sign flip)."""
    return compression_from_tension(stress_compression_positive)
