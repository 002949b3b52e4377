"""The multi-parametric QP solver: reference region counts, coverage, agreement, LPs, degeneracy.

Direct solutions for comparison: QPs solved from scratch at each sampled parameter by qpOASES
(CasADi's conic interface; any other failure than its infeasibility verdict is checked with a
HiGHS feasibility LP); LPs by HiGHS
(scipy.optimize.linprog).
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest
import scipy.optimize

from oculomotor.control.mpqp import (
    ExplicitSolution,
    StandardQP,
    from_lp_matrices,
    solve_mpqp,
)
from oculomotor.control.problems import LPBuilder, LPMatrices
from oculomotor.control.tuning import Norm

# ---------------------------------------------------------------------------- helpers


def condensed_mpc(A: np.ndarray, B: np.ndarray, N: int, xmax: float, umax: float) -> StandardQP:
    """Condensed MPC, ``z = (u_0..u_{N-1})``, ``p = x_0``: cost ``sum_{k<N} x_k'x_k + u_k'u_k``
    (no terminal cost), ``|x_k| <= xmax`` for ``k = 0..N`` (k = 0: a parameter row),
    ``|u_k| <= umax``."""
    nx = A.shape[0]
    Phi = [np.linalg.matrix_power(A, k) for k in range(N + 1)]
    Gam = [np.zeros((nx, N)) for _ in range(N + 1)]
    for k in range(N + 1):
        for j in range(k):
            Gam[k][:, j] = (np.linalg.matrix_power(A, k - 1 - j) @ B)[:, 0]
    H = 2.0 * (sum(G.T @ G for G in Gam[:N]) + np.eye(N))
    Cp = 2.0 * sum(G.T @ F for G, F in zip(Gam[:N], Phi[:N], strict=True))
    rows, rhs, S = [], [], []
    for k in range(1, N + 1):
        for i in range(nx):
            for s in (1.0, -1.0):
                rows.append(s * Gam[k][i])
                rhs.append(xmax)
                S.append(-s * Phi[k][i])
    for j in range(N):
        for s in (1.0, -1.0):
            e = np.zeros(N)
            e[j] = s
            rows.append(e)
            rhs.append(umax)
            S.append(np.zeros(nx))
    return StandardQP(
        H=H,
        c=np.zeros(N),
        A=np.array(rows),
        b=np.array(rhs),
        S=np.array(S),
        Cp=Cp,
        param_A=np.vstack([np.eye(nx), -np.eye(nx)]),
        param_b=np.full(2 * nx, xmax),
    )


class DirectQP:
    """The QP at one parameter, solved from scratch by qpOASES; None when infeasible.

    (HiGHS's QP solver was tried as the reference and is off by ~1e-6 in ``z`` on these
    problems; the explicit law itself comes from the KKT algebra of each region, not from
    solver output.)
    """

    def __init__(self, qp: StandardQP):
        self.qp = qp
        m = qp.A.shape[0] + qp.Aeq.shape[0]
        self.solver = ca.conic(
            "direct",
            "qpoases",
            {"h": ca.Sparsity.dense(qp.n_vars, qp.n_vars), "a": ca.Sparsity.dense(m, qp.n_vars)},
            {"printLevel": "none", "error_on_fail": False},
        )
        self.a = np.vstack([qp.A, qp.Aeq])

    def __call__(self, p: np.ndarray) -> np.ndarray | None:
        qp = self.qp
        if np.any(qp.param_A @ p > qp.param_b):
            return None
        beq = qp.beq + qp.Seq @ p
        lba = np.concatenate([np.full(qp.A.shape[0], -np.inf), beq])
        uba = np.concatenate([qp.b + qp.S @ p, beq])
        res = self.solver(h=qp.H, g=qp.c + qp.Cp @ p, a=self.a, lba=lba, uba=uba)
        st = self.solver.stats()
        if not st["success"]:
            if "infeasib" in str(st["return_status"]):
                return None
            res = scipy.optimize.linprog(
                np.zeros(qp.n_vars),
                A_ub=qp.A,
                b_ub=qp.b + qp.S @ p,
                A_eq=qp.Aeq if qp.Aeq.size else None,
                b_eq=beq if qp.Aeq.size else None,
                bounds=[(None, None)] * qp.n_vars,
            )
            assert res.status == 2, ("qpOASES failed on a feasible QP", st["return_status"])
            return None
        return np.asarray(res["x"]).ravel()


def coverage_and_agreement(
    qp: StandardQP, sol: ExplicitSolution, n: int, z_scale: float, seed: int = 0
) -> tuple[int, float]:
    """Sample ``n`` parameters in the domain; assert feasible <=> covered and the explicit
    optimiser equals the direct one (to 1e-6 z_scale). Returns (n feasible, max error)."""
    lo, hi = sol.domain
    P = np.random.default_rng(seed).uniform(lo, hi, (n, lo.size))
    idx = sol.locate_many(P)
    direct = DirectQP(qp)
    n_feas = 0
    err = 0.0
    for p, i in zip(P, idx, strict=True):
        z = direct(p)
        if z is None:
            assert i < 0, f"infeasible parameter {p} is in region {i}"
            continue
        n_feas += 1
        assert i >= 0, f"feasible parameter {p} is in no region"
        r = sol.regions[i]
        err = max(err, float(np.max(np.abs(r.F @ p + r.f - z))))
    assert err <= 1e-6 * z_scale, err
    return n_feas, err


def intervals(sol: ExplicitSolution) -> list[tuple[float, float]]:
    """The regions of a one-parameter solution as sorted intervals."""
    out = []
    for r in sol.regions:
        a = r.A[:, 0]
        out.append((float(np.max(r.b[a < 0] / a[a < 0])), float(np.min(r.b[a > 0] / a[a > 0]))))
    return sorted(out)


def lp_optimum(M: LPMatrices, p: np.ndarray) -> tuple[np.ndarray, float] | None:
    """``min c'z`` of the LP of ``M`` at ``p`` by HiGHS (the ``d'p`` term left out)."""
    A, b = [], []
    for i in range(M.Gz.shape[0]):
        r = M.ubg[i] - M.g0[i] - M.Gp[i] @ p
        if np.isfinite(M.ubg[i]):
            A.append(M.Gz[i])
            b.append(r)
        if np.isfinite(M.lbg[i]):
            A.append(-M.Gz[i])
            b.append(-(M.lbg[i] - M.g0[i] - M.Gp[i] @ p))
    bounds = [
        (lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
        for lo, hi in zip(M.lbx, M.ubx, strict=True)
    ]
    res = scipy.optimize.linprog(M.c, A_ub=np.array(A), b_ub=np.array(b), bounds=bounds)
    return (res.x, float(res.fun)) if res.status == 0 else None


def lp_violation(M: LPMatrices, z: np.ndarray, p: np.ndarray) -> float:
    g = M.Gz @ z + M.Gp @ p + M.g0
    return float(
        max(
            np.max(M.lbg - g, initial=0.0),
            np.max(g - M.ubg, initial=0.0),
            np.max(M.lbx - z, initial=0.0),
            np.max(z - M.ubx, initial=0.0),
        )
    )


def check_lp(M: LPMatrices, sol: ExplicitSolution, n: int, seed: int = 0) -> int:
    """Feasible <=> covered, explicit z LP-feasible and LP-optimal to 1e-6. Returns n feasible."""
    lo, hi = sol.domain
    P = np.random.default_rng(seed).uniform(lo, hi, (n, lo.size))
    idx = sol.locate_many(P)
    n_feas = 0
    for p, i in zip(P, idx, strict=True):
        opt = lp_optimum(M, p)
        if opt is None:
            assert i < 0, f"infeasible parameter {p} is in region {i}"
            continue
        n_feas += 1
        assert i >= 0, f"feasible parameter {p} is in no region"
        r = sol.regions[i]
        z = r.F @ p + r.f
        assert lp_violation(M, z, p) <= 1e-7
        assert abs(M.c @ z - opt[1]) <= 1e-6, (p, M.c @ z, opt[1])
    return n_feas


# ---------------------------------------------------------------------------- references


@pytest.mark.parametrize(
    ("a", "N", "n_regions", "x_feasible"),
    [(1.0, 2, 3, 5.0), (1.0, 3, 5, 5.0), (1.0, 5, 7, 5.0), (1.4, 2, 5, 3.77551020408163)],
)
def test_mpt3_reference_region_counts(a, N, n_regions, x_feasible):
    """MPT3's own test assertions for ``x+ = a x + u``, ``|x| <= 5``, ``|u| <= 1``, Q = R = 1."""
    qp = condensed_mpc(np.array([[a]]), np.array([[1.0]]), N, 5.0, 1.0)
    sol = solve_mpqp(qp, [-6.0], [6.0])
    assert len(sol.regions) == n_regions
    iv = intervals(sol)
    assert iv[0][0] == pytest.approx(-x_feasible, abs=1e-6)
    assert iv[-1][1] == pytest.approx(x_feasible, abs=1e-6)
    for (_, hi), (lo, _) in itertools.pairwise(iv):
        assert lo == pytest.approx(hi, abs=1e-9)  # no gap, no overlap
    assert sol.stats["complete"]


