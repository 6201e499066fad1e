"""Where the push force has stopped rising: the mobilization force F_mob of a DEM push.

A push of grains in a tube does not stop at one force: the piston force rises while the wall
friction is mobilized, then slides with stick-slip, and a column that jams keeps rising for
a while after its far end has begun to move. The force is therefore read where it has
**stopped rising**: with M_i = max_{k <= i} F_k the largest force up to output i, the force
has stopped rising at the first output i after which it does not exceed M_i by more than
``rise`` (relative) over the next ``travel`` of push,

    F_j <= (1 + rise) M_i  for every j with u_i < u_j <= u_i + travel,

and F_mob is the largest force up to the end of that travel (M_i <= F_mob <= (1 + rise)
M_i): a peak (the force falls after it) or a plateau (it stays within ``rise`` of it). The
record must reach u_i + travel; a push that ends before that has no F_mob by this rule
(:func:`plateau_index` returns None) and reports its largest force, flagged as still rising.
The forces are the outputs' averages (over ``output_every`` steps), so F_mob is the largest
output average, the upper edge of the stick-slip band rather than its middle.

The onset of continuous sliding (:func:`sliding_onset`) is the kinematic counterpart: the
first output after which the far end keeps pace with the piston. It is where the wall stress
at the onset is read; F_mob is at or after it in a jamming column, and the older rule (the
force at the onset) can lie 10-30 % below the force the column reaches.

Both functions take the whole record and cost O(n) (the onset: a suffix minimum), so that a
push of 10^4 outputs is checked in well under a millisecond.
"""

from __future__ import annotations

import numpy as np

#: push travel (in mean grain diameters) over which the force must not rise for F_mob
PLATEAU_TRAVEL = 0.5
#: the relative rise above the largest force so far that the plateau tolerates
PLATEAU_RISE = 0.02
#: fraction of the push that the far end must follow for the column to slide continuously
KEEP_PACE = 0.8


def plateau_index(
    displacement, force, travel: float, rise: float = PLATEAU_RISE, start: int = 0
) -> int | None:
    """First output i >= ``start`` whose following ``travel`` of push has no force above
    (1 + ``rise``) times the largest force up to i (see the module); None where no output
    is followed by a full ``travel`` of record that passes."""
    return _scan(displacement, force, travel, rise, start)[0]


def _scan(displacement, force, travel: float, rise: float, start: int) -> tuple[int | None, int]:
    """(:func:`plateau_index`, the first output whose window the record does not yet
    cover: the outputs before it are decided, a later scan of a longer record starts
    there)."""
    u = np.asarray(displacement, float)
    f = np.asarray(force, float)
    n = len(u)
    start = max(int(start), 0)
    if n < 2:
        return None, start
    running = np.maximum.accumulate(f)
    # window end: the last output j with u_j <= u_i + travel
    ends = np.searchsorted(u, u + travel * (1 + 1e-12), side="right") - 1
    for i in range(start, n - 1):
        if u[-1] - u[i] < travel * (1 - 1e-12):
            return None, i
        j = ends[i]
        if j > i and f[i + 1 : j + 1].max() <= (1.0 + rise) * running[i]:
            return i, i
    return None, max(start, n - 1)


class PlateauSearch:
    """:func:`plateau_index` on a growing record, each output decided once: ``check(u, f)``
    after every few outputs costs the new outputs' windows only."""

    def __init__(self, travel: float, rise: float = PLATEAU_RISE):
        self.travel, self.rise = travel, rise
        self.next = 0
        self.found: int | None = None

    def check(self, displacement, force) -> int | None:
        if self.found is None:
            self.found, self.next = _scan(displacement, force, self.travel, self.rise, self.next)
        return self.found


def mobilized(
    displacement, force, travel: float, rise: float = PLATEAU_RISE, start: int = 0
) -> tuple[int, bool]:
    """The output of F_mob and whether the force stopped rising: (the largest force up to
    the end of the travel after :func:`plateau_index`, True), or (the largest of the whole
    record, False) without one."""
    u = np.asarray(displacement, float)
    f = np.asarray(force, float)
    if not len(f):
        return 0, False
    i = plateau_index(u, f, travel, rise, start)
    if i is None:
        return int(np.argmax(f)), False
    end = int(np.searchsorted(u, u[i] + travel * (1 + 1e-12), side="right"))
    return int(np.argmax(f[:end])), True


def sliding_onset(
    displacement,
    slip,
    tolerance: float,
    keep_pace: float = KEEP_PACE,
    min_run: float = 0.0,
    force=None,
) -> int | None:
    """First output i after which the slip keeps pace with the push for the rest of the
    record (slip_j - slip_i >= keep_pace (u_j - u_i) - tolerance for every j > i), with at
    least ``min_run`` of push after it and, given ``force``, a force there of at least 90 %
    of the median force after it (the force has stopped rising)."""
    u = np.asarray(displacement, float)
    s = np.asarray(slip, float)
    n = len(u)
    if n < 2:
        return None
    g = s - keep_pace * u
    # the least g_j over j > i: the condition is g_j - g_i >= -tolerance for all of them
    after = np.minimum.accumulate(g[::-1])[::-1]
    ok = after[1:] >= g[:-1] - tolerance
    ok &= u[-1] - u[:-1] >= min_run
    for i in np.nonzero(ok)[0]:
        if force is None or force[i] >= 0.9 * np.median(force[i:]):
            return int(i)
    return None
