"""The do-mpc peer of the pursuit law solves the same constrained problem (oculomotor bench)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

pytest.importorskip("do_mpc")

from oculomotor.control.law import LawStatus
from oculomotor.control.problems import OnlinePursuitLaw, PursuitProblem, build_pursuit
from oculomotor.models.plant import tracking_model
from oculomotor.peers.do_mpc_pursuit import DoMpcPursuit
from oculomotor.scenario.loader import load_scenario

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-6
# [psi, psi_dot, e, e_dot]: small errors, moving camera, errors near the window edge.
STATES = [
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.01, 0.0],
    [0.0, 0.0, -0.01, 0.0],
    [0.1, 0.1, 0.02, 0.05],
    [-0.2, -0.3, -0.03, 0.1],
    [0.0, 0.0, 0.03, 0.1],
    [0.0, 0.2, 0.04, -0.05],
    [0.0, 0.0, -0.045, -0.02],
    [0.0, -0.5, 0.0, 0.5],
]
# Directions whose feasible-set edge is reached inside the state constraints X (the edge is then
# set by the dynamics, the rate-step rows and the terminal set, not by x_0 leaving X).
DIRECTIONS = [
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, -1.0],
    [0.0, 0.0, 1.0, 1.0],
    [0.0, 1.0, 0.0, -1.0],
    [0.0, 1.0, 0.0, 1.0],
    [1.0, 1.0, 1.0, 1.0],
    [0.0, -1.0, 0.3, 0.7],
]


@pytest.fixture(scope="module")
def laws() -> tuple[PursuitProblem, OnlinePursuitLaw, DoMpcPursuit]:
    # Pan only: pursuit sees the rate and acceleration limits, which pan and tilt share here
    # (the angle range, which differs, is no pursuit constraint), and do-mpc steps are slow.
    sc = load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
    axis = sc.plant.pan
    assert (axis.max_rate_rad_s, axis.max_accel_rad_s2) == (
        sc.plant.tilt.max_rate_rad_s,
        sc.plant.tilt.max_accel_rad_s2,
    )
    tuning = sc.behavior.pursuit
    model = tracking_model(axis, sc.plant.camera.period_s, tuning.target_speed_time_constant_s)
    problem = build_pursuit(model, tuning)
    return problem, OnlinePursuitLaw(problem), DoMpcPursuit(problem)


def boundary_scale(ours: OnlinePursuitLaw, d: np.ndarray) -> float:
    """Largest ``t`` with ``t d`` in our feasible set (convex, holds 0), found by bisection."""
    lo, hi = 0.0, 1.0
    while ours(hi * d)[1].status is LawStatus.OPTIMAL:
        lo, hi = hi, 2.0 * hi
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if ours(mid * d)[1].status is LawStatus.OPTIMAL:
            lo = mid
        else:
            hi = mid
    return lo


@pytest.fixture(scope="module")
def boundary(laws) -> list[tuple[np.ndarray, float]]:
    """Directions in state space with the distance to the edge of our law's feasible set."""
    _problem, ours, _peer = laws
    return [(np.array(d), boundary_scale(ours, np.array(d))) for d in DIRECTIONS]


def feasible_states(ours: OnlinePursuitLaw, boundary: list[tuple[np.ndarray, float]]):
    xs = [np.array(x) for x in STATES] + [0.97 * t * d for d, t in boundary]
    return [x for x in xs if ours(x)[1].status is LawStatus.OPTIMAL]


def check_step(problem: PursuitProblem, x: np.ndarray, u: float) -> None:
    """``u`` respects the input bound and the input/mixed rows at ``x``; the successor under both
    disturbance vertices satisfies the state rows."""
    m, cons = problem.model, problem.constraints
    assert abs(u) <= m.axis.input_bound + TOL
    inp = cons.D != 0.0
    assert np.all(cons.C[inp] @ x + cons.D[inp] * u <= cons.c[inp] + TOL), (x, u)
    vmax = problem.tuning.v_max_rad_s2
    for v in (-vmax, vmax):
        xn = m.step(x, u, v)
        assert np.all(cons.C[~inp] @ xn <= cons.c[~inp] + TOL), (x, u, v, xn)


def test_first_input_respects_constraints(laws, boundary):
    problem, ours, peer = laws
    xs = feasible_states(ours, boundary)
    assert len(xs) >= 12  # the sample really covers the feasible set
    active = 0
    for x in xs:
        u, info = peer(x)
        assert info.status is LawStatus.OPTIMAL, x
        assert info.horizon == problem.tuning.horizon
        assert np.isfinite(info.cost) and info.cost >= 0
        check_step(problem, x, u)
        cons = problem.constraints
        mixed = (cons.D != 0.0) & np.any(cons.C != 0.0, axis=1)
        active += bool(np.any(cons.C[mixed] @ x + cons.D[mixed] * u >= cons.c[mixed] - 1e-4))
    assert active >= 1  # some sample pushes the input against a mixed (rate-step) row


def test_feasible_set_matches_ours(laws, boundary):
    """Same tree, constraints and terminal set: do-mpc is feasible just inside the edge of our
    law's feasible set and infeasible just outside (and recovers after an infeasible call)."""
    problem, _ours, peer = laws
    cons = problem.constraints
    state = cons.D == 0.0
    for d, t in boundary:
        u, info = peer(0.97 * t * d)
        assert info.status is LawStatus.OPTIMAL, (d, t)
        x_out = 1.03 * t * d
        assert np.all(cons.C[state] @ x_out <= cons.c[state])  # x_0 itself is in X
        u, info = peer(x_out)
        assert info.status is LawStatus.INFEASIBLE, (d, t, info)
        assert u == 0.0 and info.cost == np.inf