# ---------------------------------------------------------------------------- coverage, agreement


@pytest.fixture(scope="module")
def double_integrator():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    qp = condensed_mpc(A, B, 4, 5.0, 1.0)
    calls = []
    sol = solve_mpqp(qp, [-6.0, -6.0], [6.0, 6.0], progress=lambda r, q: calls.append((r, q)))
    return qp, sol, calls


def test_double_integrator_coverage_and_agreement(double_integrator):
    qp, sol, calls = double_integrator
    assert sol.stats["complete"]
    assert calls and calls[-1][0] == len(sol.regions)
    n_feas, _ = coverage_and_agreement(qp, sol, 10_000, z_scale=1.0)
    assert 2000 < n_feas < 10_000  # the domain holds infeasible parameters too


def test_api_locate_and_evaluate(double_integrator):
    qp, sol, _ = double_integrator
    assert sol.n_params == 2 and sol.n_vars == 4
    assert sol.evaluate(np.array([5.9, 5.9])) is None  # infeasible (|x_0| <= 5)
    assert sol.locate(np.array([7.0, 0.0])) is None  # outside the domain
    p = np.array([0.3, -0.2])
    i = sol.locate(p)
    assert i is not None
    z = sol.evaluate(p)
    np.testing.assert_allclose(z, DirectQP(qp)(p), atol=1e-7)
    r = sol.regions[i]
    assert r.contains(p)
    # the multiplier law: stationarity of the KKT system at p
    act = list(r.active)
    lam = r.lam_F @ p + r.lam_f
    assert np.all(lam >= -1e-9)
    grad = qp.H @ z + qp.c + qp.Cp @ p + qp.A[act].T @ lam
    np.testing.assert_allclose(grad, 0.0, atol=1e-9)
    np.testing.assert_allclose(qp.A[act] @ z, qp.b[act] + qp.S[act] @ p, atol=1e-9)
    for key in ("build_time_s", "qps_solved", "lps_solved", "degenerate"):
        assert key in sol.stats


