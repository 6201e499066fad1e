"""granucol's FE problems (``long-column``, ``uniaxial-strain``, ``mobilization``) as decks.

Each builder makes the same :class:`granucol.fem.Problem` granucol solves
(through :mod:`granucol.fem.problems` and the public :mod:`granucol.fem`
API) and writes it with :func:`granucol.export.deck.write_problem`.

The mobilization deck (thesis 6.3.2b). granucol holds the support stress
constant and pushes the loaded end by a platen until the column slides
(``path="granucol"``, the ABAQUS default). CalculiX's penalty-friction
Newton cycles on that path (the wall changes from stick to slip node by node
while the support is already at full value) and converged only when every
load was ramped together: ``path="proportional"`` (the CalculiX default)
ramps the support, the weight and the platen from zero together, to a
platen displacement beyond the elastic shortening at the mobilization load.
For a weightless elastic column with Coulomb friction the problem is
positively homogeneous in the loads, so along that path the column slides
from the start and the loaded-end force at the end of the step is the
mobilization force of the full support (``verify calculix`` compares it).
With surface-to-surface contact (``ContactSettings(kind="surface-to-surface")``)
CalculiX converges on granucol's path too.

The platen travel (:func:`mobilization_travel`) follows the material the
deck writes: a cap case written as elastic (``substitute_elastic``) travels 3
times the elastic shortening, not the cap's compaction. The load history
(``history.preload``, ``history.bottom = "free"``) is not written: a case that
sets it is refused (:func:`check_history`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from granucol.errors import InputError
from granucol.export.deck import ContactSettings, ExportedDeck, StepSpec, write_problem

PROBLEMS = ("long-column", "uniaxial-strain", "mobilization")
PATHS = ("granucol", "proportional")
#: platen travel of the mobilization deck, in units of the estimated shortening at the onset
MOBILIZATION_TRAVEL = 3.0


def _model(case: Any, model: str | None) -> str:
    from granucol.cases import MATERIAL_MODELS

    name = model or case.material.model
    if name not in MATERIAL_MODELS:
        raise InputError(f"must be one of {', '.join(MATERIAL_MODELS)}", field="model")
    return name


def check_history(case: Any) -> None:
    """Refuse a load history the mobilization deck does not write (one step, no preload)."""
    h = case.history
    if h.preload > 0:
        raise InputError("the mobilization deck has no load history (one push from the "
                         f"unloaded column), got {h.preload:g} MPa: set history.preload=0",
                         field="history.preload")
    if h.bottom != "support":
        raise InputError("the mobilization deck holds loading.support at the far end, got "
                         f"{h.bottom!r}: set history.bottom=support", field="history.bottom")


def mobilization_problem(case: Any, displacement: float, rough_platen: bool = False,
                         path: str = "granucol") -> Any:
    """The FE mobilization problem of a case with the platen pushed by ``displacement`` at t = 1."""
    from granucol.fem import Face, Problem, WallContact
    from granucol.fem.problems import material_of, mesh_from_case
    from granucol.mobilization import MOBILIZATION_MESH

    if path not in PATHS:
        raise InputError(f"must be granucol or proportional, got {path!r}", field="path")
    proportional = path == "proportional"
    mesh = mesh_from_case(case, case.column.length, MOBILIZATION_MESH)
    hold = Face.traction(case.loading.support, ramp=proportional)
    push = Face.platen(displacement, rough=rough_platen)
    top, bottom = (push, hold) if case.loading.direction == "down" else (hold, push)
    return Problem(mesh=mesh, material=material_of(case), wall=WallContact(mu=case.wall.mu),
                   top=top, bottom=bottom, body_force=case.material.unit_weight,
                   ramp_body_force=proportional)


def mobilization_travel(case: Any, model: str) -> float:
    """Default platen travel: MOBILIZATION_TRAVEL x the shortening at the Janssen load.

    Elastic: ``sigma_J L / M`` (M the constrained modulus); cap models add the
    compaction of eq 4.14 at that stress, W [1 - exp(-D sigma_J)], over L.
    """
    from granucol import janssen

    m = case.material
    column = janssen.column_from_case(case)
    try:
        sigma = column.mobilization_stress(case.loading.support, case.column.length,
                                           case.loading.direction)
    except InputError:
        sigma = case.loading.support
    sigma = max(sigma, case.loading.support, 1e-6)
    M = m.E * (1 - m.nu) / ((1 + m.nu) * (1 - 2 * m.nu))
    strain = sigma / M
    if model in ("cap", "cap-thesis"):
        strain += m.cap.W * (1.0 - math.exp(-m.cap.D * sigma))
    return MOBILIZATION_TRAVEL * strain * case.column.length


def _mobilization_setup(case: Any, name: str, chosen: str, displacement: float | None,
                        steps: int | None, comments: list[str]):  # fmt: skip
    """The mobilization problem written as ``name``, its step and the platen travel (mm)."""
    check_history(case)
    if name != case.material.model:
        case = case.with_overrides({"material.model": name})
    travel = displacement if displacement is not None else mobilization_travel(case, name)
    if not (travel > 0 and math.isfinite(travel)):
        raise InputError(f"must be > 0, got {travel:g} mm", field="displacement")
    prob = mobilization_problem(case, travel, rough_platen=False, path=chosen)
    what = ("support, weight and platen ramped together" if chosen == "proportional"
            else "support held, platen pushed")
    step_list = [StepSpec("PUSH", 1.0, increments=steps if steps is not None else 20,
                          description=f"mobilization: {what} ({travel:.6g} mm)")]
    comments.append(f"mobilization path '{chosen}': {what}; loaded end "
                    f"{'top' if case.loading.direction == 'down' else 'bottom'}")
    return prob, step_list, travel


def export_problem(
    case: Any,
    problem: str,
    dialect: str = "abaqus",
    model: str | None = None,
    length: float | None = None,
    displacement: float | None = None,
    steps: int | None = None,
    top_rough: bool = True,
    path: str | None = None,
    contact: ContactSettings | None = None,
    substitute_elastic: bool = False,
) -> ExportedDeck:
    """The deck of one of :data:`PROBLEMS` for a case (CLI: ``granucol fem export``).

    ``model`` defaults to the case's (long-column: always elastic, as granucol
    runs it); ``length``/``displacement``/``steps`` as the ``granucol fem``
    commands; ``path`` (mobilization only) defaults to ``granucol`` for ABAQUS
    and ``proportional`` for CalculiX (module docstring). A model the dialect
    lacks (CalculiX: cap, Drucker-Prager) raises :class:`InputError` naming
    ``material.model`` unless ``substitute_elastic`` asks for its elastic part.
    """
    from granucol.export.materials import check_dialect, substitution_note
    from granucol.fem import problems as fp

    if problem not in PROBLEMS:
        raise InputError(f"must be one of {', '.join(PROBLEMS)}, got {problem!r}",
                         field="PROBLEM")
    comments = [f"case '{case.name}': {case.description}".rstrip(": ")]
    asked = None
    if problem != "long-column":
        asked = _model(case, model)
        written = check_dialect(asked, dialect, substitute_elastic)
        if written != asked:
            comments.append(substitution_note(asked))
    if problem == "long-column":
        setup = fp.long_column(case, length=length or fp.LONG_COLUMN_LENGTH, top_rough=top_rough)
        name = "elastic"
        step_list = [StepSpec("SURCHARGE", 1.0, increments=1,
                              description="surcharge on the top face, frictional wall")]
        title = "granucol long-column (thesis 6.1.2)"
        prob = setup.problem
    elif problem == "uniaxial-strain":
        name = written
        setup = fp.uniaxial_strain(
            case, model=name, length=length or fp.UNIAXIAL_LENGTH,
            displacement=displacement or fp.UNIAXIAL_DISPLACEMENT, steps=steps,
            top_rough=top_rough)  # fmt: skip
        n = steps if steps is not None else (1 if name == "elastic" else 20)
        step_list = [StepSpec("PLATEN", 1.0, increments=n,
                              description="rigid platen pushed into the top face")]
        title = "granucol uniaxial-strain (thesis 6.2.1)"
        prob = setup.problem
    else:
        name = written
        chosen = path or ("proportional" if dialect == "calculix" else "granucol")
        prob, step_list, travel = _mobilization_setup(case, name, chosen, displacement, steps,
                                                      comments)  # fmt: skip
        title = "granucol mobilization (thesis 6.3.2b)"
    deck = write_problem(prob, step_list, dialect, title, case.material, name, contact,
                         comments)
    deck.problem = problem
    deck.info["model"] = name
    if asked is not None and asked != name:
        deck.notes.insert(0, substitution_note(asked))
        deck.info["model_asked"] = asked
    if problem == "mobilization":
        deck.info.update(path=chosen, displacement=travel)
    return deck


def with_(settings: ContactSettings | None, **changes: Any) -> ContactSettings:
    return dataclasses.replace(settings or ContactSettings(), **changes)
