"""Active sets to try for the reduced mp-QP: at a parameter whose optimiser is known (the
tight rows and their multipliers, :func:`candidate_sets`), and across a facet of a known
region (the active-set change that facet predicts, :func:`predicted_sets`). Kept apart from
the exploration of :mod:`._explore` because it is the combinatorics of one point or one facet:
it proposes sets, the exploration builds and keeps their regions."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import scipy.optimize

from oculomotor.control.mpqp._reduce import Law, Reduced
from oculomotor.control.polytope import Counter


def candidate_sets(
    red: Reduced,
    theta: np.ndarray,
    w: np.ndarray,
    rng: np.random.Generator,
    counter: Counter,
    events: dict[str, int],
) -> Iterator[tuple[int, ...]]:
    """Active sets to try at ``theta`` given the optimiser ``w``: linearly independent
    subsets of the tight rows carrying nonnegative multipliers, each once, for tighter
    activity tolerances first. Degenerate points are counted in ``events``."""
    ub = red.b + red.S @ theta
    slack = ub - red.A @ w
    grad = red.H @ w + red.c + red.Cp @ theta
    gscale = 1.0 + float(np.max(np.abs(grad), initial=0.0))
    seen: set[tuple[int, ...]] = set()
    for tol_act in (1e-10, 1e-8, 1e-6):
        J = np.flatnonzero(slack <= tol_act * (1.0 + np.abs(ub)))
        if J.size == 0:
            K: tuple[int, ...] = ()
            if K not in seen:
                seen.add(K)
                yield K
            continue
        AJ = red.A[J]
        lam, _ = scipy.optimize.nnls(AJ.T, -grad)
        K = tuple(int(j) for j in J[lam > 1e-11 * gscale])
        if len(K) < J.size:
            rank = np.linalg.matrix_rank(AJ, tol=1e-9)
            events["primal_degenerate" if rank < J.size else "weakly_active"] += 1
        if K not in seen:
            seen.add(K)
            yield K
        # tight rows with a zero multiplier may belong to the region beyond: add the
        # independent ones, tightest first
        ext = extend(red, K, J[np.argsort(slack[J])])
        if ext not in seen:
            seen.add(ext)
            yield ext
        for K in _other_vertices(red, J, grad, gscale, rng, counter):
            if K not in seen:
                seen.add(K)
                yield K


def _other_vertices(
    red: Reduced,
    J: np.ndarray,
    grad: np.ndarray,
    gscale: float,
    rng: np.random.Generator,
    counter: Counter,
) -> Iterator[tuple[int, ...]]:
    """Supports of other vertices of ``{lambda >= 0 : A_J' lambda = -grad}``, from two LPs
    with random objectives (their equality residual is paid for, so a failed LP yields
    nothing)."""
    AJ = red.A[J]
    for _ in range(2):
        nj = J.size
        cost = np.concatenate([rng.uniform(0.1, 1.0, nj), 1e3 * np.ones(2 * red.nw)])
        Aeq = np.hstack([AJ.T, np.eye(red.nw), -np.eye(red.nw)])
        res = counter.lp(cost, None, None, [(0, None)] * (nj + 2 * red.nw), Aeq, -grad)
        if res.status != 0:
            continue
        yield tuple(int(j) for j in J[res.x[:nj] > 1e-11 * gscale])


def extend(red: Reduced, K: tuple[int, ...], rows: np.ndarray) -> tuple[int, ...]:
    """``K`` plus the rows of ``rows`` (in order) that keep it linearly independent."""
    A = red.A
    basis = list(K)
    for j in rows:
        if j in basis or len(basis) >= red.nw:
            continue
        M = A[[*basis, int(j)]]
        s = np.linalg.svd(M, compute_uv=False)
        if s[-1] > 1e-9 * s[0]:
            basis.append(int(j))
    return tuple(sorted(basis))


def predicted_sets(red: Reduced, law: Law, src: int, xc: np.ndarray) -> list[tuple[int, ...]] | str:
    """The active sets beyond the facet of reduced row ``src`` (``src >= red.m``: the
    multiplier of ``K[src - m]``) of the region of ``law``, ``xc`` on that facet. A vanishing
    multiplier: its row leaves; a primal row reaching its bound: it joins, and if the active
    rows cannot take it as they are, the row that the dual ratio test at ``xc`` designates
    leaves (the pivot of the simplex method; the three first in the test are proposed). When
    no row can leave (the dual ray is unbounded), the parameters beyond are infeasible:
    returns "infeasible" (a hint, for the caller to confirm)."""
    K = law.K
    cands: list[tuple[int, ...]] = []
    if src >= red.m:
        cands.append(tuple(k for j, k in enumerate(K) if j != src - red.m))
    elif not K:
        cands.append((src,))
    else:
        AK = red.A[list(K)]
        a = red.A[src]
        alpha = np.linalg.solve(AK @ AK.T, AK @ a)  # A_K' alpha = a, least squares
        if len(K) < red.nw and np.linalg.norm(AK.T @ alpha - a) > 1e-9:
            cands.append(tuple(sorted((*K, src))))
        lam = law.Lam[:, : red.d] @ xc + law.Lam[:, red.d]
        pos = np.flatnonzero(alpha > 1e-9)
        ratio = np.maximum(lam[pos], 0.0) / alpha[pos]
        for j in pos[np.argsort(ratio, kind="stable")][:3]:
            cands.append(tuple(sorted((*(k for i, k in enumerate(K) if i != j), src))))
        if not cands:
            return "infeasible"
    return cands
