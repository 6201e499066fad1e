"""``cap-thesis``: the thesis's own cap algorithm (Appendix B, sections 5.3.2-5.3.3), vectorized.

A re-implementation of the algorithmic intent of the Fortran UMAT of Appendix B (not a
transcription), kept to compare against the implicit :class:`DruckerPragerCap`:

- the strain increment is cut into ``substeps = 10`` equal sub-increments (INCRNT);
- cone side: Drucker-Prager radial return (eqs 5.18-5.23); the cap is then moved back by the
  dilatant plastic volume change with a slope ``dL/d kappa`` LINEARIZED at the start of the
  sub-step; if the returned stress lies beyond the moved cap, the corner is found from that
  linearization (the "dilatancy and corner coding"); the cap never passes the origin;
- cap side: the cap position L is found by a modified regula falsi (Illinois) on eq 5.31,
  ``sqrt(J2) + G R^2 gamma sqrt(J2) = sqrt(J2_trial)``, with the Fortran's loose tolerance
  (CONV = 0.001 of the cone strength) and 60 iterations at most;
- tangent: the CONTINUUM elasto-plastic matrix ``De - (De:n)(n:De)/H`` of the regime of the
  last sub-step (elastic, cone or cap; corner states use the cap matrix), not the
  algorithmic one.

Deliberate departures from the printed listing (bugs/errata, see docs/constitutive.md):
hardening in the hydrostatic-stress form of eq 4.14 (``kappa = W [1 - exp(-D X/3)]``, as
in :mod:`.plasticity`); trial stresses beyond the apex return to the apex (the listing gives a
negative scaling there), and so does a linearized corner point that falls beyond it; the
continuum Drucker-Prager matrix has its shear diagonal ``G`` and the symmetric ``h_r h_z``
terms (the listing prints ``-HRZ*HRZ/H`` and ``HZ*HZ``); the cap hardening modulus includes
``dL/dX`` and any cohesion k is honoured (the listing has k = 0). Saturated hardening
(``kappa'(X)`` underflowing to 0 at X ~ 10^3 MPa) gives the elastic tangent and no NaN.
"""

from __future__ import annotations

import numpy as np

from granucol.constitutive.base import (
    REGIME_APEX,
    REGIME_CAP,
    REGIME_CONE,
    REGIME_CORNER,
    REGIME_ELASTIC,
    STATUS_NOT_CONVERGED,
    TangentKind,
    Update,
    check_arrays,
    check_tangent_kind,
    invariants,
    isotropic_tangent,
    unit_m,
)
from granucol.constitutive.plasticity import DruckerPragerCap

CONV = 1e-3  # the listing's relative tolerance
NIT = 60  # regula falsi iterations at most
SUBSTEPS = 10  # INCRNT


