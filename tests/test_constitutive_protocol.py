"""The one material protocol: what a caller asks for (the tangent kind) and the status.

Every model answers ``update(stress, state, dstrain, tangent)`` with an ``Update``: the
stress and state do not depend on the tangent asked for, ``"none"`` returns no tangent, and
a local return that does not converge is a failed (negative) status, not a silent re-route.
The material-point driver cuts an increment back on a failed status.
"""

from __future__ import annotations

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import DruckerPragerCap, from_case
from granucol.constitutive.base import (
    REGIME_CAP,
    STATUS_CAP_NOT_CONVERGED,
    Material,
    Update,
    failed,
    status_bits,
)
from granucol.constitutive.driver import hydrostatic
from granucol.errors import ConvergenceError

MODELS = ("elastic", "drucker-prager", "cap", "cap-thesis")
PATHS = ("python", "numba")


def _material(model):
    return from_case(load_case("alumina-pmma"), model)


def _inputs(mat, n=300, seed=2):
    rng = np.random.default_rng(seed)
    stress = rng.normal(size=(n, 4)) * 0.01
    stress[:, :3] -= 0.05
    state = mat.initial_state(n)
    if "X" in mat.state_names:
        state[:, mat.state_index("X")] = rng.uniform(0.0, 0.4, n)
    de = rng.normal(size=(n, 4)) * rng.choice([0.0, 1e-5, 1e-3, 1e-2], size=(n, 1))
    return stress, state, de


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("model", MODELS)
def test_tangent_kind_changes_only_the_tangent(model, path, monkeypatch):
    monkeypatch.setenv("GRANUCOL_NUMBA", "0" if path == "python" else "1")
    mat = _material(model)
    assert isinstance(mat, Material)
    stress, state, de = _inputs(mat)
    ups = {kind: mat.update(stress, state, de, kind)
           for kind in ("consistent", "prediction", "none")}  # fmt: skip
    for kind, up in ups.items():
        assert isinstance(up, Update)
        np.testing.assert_array_equal(up.stress, ups["consistent"].stress, err_msg=kind)
        np.testing.assert_array_equal(up.state, ups["consistent"].state, err_msg=kind)
        assert up.status.shape == (stress.shape[0],) and up.status.dtype == np.int64
        assert not failed(up.status).any()
    assert ups["none"].tangent is None
    assert ups["consistent"].tangent.shape == (stress.shape[0], 4, 4)
    # notes about the prediction operator aside, the status is that of the return
    np.testing.assert_array_equal(status_bits(ups["none"].status),
                                  status_bits(ups["consistent"].status))  # fmt: skip
    with pytest.raises(ValueError, match="tangent must be one of"):
        mat.update(stress, state, de, "secant")


@pytest.mark.parametrize("path", PATHS)
def test_an_unconverged_cap_return_is_a_failed_status_not_a_corner(path, monkeypatch):
    """A cap return cut off after 3 local iterations (it needs about 10): status < 0 with
    the cap bit, and the point stays a cap point (no silent re-route to the corner)."""
    monkeypatch.setenv("GRANUCOL_NUMBA", "0" if path == "python" else "1")
    mat = _material("cap")
    stress = np.array([[-0.05, -0.05, -0.05, 0.0]])
    state = np.array([[0.0, 0.15, 0.0]])
    de = np.array([[-0.002, -0.004, -0.001, 0.001]])
    ok = mat.update(stress, state, de)
    assert ok.status[0] == 0 and int(ok.state[0, 2]) == REGIME_CAP
    mat.local_maxit = 3
    bad = mat.update(stress, state, de)
    assert failed(bad.status)[0]
    assert status_bits(bad.status)[0] & STATUS_CAP_NOT_CONVERGED
    assert int(bad.state[0, 2]) == REGIME_CAP
    assert DruckerPragerCap.local_maxit > 3  # the instance setting, not the class default


class _Limited(DruckerPragerCap):
    """The cap with its return reported failed for volumetric increments beyond a limit."""

    limit = 4e-3

    def update(self, stress, state, dstrain, tangent="consistent"):
        up = super().update(stress, state, dstrain, tangent)
        big = np.abs(np.asarray(dstrain)[:, :3].sum(axis=1)) > self.limit
        return up._replace(status=np.where(big, -STATUS_CAP_NOT_CONVERGED, up.status))


def _limited(limit):
    mat = _material("cap")
    out = _Limited(mat.E, mat.nu, mat.alpha, mat.k, mat.R, mat.W, mat.D, mat.X0)
    out.limit = limit
    return out


def test_the_driver_cuts_back_a_failed_status():
    """Hydrostatic loading in 5 increments: the first ones exceed the limit and are cut
    back; the run ends on the same state as the default cap (converged returns only)."""
    reference = hydrostatic(_material("cap"), 0.1, 5)
    res = hydrostatic(_limited(4e-3), 0.1, 5)
    assert sum(res.newton_iterations) > sum(reference.newton_iterations)
    np.testing.assert_allclose(res.stress[-1], reference.stress[-1], rtol=0, atol=1e-12)
    # the plastic volume of the loading leg (path-independent for hydrostatic compaction)
    np.testing.assert_allclose(res.eps_v[5], reference.eps_v[5], rtol=1e-6)


def test_the_driver_refuses_what_it_cannot_cut_back():
    with pytest.raises(ConvergenceError, match="local integration of the material failed"):
        hydrostatic(_limited(1e-9), 0.1, 5)
