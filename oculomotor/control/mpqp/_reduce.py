"""The reduced, scaled mp-QP the explorer of :mod:`oculomotor.control.mpqp` works on.

Starting from ``min 1/2 z'Hz + (c + Cp p)'z  s.t.  A z <= b + S p,  Aeq z = beq + Seq p``:

1. the parameter is scaled to the unit box, ``p = pc + D theta`` with ``theta in [-1, 1]^d``;
2. equalities are eliminated, ``z = T w + Z0 theta + z0`` with ``T`` an orthonormal basis of
   ``null(Aeq)`` (dependent equality rows are checked for consistency);
3. rows that no longer involve ``w`` move to the parameter domain ``{theta : P theta <= q}``;
4. the remaining rows are scaled to unit norm in ``w``.

It also holds the pointwise QP solves (qpOASES, built by
:class:`oculomotor.control.problems.DenseQP`) and the KKT algebra that turns an active set into
affine laws ``w(theta)``, ``lambda(theta)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from oculomotor.control.polytope import Counter, normalise
from oculomotor.control.problems import DenseQP

#: Relative rounding error assumed for the values of a region's inequalities.
NOISE = 1e-14


@dataclass
class Law:
    """Affine laws of one active set ``K`` (indices of reduced rows).

    W : (nw, d+1) with ``w(theta) = W[:, :d] theta + W[:, d]``; Lam : (|K|, d+1) likewise for
    the multipliers of the (unit-norm) rows ``K``; sigma_min : smallest singular value of A_K.
    """

    K: tuple[int, ...]
    W: np.ndarray
    Lam: np.ndarray
    sigma_min: float


def _eliminate(
    Aeq: np.ndarray, beq: np.ndarray, Seq: np.ndarray, nz: int, d: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """``z = T w + Z0 theta + z0`` satisfying the (scaled) equalities for every ``w``:
    ``T`` (nz, nw) an orthonormal basis of ``null(Aeq)``. Dependent equality rows must
    agree: on the parameter (else the feasible parameters are lower dimensional, refused)
    and on the constant (else nothing is feasible: the last value, True)."""
    if Aeq.shape[0] == 0:
        return np.eye(nz), np.zeros((nz, d)), np.zeros(nz), False
    U, sv, Vt = np.linalg.svd(Aeq)
    r = int(np.sum(sv > 1e-10 * max(1.0, sv[0] if sv.size else 0.0)))
    U1, U2 = U[:, :r], U[:, r:]
    V1, V2 = Vt[:r].T, Vt[r:].T
    if U2.shape[1] and np.max(np.abs(U2.T @ Seq), initial=0.0) > 1e-9:
        raise ValueError(
            "dependent equality rows constrain the parameter: the feasible parameter "
            "set is lower dimensional"
        )
    inconsistent = bool(U2.shape[1] and np.max(np.abs(U2.T @ beq), initial=0.0) > 1e-9)
    pinv = V1 / sv[:r][None, :] @ U1.T
    return V2, pinv @ Seq, pinv @ beq, inconsistent


class Reduced:
    """See the module docstring. Attributes in theta-space; shapes in the comments."""

    def __init__(
        self,
        H: np.ndarray,
        c: np.ndarray,
        Cp: np.ndarray,
        A: np.ndarray,
        b: np.ndarray,
        S: np.ndarray,
        Aeq: np.ndarray,
        beq: np.ndarray,
        Seq: np.ndarray,
        param_A: np.ndarray,
        param_b: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ):
        d = lower.size
        self.d = d
        self.nz = H.shape[0]
        self.pc = (upper + lower) / 2.0  # (d,)
        self.D = (upper - lower) / 2.0  # (d,)
        pc, D = self.pc, self.D
        # 1. scale the parameter
        b = b + S @ pc
        S = S * D[None, :]
        c = c + Cp @ pc
        Cp = Cp * D[None, :]
        beq = beq + Seq @ pc
        Seq = Seq * D[None, :]
        pb = param_b - param_A @ pc
        pA = param_A * D[None, :]
        self.empty = False  # True when no parameter is feasible at all
        # 2. eliminate equalities
        T, Z0, z0, inconsistent = _eliminate(Aeq, beq, Seq, self.nz, d)
        self.empty = self.empty or inconsistent
        self.T, self.Z0, self.z0 = T, Z0, z0  # (nz, nw), (nz, d), (nz,)
        self._objective(H, c, Cp)
        # 3. rows without w go to the domain; 4. unit rows
        pA, pb = self._unit_rows(A @ T, b - A @ z0, S - A @ Z0, A, pA, pb)
        self._domain(pA, pb)
        self._solver: DenseQP | None = None
        self._ln_solver: DenseQP | None = None

    def _objective(self, H: np.ndarray, c: np.ndarray, Cp: np.ndarray) -> None:
        """The objective in ``w``: ``H`` (nw, nw), ``c`` (nw,), ``Cp`` (nw, d); ``H`` must be
        positive definite (an LP must come regularised)."""
        T, Z0, z0 = self.T, self.Z0, self.z0
        Hw = T.T @ H @ T
        self.H = (Hw + Hw.T) / 2.0  # (nw, nw)
        self.c = T.T @ (H @ z0 + c)  # (nw,)
        self.Cp = T.T @ (H @ Z0 + Cp)  # (nw, d)
        self.nw = T.shape[1]
        if self.nw:
            try:
                np.linalg.cholesky(self.H)
            except np.linalg.LinAlgError:
                raise ValueError(
                    "H must be positive definite (on the null space of Aeq); regularise an LP "
                    "with from_lp_matrices(M, eps > 0)"
                ) from None

    def _unit_rows(
        self,
        Aw: np.ndarray,
        bw: np.ndarray,
        Sw: np.ndarray,
        A: np.ndarray,
        pA: np.ndarray,
        pb: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The inequalities ``Aw w <= bw + Sw theta`` (``A``: the same rows in ``z``) as unit
        rows in ``w`` (``self.A``, ``b``, ``S``, ``rows``, ``row_norm``); rows without ``w``
        are added to the parameter rows ``pA theta <= pb``, which are returned."""
        an = np.linalg.norm(A, axis=1) if A.size else np.zeros(A.shape[0])
        wn = np.linalg.norm(Aw, axis=1) if Aw.size else np.zeros(A.shape[0])
        ponly = wn <= 1e-12 * (1.0 + an)
        pA = np.vstack([pA, -Sw[ponly]])
        pb = np.concatenate([pb, bw[ponly]])
        idx = np.flatnonzero(~ponly)
        self.rows = idx  # (m,) row of the standard form of each reduced row
        self.row_norm = wn[idx]  # (m,)
        self.A = Aw[idx] / wn[idx, None]  # (m, nw)
        self.b = bw[idx] / wn[idx]  # (m,)
        self.S = Sw[idx] / wn[idx, None]  # (m, d)
        self.m = idx.size
        self._abs_A = np.abs(self.A)
        self._abs_S = np.abs(self.S).sum(axis=1)
        return pA, pb

    def _domain(self, pA: np.ndarray, pb: np.ndarray) -> None:
        """The parameter domain ``{P theta <= q}``: the unit box first, then the parameter rows
        as unit rows, those implied by the box dropped (inconsistent rows: ``empty``)."""
        d = self.d
        PA, Pb, _, ok = normalise(pA, pb)
        if not ok:
            self.empty = True
        box = np.vstack([np.eye(d), -np.eye(d)])
        keep = np.abs(PA).sum(axis=1) > Pb + 1e-12  # drop rows implied by the box
        self.P = np.vstack([box, PA[keep]])  # (k, d) unit rows, box first
        self.q = np.concatenate([np.ones(2 * d), Pb[keep]])  # (k,)

    # ---------------------------------------------------------------- pointwise solves
    def in_domain(self, theta: np.ndarray, tol: float = 0.0) -> bool:
        return bool(np.all(self.P @ theta <= self.q + tol))

    def solve_point(
        self, theta: np.ndarray, counter: Counter, classify: bool = True
    ) -> tuple[str, np.ndarray]:
        """``("optimal", w)``, ``("infeasible", nan)`` or ``("failed", nan)`` at ``theta``;
        without ``classify``, ``("unknown", nan)`` instead of the last two (no phase-1 LP)."""
        counter.qps += 1
        g = self.c + self.Cp @ theta
        if self.m == 0:
            return "optimal", -np.linalg.solve(self.H, g)
        if self._solver is None:
            self._solver = DenseQP("mpqp_point", self.nw, self.m)
        ub = self.b + self.S @ theta
        w = self._solver.solve(self.H, g, self.A, ub)
        if w is not None and np.all(self.A @ w <= ub + 1e-7 * (1.0 + np.abs(ub))):
            return "optimal", w
        if not classify:
            return "unknown", np.full(self.nw, np.nan)
        # tell infeasible from failed with a phase-1 LP
        return ("failed" if self.feasible(theta, counter) else "infeasible"), np.full(
            self.nw, np.nan
        )

    def solve_point_least_norm(
        self, theta: np.ndarray, counter: Counter
    ) -> tuple[bool, np.ndarray]:
        """``argmin 1/2 w'Hw`` over the optimisers of the LP ``min (c + Cp theta)'w``: the
        optimiser of an epsilon-regularised LP for eps below its exact-regularisation
        threshold, computed without the ill-conditioning of a tiny eps (HiGHS, then qpOASES
        on a well-scaled QP)."""
        if self.m == 0 or self.nw == 0:
            return False, np.zeros(self.nw)
        g = self.c + self.Cp @ theta
        ub = self.b + self.S @ theta
        res = counter.lp(g, self.A, ub, [(None, None)] * self.nw)
        gn = float(np.linalg.norm(g))
        if res.status != 0 or gn == 0.0:
            return False, np.zeros(self.nw)
        counter.qps += 1
        if self._ln_solver is None:
            self._ln_solver = DenseQP("mpqp_least_norm", self.nw, self.m + 1)
        a = np.vstack([self.A, g / gn])
        uba = np.concatenate([ub, [res.fun / gn + 1e-12 * (1.0 + abs(res.fun / gn))]])
        w = self._ln_solver.solve(self.H / np.linalg.norm(self.H, 2), np.zeros(self.nw), a, uba)
        if w is None:
            return False, np.zeros(self.nw)
        return True, w

    def feasible(self, theta: np.ndarray, counter: Counter) -> bool:
        if self.m == 0:
            return True
        cost = np.zeros(self.nw + 1)
        cost[-1] = -1.0
        Aub = np.hstack([self.A, np.ones((self.m, 1))])
        res = counter.lp(cost, Aub, self.b + self.S @ theta, [(None, None)] * self.nw + [(None, 1)])
        return bool(res.status == 0 and res.x[-1] >= -1e-9)

    def max_step(self, x: np.ndarray, n: np.ndarray, counter: Counter) -> float:
        """Largest ``t in [0, 1]`` with ``x + t n`` feasible (in the domain too); -1 if none."""
        nw = self.nw
        cost = np.zeros(nw + 1)
        cost[-1] = -1.0
        Aub = np.vstack(
            [
                np.hstack([self.A, -(self.S @ n)[:, None]]),
                np.hstack([np.zeros((self.P.shape[0], nw)), (self.P @ n)[:, None]]),
            ]
        )
        bub = np.concatenate([self.b + self.S @ x, self.q - self.P @ x])
        res = counter.lp(cost, Aub, bub, [(None, None)] * nw + [(0.0, 1.0)])
        return float(res.x[-1]) if res.status == 0 else -1.0

    def interior_point(self, counter: Counter) -> tuple[np.ndarray, float]:
        """A parameter deep inside the feasible set: ``max s`` with every row slack by ``s``."""
        nw, d = self.nw, self.d
        cost = np.zeros(nw + d + 1)
        cost[-1] = -1.0
        k = self.P.shape[0]
        Aub = np.vstack(
            [
                np.hstack([self.A, -self.S, np.ones((self.m, 1))]),
                np.hstack([np.zeros((k, nw)), self.P, np.ones((k, 1))]),
            ]
        )
        bub = np.concatenate([self.b, self.q])
        res = counter.lp(cost, Aub, bub, [(None, None)] * (nw + d) + [(None, 1.0)])
        if res.status != 0:
            return np.zeros(d), -np.inf
        return np.asarray(res.x[nw : nw + d]), float(res.x[-1])

    # ---------------------------------------------------------------- KKT algebra
    def law(self, K: tuple[int, ...]) -> Law | None:
        """Affine ``w`` and ``lambda`` of the equality-constrained QP with rows ``K`` active
        (null-space method); None when ``A_K`` is rank deficient."""
        d, nw = self.d, self.nw
        lin = np.hstack([self.Cp, self.c[:, None]])  # gradient offset, (nw, d+1)
        k = len(K)
        if k == 0:
            W = -np.linalg.solve(self.H, lin) if nw else np.zeros((0, d + 1))
            return Law(K, W, np.zeros((0, d + 1)), np.inf)
        if k > nw:
            return None
        AK = self.A[list(K)]
        Q, R = np.linalg.qr(AK.T, mode="complete")
        R1 = R[:k]
        diag = np.abs(np.diag(R1))
        smin = float(np.min(diag))
        if smin <= 1e-9 * max(1.0, float(np.max(diag))):
            return None
        Q1, Q2 = Q[:, :k], Q[:, k:]
        rhs = np.hstack([self.S[list(K)], self.b[list(K), None]])  # A_K w = rhs
        y1 = np.linalg.solve(R1.T, rhs)
        W = Q1 @ y1
        if nw > k:
            H2 = Q2.T @ self.H @ Q2
            y2 = -np.linalg.solve(H2, Q2.T @ (self.H @ W + lin))
            W = W + Q2 @ y2
        Lam = -np.linalg.solve(R1, Q1.T @ (self.H @ W + lin))
        return Law(tuple(K), W, Lam, smin)

    def region_rows(self, law: Law) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """Rows ``coef theta <= rhs`` of the critical region of ``law`` (not normalised):
        inactive rows stay feasible, multipliers stay nonnegative, then the domain.

        Returns ``(coef, rhs, origin, ok)``; ``origin`` is the reduced row index for primal
        rows, ``m + j`` for the multiplier of ``K[j]``, ``-1`` for the domain. Rows constant
        in theta (e.g. a duplicate of an active row) are dropped; ``ok`` is False if one of
        them fails, i.e. the region is empty.
        """
        d = self.d
        W = law.W
        mask = np.ones(self.m, dtype=bool)
        mask[list(law.K)] = False
        inact = np.flatnonzero(mask)
        AW = self.A @ W
        pc = (AW[:, :d] - self.S)[mask]
        pr = (self.b - AW[:, d])[mask]
        p_scale = (1.0 + self._abs_S + np.abs(AW[:, :d]).sum(axis=1))[mask]
        dc = -law.Lam[:, :d]
        dr = law.Lam[:, d]
        hn = float(np.linalg.norm(self.H, 2)) if self.nw else 0.0
        d_scale = np.full(
            len(law.K),
            (hn * (np.abs(W[:, :d]).sum() + 1.0) + np.abs(self.Cp).sum() + 1e-300)
            / max(law.sigma_min, 1e-12),
        )
        # Rounding: each inequality is relaxed by the error its value carries (about
        # NOISE times the terms it is computed from). A region then extends over the
        # parameters where its KKT conditions hold to within rounding, rather than stopping
        # at a boundary row whose gradient is so small (e.g. a multiplier identically zero
        # up to rounding) that its position is decided by rounding alone, which would leave
        # gaps that no computed region covers.
        p_noise = NOISE * (p_scale + (np.abs(self.b) + self._abs_A @ np.abs(W[:, d]))[mask])
        d_noise = np.full(
            len(law.K),
            NOISE
            * (np.abs(self.c).sum() + hn * np.abs(W[:, d]).sum() + np.abs(self.Cp).sum())
            / max(law.sigma_min, 1e-12),
        )
        coef = np.vstack([pc, dc, self.P])
        rhs = np.concatenate([pr + p_noise, dr + d_noise, self.q])
        scale = np.concatenate([p_scale, d_scale, np.ones(self.P.shape[0])])
        origin = np.concatenate(
            [inact, self.m + np.arange(len(law.K)), -np.ones(self.P.shape[0], dtype=int)]
        )
        norms = np.abs(coef).sum(axis=1)
        const = norms <= 1e-10 * scale
        ok = bool(np.all(rhs[const] >= -1e-9 * scale[const]))
        keep = ~const
        return coef[keep], rhs[keep], origin[keep], ok

    def z_affine(self, law: Law) -> tuple[np.ndarray, np.ndarray]:
        """``z(theta) = Fz theta + fz`` from the law: (nz, d), (nz,)."""
        d = self.d
        Fz = self.T @ law.W[:, :d] + self.Z0
        fz = self.T @ law.W[:, d] + self.z0
        return Fz, fz