def test_random_qp_with_equality_and_three_parameters():
    rng = np.random.default_rng(42)
    nz, m, d = 4, 10, 3
    L = rng.normal(size=(nz, nz))
    qp = StandardQP(
        H=L @ L.T + 0.5 * np.eye(nz),
        c=rng.normal(size=nz),
        Cp=rng.normal(size=(nz, d)),
        A=rng.normal(size=(m, nz)),
        b=rng.uniform(0.5, 1.5, m),
        S=rng.normal(size=(m, d)),
        Aeq=rng.normal(size=(1, nz)),
        beq=np.array([0.2]),
        Seq=rng.normal(size=(1, d)),
    )
    sol = solve_mpqp(qp, -np.ones(d), np.ones(d))
    assert sol.stats["complete"]
    n_feas, _ = coverage_and_agreement(qp, sol, 10_000, z_scale=1.0, seed=1)
    assert 1000 < n_feas < 10_000


# ---------------------------------------------------------------------------- degeneracy


def test_degenerate_duplicates_and_overdetermined_vertex():
    """``z = (z1, z2, z3)`` pulled to (2, 2, p1); the rows ``z1 <= p1`` (twice), ``z2 <= p2``,
    ``z1 + z2 <= p1 + p2`` are all active at the vertex ``(p1, p2)`` (four rows, two
    variables: LICQ fails on a full-dimensional set), ``z3 <= p1`` (twice) is weakly active
    everywhere (zero multiplier), and ``z1 + z2 <= 3`` cuts across."""
    A = np.array(
        [
            [1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
        ]
    )
    b = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 1.0, 1.0])
    S = np.array(
        [[1, 0], [1, 0], [0, 1], [1, 1], [1, 0], [1, 0], [0, 0], [0, 0], [0, 0]], dtype=float
    )
    qp = StandardQP(
        H=2.0 * np.eye(3),
        c=np.array([-4.0, -4.0, 0.0]),
        Cp=np.array([[0.0, 0.0], [0.0, 0.0], [-2.0, 0.0]]),
        A=A,
        b=b,
        S=S,
    )
    sol = solve_mpqp(qp, [-3.0, -3.0], [3.0, 3.0], sample_check=500)
    assert sol.stats["complete"]
    ev = sol.stats["events"]
    assert ev["found_by_sampling"] == 0  # the facet exploration had left nothing uncovered
    assert ev["primal_degenerate"] + ev["weakly_active"] > 0
    assert sol.stats["degenerate"] > 0
    n_feas, _ = coverage_and_agreement(qp, sol, 10_000, z_scale=1.0, seed=2)
    assert 1000 < n_feas < 10_000  # p1 < -1 or p2 < -1 is infeasible
    for r in sol.regions:
        assert np.linalg.matrix_rank(A[list(r.active)]) == len(r.active)