class ThesisCap(DruckerPragerCap):
    """Appendix B algorithm: explicit sub-stepping, regula falsi, continuum tangent.

    Same parameters and state (``eps_v_p``, ``X``, ``regime``) as :class:`DruckerPragerCap`.
    """

    name = "cap-thesis"

    def __init__(self, *args, substeps: int = SUBSTEPS, conv: float = CONV, **kwargs):
        super().__init__(*args, **kwargs)
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        if not 0 < conv < 1:
            raise ValueError("conv must lie in (0, 1)")
        self.substeps = int(substeps)
        self.conv = float(conv)

    @property
    def stress_tolerance(self) -> float:
        """Relative stress accuracy a driver can ask for.

        The regula falsi stops when sqrt(J2) is within ``conv`` (0.1 %) of the cone strength,
        in each of the 10 sub-steps; the errors add up to about 1 % of the stress.
        """
        return 10.0 * self.conv

    # ------------------------------------------------------------------ one sub-step
    def _substep(self, stress: np.ndarray, X: np.ndarray, dstrain: np.ndarray):
        K, G, p = self.K, self.G, self.cap
        ncomp = stress.shape[-1]
        m = unit_m(ncomp)
        trial = stress + dstrain @ isotropic_tangent(K, G, ncomp).T
        i1_tr, t_tr, s_tr = invariants(trial)
        xi_tr = -i1_tr
        n = xi_tr.shape[0]
        L_n = np.maximum(p.L(X), 0.0)
        F = self._F
        tol = 1e-12 * (np.abs(xi_tr) + t_tr + p.k + 1e-4 * self.E)

        xi = xi_tr.copy()
        t = t_tr.copy()
        X_new = X.copy()
        regime = np.full(n, REGIME_ELASTIC, dtype=np.int64)
        unconverged = np.zeros(n, dtype=bool)

        # ---------------- cone side: radial return + dilatancy / corner coding
        cone_side = xi_tr <= L_n
        fd = t_tr - np.minimum(F(xi_tr), F(L_n))
        cone = cone_side & (fd > tol)
        if cone.any():
            c = np.flatnonzero(cone)
            h = 9.0 * K * p.alpha**2 + G
            dil = 3.0 * p.alpha * fd[c] / h  # dilatant plastic volumetric strain (> 0)
            xi1 = xi_tr[c] + 3.0 * K * dil
            t1 = F(xi1)
            apex = t_tr[c] - G * fd[c] / h < 0.0  # departure: return to the apex
            xi1 = np.where(apex, -p.k / p.alpha, xi1)
            dil = np.where(apex, (xi1 - xi_tr[c]) / (3.0 * K), dil)
            reg = np.where(apex, REGIME_APEX, REGIME_CONE)
            Ln = L_n[c]
            # dL/dkappa linearized at the sub-step start, kept as its inverse dkappa/dL: the
            # hardening saturates (dkappa -> 0 for large X) without an overflow or a NaN
            inv_slope = p.dkappa(X[c]) / p.dL
            moving = Ln > 0.0
            with np.errstate(divide="ignore", over="ignore"):  # saturated: drop -> inf
                drop = np.where(inv_slope > 0.0, dil / inv_slope, np.inf)
            L1 = np.where(moving, np.maximum(Ln - drop, 0.0), 0.0)
            beyond = moving & (xi1 > L1)
            # corner, linearized: (slope xi_tr + 3K Ln) / (3K + slope)
            xc = (xi_tr[c] + 3.0 * K * Ln * inv_slope) / (1.0 + 3.0 * K * inv_slope)
            # a tension trial can put the linearized corner beyond the apex: stop at the apex
            xc = np.maximum(xc, -p.k / p.alpha)
            xi1 = np.where(beyond, xc, xi1)
            L1 = np.where(beyond, np.maximum(xc, 0.0), L1)
            at_origin = ~moving & (xi1 > 0.0)  # cap at the origin: stay inside it
            xi1 = np.where(at_origin, 0.0, xi1)
            reg = np.where(beyond | at_origin, REGIME_CORNER, reg)
            t1 = np.maximum(np.minimum(F(xi1), F(np.maximum(L1, 0.0))), 0.0)
            t1 = np.where(apex & ~beyond & ~at_origin, 0.0, t1)
            reg = np.where((t1 <= 0.0) & (reg == REGIME_CORNER), REGIME_APEX, reg)
            xi[c], t[c], regime[c] = xi1, t1, reg
            X_new[c] = np.maximum(L1 * (1.0 + p.R * p.alpha) + p.R * p.k, p.x_min)

        # ---------------- cap side: modified regula falsi on L
        cap_side = ~cone_side
        X_n = X
        inside = cap_side & (xi_tr <= X_n) & (t_tr <= self._t_cap(xi_tr, X_n) + tol)
        capm = cap_side & ~inside
        if capm.any():
            c = np.flatnonzero(capm)
            xi1, t1, L1, corner, done = self._regula_falsi(xi_tr[c], t_tr[c], X_n[c])
            xi[c], t[c] = xi1, t1
            unconverged[c] = ~done
            X_new[c] = L1 * (1.0 + p.R * p.alpha) + p.R * p.k
            regime[c] = np.where(corner, REGIME_CORNER, REGIME_CAP)

        safe = t_tr > 0
        ratio = np.where(safe, t / np.where(safe, t_tr, 1.0), 0.0)
        stress_new = (-xi)[:, None] * m / 3.0 + ratio[:, None] * s_tr
        return stress_new, X_new, regime, i1_tr, unconverged

    def _F(self, xi: np.ndarray) -> np.ndarray:
        return self.cap.k + self.cap.alpha * xi

    def _t_cap(self, xi: np.ndarray, X: np.ndarray) -> np.ndarray:
        """sqrt(J2) on the cap at xi (eq 5.25, Appendix B's SRJ2C)."""
        L = np.maximum(self.cap.L(X), 0.0)
        return np.sqrt(np.maximum((X - L) ** 2 - (xi - L) ** 2, 0.0)) / self.cap.R

    def _regula_falsi(self, xi_tr, t_tr, X_n):
        K, G, p = self.K, self.G, self.cap
        kappa_n = p.kappa(X_n)

        def X_of(L):
            return L * (1.0 + p.R * p.alpha) + p.R * p.k

        def residual(L):
            X = X_of(L)
            xi = xi_tr - 3.0 * K * (p.kappa(X) - kappa_n)
            tcap = self._t_cap(xi, X)
            d = xi - L
            beyond_tip = xi > X
            inside_cone = xi < L
            srj2t = tcap + G * p.R**2 * tcap * (p.kappa(X) - kappa_n) / (
                3.0 * np.where(d > 0, d, 1.0)
            )
            fc = (t_tr - srj2t) / np.maximum(t_tr + srj2t, 1e-300)
            fc = np.where(beyond_tip, (xi - L) / np.maximum(X - L, 1e-300), fc)
            fc = np.where(inside_cone, (xi - X) / np.maximum(X - L, 1e-300), fc)
            return fc, xi, tcap, srj2t, beyond_tip | inside_cone

        L_l = np.maximum(p.L(X_n), 0.0)
        L_r = xi_tr.copy()
        Xl = X_n
        span = Xl - L_l
        fl = np.where(
            xi_tr >= Xl,
            (xi_tr - L_l) / np.where(span > 0, span, 1.0),
            2.0 * t_tr / np.maximum(t_tr + self._t_cap(xi_tr, Xl), 1e-300) - 1.0,
        )
        fl = np.where(span > 0, fl, 1.0)
        fr, *_ = residual(L_r)
        fr = np.minimum(fr, -1e-300)
        comp = self.conv * self._F((fl * X_of(L_r) - fr * Xl) / np.maximum(fl - fr, 1e-300))
        done = np.zeros(xi_tr.shape, dtype=bool)
        fold = np.zeros(xi_tr.shape)
        L = L_l.copy()
        xi = xi_tr.copy()
        tc = np.zeros_like(xi_tr)
        for _ in range(NIT):
            L_try = (fl * L_r - fr * L_l) / np.where(fl != fr, fl - fr, 1.0)
            L = np.where(done, L, L_try)
            fc, xi_c, tc_c, srj2t, out = residual(L)
            xi = np.where(done, xi, xi_c)
            tc = np.where(done, tc, tc_c)
            near_corner = (fc > 0) & (xi_c - L <= self.conv * (X_of(L) - xi_c))
            conv = ~out & ((np.abs(t_tr - srj2t) <= comp) | near_corner)
            newly = ~done & conv
            done = done | newly
            if done.all():
                break
            act = ~done
            pos = act & (fc > 0)
            neg = act & ~(fc > 0)
            # fc > 0: more compaction needed, the root lies towards L_r
            L_l = np.where(pos, L, L_l)
            fr = np.where(pos & (fold > 0), 0.5 * fr, fr)
            fl = np.where(pos, fc, fl)
            L_r = np.where(neg, L, L_r)
            fl = np.where(neg & (fold < 0), 0.5 * fl, fl)
            fr = np.where(neg, fc, fr)
            fold = np.where(act, fc, fold)
        # not converged: set a final cap on the ellipse (as the listing does)
        X = X_of(L)
        xi = np.where(done, xi, np.clip(xi, L, X))
        tc = np.where(done, tc, self._t_cap(xi, X))
        t = np.where(t_tr > 0, tc, 0.0)
        ratio_cone = t / np.maximum(self._F(xi), 1e-300)
        corner = (ratio_cone >= 0.99) & (ratio_cone <= 1.0 + 1e-12)
        return xi, t, L, corner, done

    # ------------------------------------------------------------------ tangent
    def _continuum_tangent(self, stress: np.ndarray, X: np.ndarray, regime: np.ndarray):
        K, G, p = self.K, self.G, self.cap
        ncomp = stress.shape[-1]
        m = unit_m(ncomp)
        de = isotropic_tangent(K, G, ncomp)
        n = stress.shape[0]
        D = np.broadcast_to(de, (n, ncomp, ncomp)).copy()
        i1, t, s = invariants(stress)
        xi = -i1
        cone = regime == REGIME_CONE
        if cone.any():
            tt = np.where(t[cone] > 0, t[cone], 1.0)
            h = 3.0 * K * p.alpha * m + G * s[cone] / tt[:, None]
            H = 9.0 * K * p.alpha**2 + G
            D[cone] -= h[:, :, None] * h[:, None, :] / H
        cap = (regime == REGIME_CAP) | (regime == REGIME_CORNER)
        if cap.any():
            Xc = X[cap]
            L = np.maximum(p.L(Xc), 0.0)
            dL = np.where(p.L(Xc) > 0, p.dL, 0.0)
            # g = (xi - L)^2 + R^2 J2 - (X - L)^2 ; tension-positive dg/dI1 = -2 (xi - L)
            ah = -2.0 * (xi[cap] - L)
            R2 = p.R**2
            h = 3.0 * K * ah[:, None] * m + 2.0 * G * R2 * s[cap]
            j2 = t[cap] ** 2
            dg_dX = -2.0 * (xi[cap] - L) * dL - 2.0 * (Xc - L) * (1.0 - dL)
            # d kappa = -3 ah dlambda (compaction), dX = d kappa / kappa'(X)
            # H = 9K ah^2 + 4G R^4 J2 + 3 dg/dX ah / kappa'(X), formed as kappa' / (H kappa')
            # so that saturated hardening (kappa' -> 0 for large X) gives 1/H -> 0, the
            # elastic tangent, without an overflow
            kp = p.dkappa(Xc)
            den = (9.0 * K * ah**2 + 4.0 * G * R2 * R2 * j2) * kp + dg_dX * 3.0 * ah
            inv_H = np.where(den != 0, kp / np.where(den != 0, den, 1.0), 0.0)
            D[cap] -= h[:, :, None] * h[:, None, :] * inv_H[:, None, None]
        D[regime == REGIME_APEX] = 0.0
        return D

    def update(self, stress, state, dstrain, tangent: TangentKind = "consistent") -> Update:
        """Sub-stepped update; the tangent (for ``"consistent"`` and ``"prediction"`` alike)
        is the continuum matrix of the last sub-step's regime, as in the listing. Regula
        falsi returns that stopped unconverged are accepted, as the listing does, with the
        note ``STATUS_NOT_CONVERGED``."""
        check_tangent_kind(tangent)
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state)
        X = np.maximum(state[:, 1], self.cap.x_min)
        sub = dstrain / self.substeps
        eps_v_p = state[:, 0].copy()
        regime = np.zeros(stress.shape[0], dtype=np.int64)
        status = np.zeros(stress.shape[0], dtype=np.int64)
        s = stress
        for _ in range(self.substeps):
            s_new, X, regime, i1_tr, unconverged = self._substep(s, X, sub)
            status |= np.where(unconverged, STATUS_NOT_CONVERGED, 0)
            eps_v_p += (i1_tr - s_new[:, :3].sum(axis=1)) / (3.0 * self.K)
            s = s_new
        state_new = state.copy()
        state_new[:, 0] = eps_v_p
        state_new[:, 1] = X
        state_new[:, 2] = regime
        d = None if tangent == "none" else self._continuum_tangent(s, X, regime)
        return Update(s, state_new, d, status)

    def __repr__(self) -> str:
        return "Thesis" + super().__repr__() + f"[substeps={self.substeps}]"
