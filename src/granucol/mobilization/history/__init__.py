"""Mobilization after a load history a user can state (fill, preload, release, bottom, push).

A part of the mobilization test: :func:`granucol.mobilization.fem_mobilization` and
:func:`granucol.mobilization.janssen_mobilization` send a case with a history here; this
package builds on the test's own pieces (:mod:`..onset`, :mod:`..fem_result`,
:mod:`..janssen`) and reaches nothing above them.

- :mod:`.stages` a stage: converged increments from the state of the stage before
- :mod:`.fem` the finite-element history and the push afterwards, composed of
  :mod:`.driver` (the stages before the push), :mod:`.push` (the platen driven to sliding)
  and :mod:`.results` (the result and its JSON)
- :mod:`.janssen` Janssen's slice model of the same history (closed forms)
- :mod:`.locked_in` the lateral stress of a confined slice after loading and unloading (the
  cap's loading ratio, elastic unloading, the cone's bounds) and :mod:`.slices` the slice
  model of the history with it (a free-bottom column held by the locked-in radial stress)
"""

from granucol.mobilization.history.fem import (
    HistoryMobilization,
    history_given,
    history_mobilization,
)
from granucol.mobilization.history.janssen import JanssenHistory, janssen_history
from granucol.mobilization.history.slices import SliceHistory, slice_history

__all__ = ["HistoryMobilization", "JanssenHistory", "SliceHistory", "history_given",
           "history_mobilization", "janssen_history", "slice_history"]