# ---------------------------------------------------------------------------- LPs


def random_degenerate_lp(seed: int = 3) -> LPMatrices:
    """A seeded random parametric LP, 3 variables, 2 parameters, with a duplicated row and a
    cost parallel to a row (non-unique LP optimisers: the regularisation picks one)."""
    rng = np.random.default_rng(seed)
    nz, d, m = 3, 2, 8
    Gz = rng.normal(size=(m, nz))
    Gz[1] = Gz[0]  # duplicate row
    Gp = rng.normal(size=(m, d))
    Gp[1] = Gp[0]
    c = -Gz[2].copy()  # the cost is parallel to row 2: a whole face can be optimal
    return LPMatrices(
        c=c,
        d=np.zeros(d),
        Gz=Gz,
        Gp=Gp,
        g0=np.zeros(m),
        lbg=np.full(m, -np.inf),
        ubg=rng.uniform(0.5, 1.5, m),
        lbx=-np.ones(nz),
        ubx=np.ones(nz),
    )


def test_lp_regularised_random_degenerate():
    """``eps`` is chosen so that the guaranteed cost gap ``eps/2 ||z||^2 <= eps/2 * nz`` (all
    ``|z_j| <= 1``) is 1e-7, an order below the 1e-6 asked: the regularised optimiser is then
    LP-optimal to 1e-6 wherever the exact-regularisation threshold has not yet been reached."""
    M = random_degenerate_lp()
    eps = 2e-7 / M.c.size
    sol = solve_mpqp(from_lp_matrices(M, eps), -np.ones(2), np.ones(2))
    assert sol.stats["complete"]
    assert check_lp(M, sol, 3000, seed=4) > 300


@pytest.mark.parametrize(("eps", "visible"), [(0.5, False), (5.0, True)])
def test_lp_regularisation_gap_bound(eps, visible):
    """The LP cost of the regularised optimiser stays within ``eps/2 ||z_0||^2`` of the LP
    optimum. Below this LP's exact-regularisation threshold (eps = 0.5 here) the gap is zero:
    the regularised optimiser is an LP optimiser; above it (eps = 5) it is visible."""
    M = random_degenerate_lp()
    sol = solve_mpqp(from_lp_matrices(M, eps), -np.ones(2), np.ones(2))
    P = np.random.default_rng(5).uniform(-1, 1, (500, 2))
    worst = 0.0
    for p in P:
        opt = lp_optimum(M, p)
        z = sol.evaluate(p)
        assert (opt is None) == (z is None)
        if opt is None or z is None:
            continue
        assert lp_violation(M, z, p) <= 1e-9
        gap = M.c @ z - opt[1]
        assert -1e-9 <= gap <= eps / 2 * opt[0] @ opt[0] + 1e-9
        worst = max(worst, gap)
    assert (worst > 0.1) if visible else (worst < 1e-9)


