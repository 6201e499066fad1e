"""Materials the FE tests build failures from."""

from __future__ import annotations

import numpy as np

from granucol.constitutive import DruckerPragerCap
from granucol.constitutive.base import STATUS_CAP_NOT_CONVERGED


class LimitedCap(DruckerPragerCap):
    """The cap, with its local return reported as failed (status < 0) wherever the strain
    increment exceeds a limit: a return that converges only for small increments."""

    limit = 2e-3

    def update(self, stress, state, dstrain, tangent="consistent"):
        up = super().update(stress, state, dstrain, tangent)
        big = np.abs(np.asarray(dstrain)).max(axis=1) > self.limit
        return up._replace(status=np.where(big, -STATUS_CAP_NOT_CONVERGED, up.status))