def reference_tree_qp(problem: PursuitProblem, x0: np.ndarray) -> tuple[float, float]:
    """The problem the peer claims to solve, written out directly: the vertex tree with one input
    per node, our constraints and terminal set, and the mean over the scenarios of
    ``sum_k q . x_{k+1}^2 + r u_k^2``. Returns ``(u_0, cost)``."""
    m, t, cons = problem.model, problem.tuning, problem.constraints
    H, h = problem.terminal.polytope.H, problem.terminal.polytope.h
    q = ca.DM(t.q)
    opti = ca.Opti()
    level, cost, inputs = [ca.DM(x0)], 0, []
    for k in range(t.horizon):
        nxt = []
        for x in level:
            u = opti.variable()
            inputs.append(u)
            opti.subject_to(opti.bounded(-m.axis.input_bound, u, m.axis.input_bound))
            for i in np.flatnonzero(cons.D != 0.0):
                opti.subject_to(ca.mtimes(ca.DM(cons.C[i : i + 1]), x) + cons.D[i] * u <= cons.c[i])
            for v in (-t.v_max_rad_s2, t.v_max_rad_s2):
                xn = ca.mtimes(ca.DM(m.A), x) + ca.DM(m.B) * u + ca.DM(m.E) * v
                for i in np.flatnonzero(cons.D == 0.0):
                    opti.subject_to(ca.mtimes(ca.DM(cons.C[i : i + 1]), xn) <= cons.c[i])
                cost += (t.r * u**2 + ca.sum1(q * xn**2)) / 2 ** (k + 1)
                nxt.append(xn)
        level = nxt
    for x in level:
        opti.subject_to(ca.mtimes(ca.DM(H), x) <= ca.DM(h))
    opti.minimize(cost)
    opti.solver("ipopt", {"print_time": 0, "ipopt.print_level": 0, "ipopt.sb": "yes"})
    sol = opti.solve()
    return float(sol.value(inputs[0])), float(sol.value(cost))


def test_solves_the_documented_problem(laws, boundary):
    """u_0 and cost equal the directly written scenario-tree QP (this catches a changed tree,
    e.g. n_robust < N, and do-mpc's terminal-cost indexing, issue #477)."""
    problem, _ours, peer = laws
    xs = [np.array([0.0, 0.0, 0.01, 0.0]), np.array([0.1, -0.3, -0.03, 0.1])]
    xs += [0.9 * t * d for d, t in boundary[:2]]
    for x in xs:
        u_ref, cost_ref = reference_tree_qp(problem, x)
        u, info = peer(x)
        assert info.status is LawStatus.OPTIMAL
        assert u == pytest.approx(u_ref, abs=1e-4), x
        assert info.cost == pytest.approx(cost_ref, rel=1e-4), x


def test_closed_loop_keeps_window_under_worst_case_disturbance(laws):
    problem, _ours, peer = laws
    m, cons = problem.model, problem.constraints
    vmax = problem.tuning.v_max_rad_s2
    state = cons.D == 0.0
    x = np.array([0.0, 0.0, 0.03, 0.0])
    max_e = 0.0
    for k in range(30):
        u, info = peer(x)
        assert info.status is LawStatus.OPTIMAL, (k, x)
        check_step(problem, x, u)
        v = vmax if (k // 6) % 2 == 0 else -vmax  # bang-bang target acceleration
        x = m.step(x, u, v)
        assert np.all(cons.C[state] @ x <= cons.c[state] + TOL), (k, x)
        max_e = max(max_e, abs(x[2]))
    assert max_e > 0.5 * problem.tuning.window_rad  # the disturbance did push the error


@pytest.mark.parametrize("e", [0.002, 0.01, 0.03])
@pytest.mark.parametrize("e_dot", [0.0, 0.05])
def test_input_follows_target(laws, e, e_dot):
    _problem, ours, peer = laws
    for sign in (1.0, -1.0):
        x = sign * np.array([0.0, 0.0, e, e_dot])
        u_ours, info_ours = ours(x)
        u_peer, info_peer = peer(x)
        assert info_ours.status is LawStatus.OPTIMAL and info_peer.status is LawStatus.OPTIMAL
        assert np.sign(u_peer) == np.sign(u_ours) == sign, (x, u_ours, u_peer)


def test_import_without_do_mpc_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "do_mpc", None)  # makes `import do_mpc` fail
    monkeypatch.delitem(sys.modules, "oculomotor.peers.do_mpc_pursuit")
    with pytest.raises(ImportError, match=r"pip install -e '\.\[bench\]'"):
        importlib.import_module("oculomotor.peers.do_mpc_pursuit")


def test_non_finite_state_fails_quietly(laws, capfd):
    _problem, _ours, peer = laws
    u, info = peer(np.array([0.0, np.nan, 0.01, 0.0]))
    assert info.status is LawStatus.FAILED and u == 0.0
    out, err = capfd.readouterr()
    assert out == err == ""
    assert peer(np.array([0.0, 0.0, 0.01, 0.0]))[1].status is LawStatus.OPTIMAL