def pursuit_like_lp(depth: int = 2) -> LPMatrices:
    """A 1-D robust pursuit: error ``e+ = e + T (u + v)`` with ``|v| <= 0.3`` on a scenario
    tree of the given depth, ``|u| <= 1``, ``|e| <= 0.1``, worst-path 1-norm cost (epigraph),
    built with the project's LP builder."""
    T, vmax, emax = 0.1, 0.3, 0.1
    b = LPBuilder("pursuit_like", 1)
    u = b.var("u", 2**depth - 1, lb=-1.0, ub=1.0)
    t = b.var("t", 1)
    b.abs_le(b.p[0], emax)
    level = [(b.p[0], ca.SX(0))]
    for dpt in range(depth):
        nxt = []
        for k, (e, cost) in enumerate(level):
            ui = u[2**dpt - 1 + k]
            cu = b.norm_epigraph([ui], [0.01], Norm.ONE)
            for v in (-vmax, vmax):
                en = e + T * (ui + v)
                b.abs_le(en, emax)
                nxt.append((en, cost + cu + b.norm_epigraph([en], [1.0], Norm.ONE)))
        level = nxt
    for _, cost in level:
        b.row(t[0] - cost, 0.0, np.inf)
    return b.build(t[0]).matrices()


def test_lp_pursuit_like_one_parameter():
    """``|z| <= ~1`` for the inputs and epigraph variables here, nz = 14: eps = 1e-8 keeps the
    guaranteed gap ``eps/2 ||z||^2`` below 1e-7."""
    M = pursuit_like_lp()
    qp = from_lp_matrices(M, 1e-8)
    assert qp.param_A.shape[0] == 2  # |e_0| <= emax went to the parameter domain
    sol = solve_mpqp(qp, [-0.2], [0.2])
    assert sol.stats["complete"]
    iv = intervals(sol)
    assert iv[0][0] == pytest.approx(-0.1, abs=1e-9) and iv[-1][1] == pytest.approx(0.1, abs=1e-9)
    for (_, hi), (lo, _) in itertools.pairwise(iv):
        assert lo == pytest.approx(hi, abs=1e-9)
    assert check_lp(M, sol, 2000, seed=6) > 800


def test_from_lp_matrices_rows():
    """Two-sided rows, equalities, parameter-only rows and bounds land where they belong."""
    M = LPMatrices(
        c=np.array([1.0, 2.0]),
        d=np.array([0.5]),
        Gz=np.array([[1.0, 1.0], [1.0, -1.0], [0.0, 0.0]]),
        Gp=np.array([[1.0], [0.0], [2.0]]),
        g0=np.array([0.0, 1.0, -1.0]),
        lbg=np.array([-1.0, 0.0, -np.inf]),
        ubg=np.array([2.0, 0.0, 3.0]),
        lbx=np.array([0.0, -np.inf]),
        ubx=np.array([np.inf, 4.0]),
    )
    qp = from_lp_matrices(M, 1e-3)
    np.testing.assert_allclose(qp.H, 1e-3 * np.eye(2))
    # row 0 two-sided -> two inequalities; bounds z0 >= 0, z1 <= 4
    np.testing.assert_allclose(qp.A, [[1, 1], [-1, -1], [-1, 0], [0, 1]])
    np.testing.assert_allclose(qp.b, [2, 1, 0, 4])
    np.testing.assert_allclose(qp.S, [[-1], [1], [0], [0]])
    # row 1 is an equality: z0 - z1 + 1 = 0
    np.testing.assert_allclose(qp.Aeq, [[1, -1]])
    np.testing.assert_allclose(qp.beq, [-1])
    # row 2 has no z: 2p - 1 <= 3
    np.testing.assert_allclose(qp.param_A, [[2]])
    np.testing.assert_allclose(qp.param_b, [4])
    with pytest.raises(ValueError):
        from_lp_matrices(M, 0.0)


