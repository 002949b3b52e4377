"""Multi-parametric QP (and epsilon-regularised LP): the explicit, piecewise-affine optimiser.

The problem, in the standard form :class:`StandardQP`::

    min_z 1/2 z'Hz + (c + Cp p)'z   s.t.   A z <= b + S p,   Aeq z = beq + Seq p,
                                           param_A p <= param_b   (rows without z)

with ``H`` positive definite (on the null space of ``Aeq``). Its optimiser ``z*(p)`` is unique,
continuous and piecewise affine over polyhedral *critical regions* (Bemporad et al. 2002);
:func:`solve_mpqp` computes them over a box of parameters.

Method (geometric exploration, after Tøndel, Johansen & Bemporad 2003 and Spjøtvold et al.)
-----------------------------------------------------------------------------------------
Everything runs in a parameter scaled to the unit box, with equalities eliminated and the
parameters nothing depends on left out (the partition is a cylinder along them: each region
gets their box rows back). Every LP goes straight to HiGHS (``highspy``, one reused instance).

1. An interior feasible parameter (one LP) seeds the exploration.
2. At a parameter ``p`` the QP is solved (qpOASES via CasADi). The *tight* rows ``J`` may be
   linearly dependent (primal degeneracy, LICQ fails) or carry zero multipliers (dual
   degeneracy / weakly active rows), so the active set is not read off the solution.
   Candidates ``K``, all linearly independent subsets of ``J`` with nonnegative multipliers,
   are tried in turn: the passive set of an NNLS on the stationarity condition
   (``A_J' lam = -grad``, ``lam >= 0``); that set extended by the tight rows that keep it
   independent (a weakly active row may belong to the region on the far side); other vertices
   of the multiplier polyhedron (LPs with random costs); each for three tight-row tolerances.
   The first whose region holds ``p`` wins. A candidate whose region rows exclude ``p`` (by
   more than ``1e-7``) is not built there (it cannot win; if it is a region at all, the
   exploration meets it where it is), and active sets found to have no full-dimensional
   region are remembered. If no candidate holds ``p``, the point is solved again as the
   least-norm optimiser of the LP ``min (c + Cp p)'z`` (HiGHS, then a well-scaled QP): for an
   epsilon-regularised LP with a tiny eps this is the regularised optimiser, which a QP solver
   cannot resolve directly (its gradient differences are of order eps).
3. For ``K`` the KKT system gives ``z(p)``, ``lam(p)`` affine (null-space method, which stays
   accurate for ``H = eps I``). The critical region is ``{p : inactive rows hold, lam >= 0,
   p in the domain}``, each inequality relaxed by its rounding error (``1e-14`` of the terms
   it is computed from: without it, a multiplier identically zero up to rounding, whose
   tiny gradient puts its boundary anywhere, leaves gaps that no computed region covers);
   rows constant in ``p`` (e.g. duplicates of active rows) are dropped, rows implied by the
   box dropped. A region whose Chebyshev ball (one LP, on the rows nearest a point of the
   region, grown until the ball crosses none) is smaller than ``1e-8`` (of the unit box) is
   lower dimensional and discarded; another ``K`` is tried. Otherwise one Qhull halfspace
   intersection from the Chebyshev centre gives the irredundant rows and the vertices
   (checked: every vertex satisfies every row and lies on ``d`` of them; LPs as a fallback).
   Each facet's vertices give its centre (their mean, in its relative interior) and a
   radius (the in-plane ball there, a lower bound of the Chebyshev radius; an LP only when
   that bound is below ``1e-7``). Every kept region is a certificate in itself (its KKT
   conditions hold on all of it, up to rounding), so a wrong guess can only cost time,
   never a wrong law.
4. Exactness of coverage does not rely on the facet-to-facet property. Each facet not on the
   domain boundary is kept as a list of *pieces* (polytopes in the facet plane) not yet known
   to be covered. For a piece: step a small distance (``1e-5`` of the unit box, smaller when
   that misses) across it from its centre; take the region found there: an already known one
   (point location through bounding boxes), else the neighbour that the active-set change of
   the facet predicts (a vanishing multiplier leaves; a primal row joins, with the row the
   dual ratio test designates leaving if need be; no QP needed when it holds the point), else
   a new one from step 2-3. Subtract it from the piece (vertex test, then the set difference
   as disjoint sub-pieces) and queue what is left. A step that lands in an infeasible
   parameter (no row can leave in the ratio test, or the QP fails) triggers an LP for how far
   feasibility reaches across: zero means the piece is on the boundary of the feasible set
   (then, by convexity, all of it is). When a step finds nothing usable it is retried with
   smaller steps and lateral jitter, aimed at the widest gap the region found leaves, and
   at last the known regions touching the piece itself are tried.
   When every piece is resolved (``stats["complete"]``), the union of the regions has no
   full-dimensional hole: its boundary inside the domain lies on the boundary of the
   feasible set, up to pieces narrower than ``1e-7`` of the unit box and gaps thinner than
   ``1e-7`` between a facet and the region beyond it (counted as
   ``events["gaps_within_tolerance"]``). Pieces that could not be resolved (also pieces
   split 64 times) are counted in ``events["unresolved_pieces"]`` and make ``complete``
   False.
5. Optionally, a sampling check explores from any sampled feasible parameter left uncovered
   (``sample_check`` samples; counted in ``stats["events"]["found_by_sampling"]``).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oculomotor.control.mpqp._explore import Explorer
from oculomotor.control.mpqp._reduce import Reduced
from oculomotor.control.problems import LPMatrices


def _f64(x: Any, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(shape)
    return a.copy()


@dataclass(frozen=True)
class StandardQP:
    """``min 1/2 z'Hz + (c + Cp p)'z s.t. A z <= b + S p, Aeq z = beq + Seq p``, parameter
    constraints ``param_A p <= param_b``.

    H : (nz, nz) symmetric positive definite (on ``null(Aeq)``), c : (nz,), A : (m, nz),
    b : (m,), S : (m, d), Aeq : (meq, nz), beq : (meq,), Seq : (meq, d), Cp : (nz, d),
    param_A : (k, d), param_b : (k,). Omitted equalities / ``Cp`` / parameter rows are empty
    or zero. ``d`` is taken from ``S`` (or ``Seq``, ``Cp``, ``param_A``).
    """

    H: np.ndarray
    c: np.ndarray
    A: np.ndarray
    b: np.ndarray
    S: np.ndarray
    Aeq: np.ndarray | None = None
    beq: np.ndarray | None = None
    Seq: np.ndarray | None = None
    Cp: np.ndarray | None = None
    param_A: np.ndarray | None = None  # noqa: N815 (matrix naming)
    param_b: np.ndarray | None = None

    def __post_init__(self) -> None:
        H = np.atleast_2d(np.asarray(self.H, dtype=float))
        nz = H.shape[0]
        if H.shape != (nz, nz):
            raise ValueError(f"H must be square, got {H.shape}")
        S = np.asarray(self.S, dtype=float)
        d = S.shape[1] if S.ndim == 2 else None
        for other in (self.Seq, self.Cp, self.param_A):
            if d is None and other is not None and np.ndim(other) == 2:
                d = int(np.shape(other)[1])
        if d is None:
            raise ValueError("cannot tell the number of parameters: give S with shape (m, d)")
        m = int(np.size(self.b))
        meq = 0 if self.Aeq is None else int(np.shape(self.Aeq)[0])
        k = 0 if self.param_A is None else int(np.shape(self.param_A)[0])
        set_ = object.__setattr__
        set_(self, "H", (H + H.T) / 2.0)
        set_(self, "c", _f64(self.c, (nz,)))
        set_(self, "A", _f64(self.A, (m, nz)))
        set_(self, "b", _f64(self.b, (m,)))
        set_(self, "S", _f64(S, (m, d)))
        set_(self, "Aeq", _f64(np.zeros((0, nz)) if self.Aeq is None else self.Aeq, (meq, nz)))
        set_(self, "beq", _f64(np.zeros(0) if self.beq is None else self.beq, (meq,)))
        set_(self, "Seq", _f64(np.zeros((meq, d)) if self.Seq is None else self.Seq, (meq, d)))
        set_(self, "Cp", _f64(np.zeros((nz, d)) if self.Cp is None else self.Cp, (nz, d)))
        set_(
            self,
            "param_A",
            _f64(np.zeros((0, d)) if self.param_A is None else self.param_A, (k, d)),
        )
        set_(self, "param_b", _f64(np.zeros(0) if self.param_b is None else self.param_b, (k,)))

    @property
    def n_vars(self) -> int:
        return int(self.H.shape[0])

    @property
    def n_params(self) -> int:
        return int(self.S.shape[1])

    def objective(self, z: np.ndarray, p: np.ndarray) -> float:
        return float(0.5 * z @ self.H @ z + (self.c + self.Cp @ p) @ z)


def from_lp_matrices(M: LPMatrices, eps: float) -> StandardQP:
    """The epsilon-regularised LP ``min c'z + eps/2 ||z||^2`` over the rows of ``M``.

    Rows with both bounds become two inequalities, equal bounds an equality, infinite bounds
    no row; rows without ``z`` go to ``param_A p <= param_b``; the cost term ``d'p`` does not
    affect the optimiser and is dropped.

    Why it is the LP's solution. Let ``z_e`` be the regularised optimiser and ``z_0`` any LP
    optimiser. Optimality of each gives ``c'z_0 <= c'z_e`` and
    ``c'z_e + eps/2 ||z_e||^2 <= c'z_0 + eps/2 ||z_0||^2``, so
    ``0 <= c'z_e - c'z_0 <= eps/2 (||z_0||^2 - ||z_e||^2) <= eps/2 ||z_0||^2``: the LP cost of
    ``z_e`` is within ``eps/2 ||z_0||^2`` of the optimum, for any ``eps > 0``. Moreover
    (Mangasarian and Meyer 1979) there is an ``eps_bar > 0`` below which ``z_e`` *is* an LP
    optimiser, namely the one of least Euclidean norm: the regularisation then only chooses,
    uniquely and continuously in ``p``, among the LP's optimisers (which is what makes the
    explicit law a single-valued piecewise-affine function).
    """
    if eps <= 0.0:
        raise ValueError("eps must be positive")
    nz = M.c.size
    out = _Rows()
    out.add_constraints(M)
    out.add_bounds(M)
    return out.standard_qp(eps * np.eye(nz), M.c.copy(), nz, M.Gp.shape[1])


@dataclass
class _Rows:
    """The rows of a :class:`StandardQP` gathered from an LP of the problems layer, in order:
    inequalities ``a z <= rhs + s p``, equalities ``a z = rhs + s p``, parameter rows
    ``pa p <= pb``."""

    rows: list[np.ndarray] = field(default_factory=list)
    rhs: list[float] = field(default_factory=list)
    S: list[np.ndarray] = field(default_factory=list)
    eq: list[np.ndarray] = field(default_factory=list)
    eq_rhs: list[float] = field(default_factory=list)
    eq_S: list[np.ndarray] = field(default_factory=list)  # noqa: N815 (matrix naming)
    pa: list[np.ndarray] = field(default_factory=list)
    pb: list[float] = field(default_factory=list)

    def add_constraints(self, M: LPMatrices) -> None:
        """The rows ``lbg <= Gz z + Gp p + g0 <= ubg``: rows without ``z`` bound the
        parameter, equal bounds give an equality, each finite bound an inequality."""
        for i in range(M.Gz.shape[0]):
            gz, gp, g0, lo, hi = M.Gz[i], M.Gp[i], M.g0[i], M.lbg[i], M.ubg[i]
            if not np.any(gz != 0.0):
                if np.isfinite(hi):
                    self.pa.append(gp)
                    self.pb.append(hi - g0)
                if np.isfinite(lo):
                    self.pa.append(-gp)
                    self.pb.append(g0 - lo)
                continue
            if lo == hi:
                self.eq.append(gz)
                self.eq_rhs.append(lo - g0)
                self.eq_S.append(-gp)
                continue
            if np.isfinite(hi):
                self.rows.append(gz)
                self.rhs.append(hi - g0)
                self.S.append(-gp)
            if np.isfinite(lo):
                self.rows.append(-gz)
                self.rhs.append(g0 - lo)
                self.S.append(gp)

    def add_bounds(self, M: LPMatrices) -> None:
        """The bounds ``lbx <= z <= ubx``: equal bounds fix a variable, each finite bound an
        inequality (independent of the parameter)."""
        nz = M.c.size
        eye = np.eye(nz)
        zero = np.zeros(M.Gp.shape[1])
        for j in range(nz):
            lo, hi = M.lbx[j], M.ubx[j]
            if lo == hi:
                self.eq.append(eye[j])
                self.eq_rhs.append(lo)
                self.eq_S.append(zero)
                continue
            if np.isfinite(hi):
                self.rows.append(eye[j])
                self.rhs.append(hi)
                self.S.append(zero)
            if np.isfinite(lo):
                self.rows.append(-eye[j])
                self.rhs.append(-lo)
                self.S.append(zero)

    def standard_qp(self, H: np.ndarray, c: np.ndarray, nz: int, d: int) -> StandardQP:
        """The problem with objective ``H``, ``c`` over these rows (``nz`` variables, ``d``
        parameters; no rows of a kind: an empty matrix of the right width)."""

        def mat(x: list[np.ndarray], n: int) -> np.ndarray:
            return np.array(x).reshape(-1, n)

        return StandardQP(
            H=H,
            c=c,
            A=mat(self.rows, nz),
            b=np.array(self.rhs),
            S=mat(self.S, d),
            Aeq=mat(self.eq, nz),
            beq=np.array(self.eq_rhs),
            Seq=mat(self.eq_S, d),
            param_A=mat(self.pa, d),
            param_b=np.array(self.pb),
        )


@dataclass(frozen=True)
class Region:
    """One critical region.

    A : (m, d), b : (m,): the region ``{p : A p <= b}`` (unit rows, irredundant).
    F : (nz, d), f : (nz,): the optimiser ``z*(p) = F p + f`` inside.
    active : the active inequality rows (indices into ``StandardQP.A``), linearly independent.
    lam_F : (len(active), d), lam_f : (len(active),): their multipliers ``lam_F p + lam_f``.
    V : (k, d) the region's vertices within the domain box, when the solver found them (its
    Qhull call succeeded), else None.
    """

    A: np.ndarray
    b: np.ndarray
    F: np.ndarray
    f: np.ndarray
    active: tuple[int, ...]
    lam_F: np.ndarray | None = None  # noqa: N815 (matrix naming)
    lam_f: np.ndarray | None = None
    V: np.ndarray | None = None

    def contains(self, p: np.ndarray, tol: float = 1e-8) -> bool:
        return bool(np.all(self.A @ p <= self.b + tol))


@dataclass(frozen=True)
class ExplicitSolution:
    """The explicit optimiser: ``regions`` partition the feasible parameters in ``domain``.

    domain : ``(lower (d,), upper (d,))``; stats : ``build_time_s``, ``qps_solved``,
    ``lps_solved``, ``degenerate`` (total of the degeneracy events) and ``events`` (them by
    kind).
    """

    regions: tuple[Region, ...]
    n_params: int
    n_vars: int
    domain: tuple[np.ndarray, np.ndarray]
    stats: dict[str, Any] = field(default_factory=dict)
    _A: np.ndarray = field(init=False, repr=False)
    _b: np.ndarray = field(init=False, repr=False)
    _starts: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        d = self.n_params
        A = np.vstack([r.A for r in self.regions]) if self.regions else np.zeros((0, d))
        b = np.concatenate([r.b for r in self.regions]) if self.regions else np.zeros(0)
        starts = np.cumsum([0] + [r.A.shape[0] for r in self.regions])[:-1]
        object.__setattr__(self, "_A", A)
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_starts", np.asarray(starts, dtype=int))

    def locate_many(self, P: np.ndarray, tol: float = 1e-8) -> np.ndarray:
        """Region index of each row of ``P`` (n, d), -1 where none holds it."""
        P = np.atleast_2d(np.asarray(P, dtype=float))
        out = np.full(P.shape[0], -1, dtype=int)
        if not self.regions:
            return out
        chunk = max(1, 2_000_000 // max(1, self._A.shape[0]))
        for s in range(0, P.shape[0], chunk):
            viol = self._A @ P[s : s + chunk].T - self._b[:, None]
            worst = np.maximum.reduceat(viol, self._starts, axis=0)  # (R, n)
            inside = worst <= tol
            first = np.argmax(inside, axis=0)
            out[s : s + chunk] = np.where(inside.any(axis=0), first, -1)
        return out

    def locate(self, p: np.ndarray, tol: float = 1e-8) -> int | None:
        """Index of a region holding ``p`` (d,), or None (infeasible or outside the domain)."""
        i = int(self.locate_many(np.asarray(p, dtype=float).reshape(1, -1), tol)[0])
        return None if i < 0 else i

    def evaluate(self, p: np.ndarray, tol: float = 1e-8) -> np.ndarray | None:
        """``z*(p)`` (nz,), or None when ``p`` is infeasible (or outside the domain)."""
        p = np.asarray(p, dtype=float).ravel()
        i = self.locate(p, tol)
        if i is None:
            return None
        r = self.regions[i]
        return r.F @ p + r.f


def solve_mpqp(
    qp: StandardQP,
    domain_lower: np.ndarray,
    domain_upper: np.ndarray,
    *,
    progress: Callable[[int, int], None] | None = None,
    tol: float = 1e-9,
    sample_check: int = 0,
    max_regions: int | None = None,
    seed: int = 0,
) -> ExplicitSolution:
    """Critical regions of ``qp`` covering its feasible parameters in the box (see the module
    docstring for the method).

    progress(n_regions, n_pending) is called as regions are found; ``tol`` is the primal
    tolerance of the result (kept for the interface: the geometric tolerances are fixed
    fractions of the box); ``sample_check`` samples run the final coverage check;
    ``max_regions`` stops early (then coverage is not complete: ``stats["complete"]``).
    """
    t0 = time.perf_counter()
    lower = np.asarray(domain_lower, dtype=float).ravel()
    upper = np.asarray(domain_upper, dtype=float).ravel()
    d = qp.n_params
    if lower.shape != (d,) or upper.shape != (d,):
        raise ValueError(f"domain bounds must have shape ({d},)")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
        raise ValueError("the domain must be a finite box with upper > lower")
    red, used = _reduced(qp, lower, upper)
    ex = Explorer(red, tol, progress, seed)
    if not red.empty:
        _explore(ex, red, sample_check, max_regions)
    regions = tuple(_lift(_to_p_space(red, r), used, lower, upper) for r in ex.regions)
    stats: dict[str, Any] = {
        "build_time_s": time.perf_counter() - t0,
        "qps_solved": ex.counter.qps,
        "lps_solved": ex.counter.lps,
        "degenerate": sum(
            ex.events[k]
            for k in ("primal_degenerate", "weakly_active", "lower_dimensional", "solver_failures")
        ),
        "events": dict(ex.events),
        "complete": not ex.queue and ex.events["unresolved_pieces"] == 0,
    }
    return ExplicitSolution(regions, d, qp.n_vars, (lower, upper), stats)


def _reduced(qp: StandardQP, lower: np.ndarray, upper: np.ndarray) -> tuple[Reduced, np.ndarray]:
    """The reduced, scaled problem of ``qp`` over the box, and the parameters it keeps
    (``used``): parameters nothing depends on are left out, the partition is a cylinder
    along them (all are kept when none is used)."""
    d = qp.n_params
    Cp, Seq, pA = np.asarray(qp.Cp), np.asarray(qp.Seq), np.asarray(qp.param_A)
    used = np.flatnonzero(
        np.any(qp.S != 0.0, axis=0)
        | np.any(Seq != 0.0, axis=0)
        | np.any(Cp != 0.0, axis=0)
        | np.any(pA != 0.0, axis=0)
    )
    if used.size == 0:
        used = np.arange(d)
    red = Reduced(
        qp.H, qp.c, Cp[:, used], qp.A, qp.b, qp.S[:, used], np.asarray(qp.Aeq),
        np.asarray(qp.beq), Seq[:, used], pA[:, used], np.asarray(qp.param_b), lower[used],
        upper[used],
    )  # fmt: skip
    return red, used


def _explore(ex: Explorer, red: Reduced, sample_check: int, max_regions: int | None) -> None:
    """Seed ``ex`` at an interior point of the feasible parameters (the LP's, else one of 200
    samples), explore, then run the sampling check if asked and the region budget allows."""
    theta0, margin = red.interior_point(ex.counter)
    seeded = margin > 1e-9 and ex.seed(theta0)
    if not seeded:  # no interior point found by the LP: try samples
        for x in ex.rng.uniform(-1.0, 1.0, (200, red.d)):
            if red.in_domain(x) and ex.seed(x):
                break
    ex.run(max_regions)
    if sample_check and (max_regions is None or len(ex.regions) < max_regions):
        ex.sample_check(sample_check)


def _lift(reg: Region, used: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> Region:
    """A region of the parameters ``used`` as the cylinder over the box along the others."""
    d = lower.size
    if used.size == d:
        return reg
    free = np.setdiff1d(np.arange(d), used)
    m, k = reg.A.shape[0], free.size
    A = np.zeros((m + 2 * k, d))
    A[:m, used] = reg.A
    A[m + np.arange(k), free] = 1.0
    A[m + k + np.arange(k), free] = -1.0
    b = np.concatenate([reg.b, upper[free], -lower[free]])
    F = np.zeros((reg.F.shape[0], d))
    F[:, used] = reg.F
    lam_F = None
    if reg.lam_F is not None:
        lam_F = np.zeros((reg.lam_F.shape[0], d))
        lam_F[:, used] = reg.lam_F
    V = None
    if reg.V is not None:  # the cylinder's vertices: each vertex at every corner along free
        corners = np.array(list(itertools.product(*zip(lower[free], upper[free], strict=True))))
        V = np.zeros((reg.V.shape[0] * corners.shape[0], d))
        V[:, used] = np.repeat(reg.V, corners.shape[0], axis=0)
        V[:, free] = np.tile(corners, (reg.V.shape[0], 1))
    return Region(A, b, F, reg.f, reg.active, lam_F, reg.lam_f, V)


def _to_p_space(red: Reduced, reg: Any) -> Region:
    """Map a region from the unit-box parameter back to ``p = pc + D theta``."""
    Dinv = 1.0 / red.D
    A = reg.A * Dinv[None, :]
    b = reg.b + A @ red.pc
    nrm = np.linalg.norm(A, axis=1)
    A, b = A / nrm[:, None], b / nrm
    Fz, fz = red.z_affine(reg.law)
    F = Fz * Dinv[None, :]
    f = fz - F @ red.pc
    d = red.d
    K = list(reg.law.K)
    scale = red.row_norm[K]  # multipliers of the unit rows -> of the original rows
    lam_F = reg.law.Lam[:, :d] * Dinv[None, :] / scale[:, None]
    lam_f = reg.law.Lam[:, d] / scale - lam_F @ red.pc
    active = tuple(int(red.rows[k]) for k in K)
    order = np.argsort(active)
    V = None if reg.V is None else red.pc[None, :] + reg.V * red.D[None, :]
    return Region(A, b, F, f, tuple(active[i] for i in order), lam_F[order], lam_f[order], V)
