"""Sampling a parametric LP's feasible parameter set, independently of the explicit laws.

Hit-and-run in the lifted polytope ``{(z, p) : the LP's rows and bounds hold, p in a box}``,
projected on ``p``: every sample is feasible by construction (a certificate ``z`` comes with
it), and no LP solve is needed per sample. Equality rows are handled in their null space.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.optimize

from oculomotor.control.problems import ParametricLP


def lifted(lp: ParametricLP, lower: np.ndarray, upper: np.ndarray):
    """``(A, b, Aeq, beq)`` of the lifted polytope in ``w = (z, p)``."""
    M = lp.matrices()
    nz, d = M.Gz.shape[1], M.Gp.shape[1]
    G = np.hstack([M.Gz, M.Gp])
    eq = M.lbg == M.ubg
    up = np.isfinite(M.ubg) & ~eq
    dn = np.isfinite(M.lbg) & ~eq
    rows = [G[up], -G[dn]]
    rhs = [M.ubg[up] - M.g0[up], M.g0[dn] - M.lbg[dn]]
    I = np.eye(nz + d)
    lo = np.concatenate([M.lbx, lower])
    hi = np.concatenate([M.ubx, upper])
    fix = lo == hi
    rows += [I[np.isfinite(hi) & ~fix], -I[np.isfinite(lo) & ~fix]]
    rhs += [hi[np.isfinite(hi) & ~fix], -lo[np.isfinite(lo) & ~fix]]
    Aeq = np.vstack([G[eq], I[fix]])
    beq = np.concatenate([M.lbg[eq] - M.g0[eq], lo[fix]])
    return np.vstack(rows), np.concatenate(rhs), Aeq, beq


def sample_feasible(
    lp: ParametricLP,
    lower: np.ndarray,
    upper: np.ndarray,
    n: int,
    rng: np.random.Generator,
    *,
    n_vertices: int = 150,
    steps: int = 3,
) -> np.ndarray:
    """``n`` feasible parameters (n, d) spread over the feasible set within the box.

    Points of the lifted polytope: random convex combinations (sparse Dirichlet weights, so
    many land near faces, edges and vertices) of its Chebyshev centre and of vertices found by
    LPs with random objectives on ``p``, then ``steps`` hit-and-run moves each. Convexity makes
    every point feasible; no explicit-law machinery is involved.
    """
    A, b, Aeq, beq = lifted(lp, lower, upper)
    nw = A.shape[1]
    d = lower.size
    if Aeq.shape[0]:
        w0 = np.linalg.lstsq(Aeq, beq, rcond=None)[0]
        N = scipy.linalg.null_space(Aeq)
    else:
        w0, N = np.zeros(nw), np.eye(nw)
    An = A @ N
    bn = b - A @ w0
    nrm = np.linalg.norm(An, axis=1)
    keep = nrm > 1e-12
    An, bn, nrm = An[keep], bn[keep], nrm[keep]
    k = N.shape[1]
    c = np.zeros(k + 1)
    c[-1] = -1.0
    res = scipy.optimize.linprog(
        c,
        A_ub=np.hstack([An, nrm[:, None]]),
        b_ub=bn,
        bounds=[(None, None)] * k + [(0.0, 1.0)],
        method="highs",
    )
    assert res.status == 0 and res.x[-1] > 1e-9, "the feasible set has no interior"
    centre = res.x[:k]
    Pp = N[nw - d :]  # p = w0[-d:] + Pp y
    scale = np.maximum(upper - lower, 1e-12)
    verts = [centre]
    for _ in range(n_vertices):
        direction = rng.normal(size=d) / scale
        r = scipy.optimize.linprog(
            -(direction @ Pp),
            A_ub=An,
            b_ub=bn,
            bounds=[(None, None)] * k,
            method="highs",
        )
        if r.status == 0:
            verts.append(r.x)
    V = np.array(verts)
    out = np.empty((n, d))
    for i in range(n):
        pick = rng.choice(len(V), size=3, replace=False)
        wts = rng.dirichlet(np.full(3, 0.3))
        y = wts @ V[pick]
        y = 0.9999 * y + 0.0001 * centre  # strictly inside: hit-and-run needs interior
        for _ in range(steps):
            u = rng.normal(size=k)
            u /= np.linalg.norm(u)
            s_ = bn - An @ y
            a_ = An @ u
            with np.errstate(divide="ignore"):
                t = s_ / a_
            tmax = np.min(t[a_ > 1e-14], initial=0.0)
            tmin = np.max(t[a_ < -1e-14], initial=0.0)
            y = y + rng.uniform(max(tmin, -1.0), min(tmax, 1.0)) * u
        out[i] = w0[nw - d :] + Pp @ y
    return out