def test_rejects_indefinite_hessian():
    qp = StandardQP(H=np.zeros((1, 1)), c=[1.0], A=[[1.0]], b=[1.0], S=[[1.0]])
    with pytest.raises(ValueError, match="positive definite"):
        solve_mpqp(qp, [-1.0], [1.0])


# ---------------------------------------------------------------------------- internals


def test_counter_lp_matches_linprog():
    """The direct HiGHS backend: optimal, infeasible and unbounded LPs, equalities, bounds."""
    from oculomotor.control.polytope import Counter

    counter = Counter()
    rng = np.random.default_rng(7)
    for _ in range(20):
        n, m = 4, 12
        A = rng.normal(size=(m, n))
        b = rng.uniform(0.1, 1.0, m)
        c = rng.normal(size=n)
        Aeq = rng.normal(size=(1, n))
        beq = np.array([0.05])
        bounds = [(-2.0, 2.0), (None, 1.0), (-1.0, None), (None, None)]
        ref = scipy.optimize.linprog(c, A_ub=A, b_ub=b, A_eq=Aeq, b_eq=beq, bounds=bounds)
        res = counter.lp(c, A, b, bounds, Aeq, beq)
        assert res.status == ref.status
        if ref.status == 0:
            assert res.fun == pytest.approx(ref.fun, abs=1e-8)
            assert np.all(A @ res.x <= b + 1e-7)
    infeasible = counter.lp(np.ones(2), np.array([[1.0, 1.0]]), np.array([-1.0]), [(0, None)] * 2)
    assert infeasible.status == 2 and np.all(np.isnan(infeasible.x))
    unbounded = counter.lp(np.array([-1.0, 0.0]), None, None, [(None, None)] * 2)
    assert unbounded.status == 3
    assert counter.lps == 22


def test_hull_rows_and_vertices():
    """Qhull's irredundant rows agree with an LP per row; the vertices lie in the set, each on
    at least ``n`` rows."""
    from oculomotor.control.polytope import Counter, hull, irredundant, normalise

    rng = np.random.default_rng(3)
    for n in (2, 3, 4):
        A = rng.normal(size=(40, n))
        b = rng.uniform(0.2, 1.0, 40)
        A, b, _, _ = normalise(A, b)
        out = hull(A, b, np.zeros(n))
        assert out is not None
        keep, V = out
        keep_lp = irredundant(A, b, np.full(n, 1e-3), Counter())  # 1e-3: not the Qhull path
        np.testing.assert_array_equal(keep, keep_lp)
        slack = b[:, None] - A @ V.T
        assert np.min(slack) >= -1e-9
        assert np.all(np.sum(slack <= 1e-9, axis=0) >= n)


def test_unused_parameter_gives_a_cylinder():
    """A parameter nothing depends on is left out of the exploration: the regions are those of
    the other parameters, extended over its range by its two box rows."""
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    qp2 = condensed_mpc(A, B, 3, 5.0, 1.0)
    pad = lambda M: np.hstack([M, np.zeros((M.shape[0], 1))])  # noqa: E731
    qp3 = StandardQP(
        H=qp2.H, c=qp2.c, A=qp2.A, b=qp2.b, S=pad(qp2.S), Cp=pad(qp2.Cp),
        param_A=pad(qp2.param_A), param_b=qp2.param_b,
    )  # fmt: skip
    sol2 = solve_mpqp(qp2, [-6.0, -6.0], [6.0, 6.0])
    sol3 = solve_mpqp(qp3, [-6.0, -6.0, -1.0], [6.0, 6.0, 2.0])
    assert sol3.stats["complete"] and len(sol3.regions) == len(sol2.regions)
    for r in sol3.regions:
        assert np.all(r.F[:, 2] == 0.0)
        box = np.abs(r.A[:, 2]) == 1.0
        assert box.sum() == 2 and np.all(r.A[~box, 2] == 0.0)
    n_feas, _ = coverage_and_agreement(qp3, sol3, 3000, z_scale=1.0, seed=8)
    assert n_feas > 500
    assert sol3.locate(np.array([0.1, 0.1, 2.5])) is None  # outside the box of the third
