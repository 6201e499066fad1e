"""Input decks for ABAQUS/Standard and CalculiX of granucol's FE problems.

- :mod:`.inp` the keyword language: a line writer and a parser
- :mod:`.materials` granucol's materials as *ELASTIC, *DRUCKER PRAGER, *CAP PLASTICITY /
  *CAP HARDENING (the mapping of the parameters)
- :mod:`.deck` a :class:`granucol.fem.Problem` as a deck (sets, surfaces, the rigid tube,
  contact with friction, faces, steps, printed output)
- :mod:`.problems` the problems granucol runs: long-column, uniaxial-strain, mobilization
"""

from granucol.export.deck import DIALECTS, ContactSettings, ExportedDeck, StepSpec, write_problem
from granucol.export.problems import PATHS, PROBLEMS, export_problem

__all__ = [
    "DIALECTS",
    "PATHS",
    "PROBLEMS",
    "ContactSettings",
    "ExportedDeck",
    "StepSpec",
    "export_problem",
    "write_problem",
]
