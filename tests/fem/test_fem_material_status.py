"""What the solver asks of the material and what it does with the answer.

The first iterate of an increment asks for the prediction operator (a zero increment
after a plastic step: the tangent of continued loading); a point whose local return did not
converge fails its status and the increment is cut back, never accepted.
"""

from __future__ import annotations

import numpy as np
from fem_materials import LimitedCap

from granucol.cases import load_case
from granucol.constitutive import DruckerPragerCap
from granucol.constitutive.base import STATUS_CAP_NOT_CONVERGED
from granucol.fem import LoadPath, solve
from granucol.fem.problems import material_of, uniaxial_strain
from granucol.fem.system import System

CASE = load_case("alumina-pmma", {"mesh.nr": 3, "mesh.nz": 4})


def _uniaxial(material=None, steps=6, case=CASE):
    setup = uniaxial_strain(case, model="cap", steps=steps)
    problem = setup.problem
    if material is not None:
        import dataclasses

        problem = dataclasses.replace(problem, material=material)
    return problem, setup.path


def _cap(local_maxit: int) -> DruckerPragerCap:
    mat = material_of(CASE, "cap")
    assert isinstance(mat, DruckerPragerCap)
    mat.local_maxit = local_maxit  # instance setting: the class default is untouched
    return mat


def test_a_failed_status_cuts_back_instead_of_being_accepted():
    """Increments whose material status fails are cut back; the smaller ones converge to
    the same solution as the unrestricted material (nothing failed was accepted)."""
    problem, path = _uniaxial()
    reference = solve(problem, path)
    assert reference.converged and sum(s.cutbacks for s in reference.steps) == 0
    base = problem.material
    limited = LimitedCap(base.E, base.nu, base.alpha, base.k, base.R, base.W, base.D, base.X0)
    logs: list[str] = []
    fragile, _ = _uniaxial(limited)
    res = solve(fragile, path, log=logs.append)
    assert res.converged, res.message
    assert sum(s.cutbacks for s in res.steps) >= 1
    assert any("local integration failed" in line for line in logs)
    # the same solution up to the increment-size dependence of incremental plasticity with
    # friction (2e-6 relative here)
    top = reference.last.reactions["top"]
    assert abs(res.last.reactions["top"] - top) <= 1e-4 * abs(top)
    # the accepted increments are the small ones: each strain increment within the limit
    asm = System(fragile).asm
    u_prev = np.zeros(asm.mesh.n_dofs)
    for step in res.steps:
        de = asm.strain(step.state.u) - asm.strain(u_prev)
        assert np.abs(de).max() <= limited.limit
        u_prev = step.state.u


def test_an_unconverged_cap_return_is_never_accepted():
    """The cap's local Newton needs about 10 iterations from any start; with 3 allowed no
    return converges: every increment is cut back down to the minimum and the run stops
    with the reason, keeping no state built on an unconverged return."""
    problem, path = _uniaxial(_cap(3))
    res = solve(problem, LoadPath(dt=path.dt, dt_min=1e-3 * path.dt, t_end=path.t_end))
    assert not res.converged and not res.steps
    assert "local integration failed" in res.message
    assert f"status {-STATUS_CAP_NOT_CONVERGED}" in res.message


def test_the_first_iterate_needs_the_prediction_operator(monkeypatch):
    """Asking the material for its consistent tangent (elastic, the derivative for
    unloading) at the first iterate instead of its prediction makes every increment after
    the first need more iterations (the soft cap overshoots: 5 instead of 3 on this mesh):
    the prediction is what the Newton loop needs there."""
    problem, path = _uniaxial(steps=8, case=load_case("alumina-pmma", {"mesh.nr": 6,
                                                                       "mesh.nz": 8}))
    predicted = solve(problem, path)
    evaluate = System.evaluate

    def without_prediction(self, u, start, t, tangent="consistent"):
        return evaluate(self, u, start, t, "consistent" if tangent == "prediction" else tangent)

    monkeypatch.setattr(System, "evaluate", without_prediction)
    elastic_first = solve(problem, path)
    assert predicted.converged and elastic_first.converged
    later = [s.iterations for s in predicted.steps[1:]]
    later_elastic = [s.iterations for s in elastic_first.steps[1:]]
    assert max(later) <= 3
    assert all(a < b for a, b in zip(later, later_elastic, strict=True)), (later, later_elastic)
    # the same solution either way (the tangent changes the path, not the answer)
    top = predicted.last.reactions["top"]
    assert abs(elastic_first.last.reactions["top"] - top) <= 1e-8 * abs(top)
