"""Mobilization after a load history a user can state (fill, preload, release, bottom, push).

- :mod:`.stages` a stage: converged increments from the state of the stage before
- :mod:`.fem` the finite-element history and the push afterwards, composed of
  :mod:`.driver` (the stages before the push), :mod:`.push` (the platen driven to sliding)
  and :mod:`.results` (the result and its JSON)
- :mod:`.janssen` Janssen's slice model of the same history (closed forms)
- :mod:`.report` the data of the report section "Mobilization after a load history"
"""

from granucol.history.fem import HistoryMobilization, history_given, history_mobilization
from granucol.history.janssen import JanssenHistory, janssen_history

__all__ = ["HistoryMobilization", "JanssenHistory", "history_given", "history_mobilization",
           "janssen_history"]
