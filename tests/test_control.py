"""Guarantees of the control laws: exact discretisation, robust invariance, minimum time."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from oculomotor.control.law import LawStatus
from oculomotor.control.problems import (
    OnlineMinTimeSaccadeLaw,
    OnlinePursuitLaw,
    build_pursuit,
    build_saccades,
)
from oculomotor.models.plant import AxisKind, AxisPlant, tracking_model
from oculomotor.scenario import load_behavior, load_plant

ROOT = Path(__file__).resolve().parents[1]
PTU = load_plant(ROOT / "plants" / "ptu-d46-17.5.toml")
PAPER = load_behavior(ROOT / "behaviors" / "paper.toml")
TS = PTU.camera.period_s


@pytest.fixture(scope="module")
def pan_model():
    return tracking_model(PTU.pan, TS, PAPER.pursuit.target_speed_time_constant_s)


@pytest.fixture(scope="module")
def pursuit(pan_model):
    return build_pursuit(pan_model, PAPER.pursuit)


@pytest.fixture(scope="module")
def saccade_law(pan_model, pursuit):
    return OnlineMinTimeSaccadeLaw(build_saccades(pan_model, PAPER.saccade, pursuit))


@pytest.mark.parametrize("kind", list(AxisKind))
@pytest.mark.parametrize("tau_t", [math.inf, 3.0])
def test_discretisation_is_the_matrix_exponential(kind, tau_t):
    axis = AxisPlant(kind, -2.0, 2.0, 2.0, 5.0, time_constant_s=0.07)
    m = tracking_model(axis, 0.04, tau_t)
    n = 4
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = m.Ac
    M[:n, n] = m.Bc[:, 0]
    M[:n, n + 1] = m.Ec[:, 0]
    Md = scipy.linalg.expm(M * 0.04)
    np.testing.assert_allclose(m.A, Md[:n, :n], atol=1e-14)
    np.testing.assert_allclose(m.B, Md[:n, n], atol=1e-14)
    np.testing.assert_allclose(m.E, Md[:n, n + 1], atol=1e-14)
    # against a fine integration of the continuous model with u, v held
    x0 = np.array([0.1, -0.3, 0.02, 0.4])
    u, v = 0.7, -0.2
    sol = scipy.integrate.solve_ivp(
        lambda t, x: m.Ac @ x + m.Bc[:, 0] * u + m.Ec[:, 0] * v, (0, 0.04), x0,
        rtol=1e-12, atol=1e-14,
    )
    np.testing.assert_allclose(m.step(x0, u, v), sol.y[:, -1], atol=1e-10)


def test_double_integrator_matches_closed_form():
    axis = AxisPlant(AxisKind.DOUBLE_INTEGRATOR, -2.0, 2.0, 2.0, 5.0)
    m = tracking_model(axis, 0.1)
    T = 0.1
    np.testing.assert_allclose(m.A[:2, :2], [[1, T], [0, 1]], atol=1e-15)
    np.testing.assert_allclose(m.B, [T**2 / 2, T, -(T**2) / 2, -T], atol=1e-15)
    np.testing.assert_allclose(m.E, [0, 0, T**2 / 2, T], atol=1e-15)


def _sample_feasible(law, rng, n, window):
    out = []
    while len(out) < n:
        x = np.array([
            rng.uniform(-1.0, 1.0),
            rng.uniform(-math.radians(140), math.radians(140)),
            rng.uniform(-window, window),
            rng.uniform(-math.radians(40), math.radians(40)),
        ])
        if law(x)[1].feasible:
            out.append(x)
    return out


def _sequences(rng, n_seq, length, vmax):
    """Vertex (constant, bang-bang with random switches, random vertices) and uniform ones."""
    seqs = []
    for s in range(n_seq):
        kind = s % 5
        if kind == 0:
            seq = np.full(length, vmax)
        elif kind == 1:
            seq = np.full(length, -vmax)
        elif kind == 2:
            seq = np.where((np.arange(length) // rng.integers(1, 15)) % 2 == 0, vmax, -vmax)
        elif kind == 3:
            seq = rng.choice([-vmax, vmax], size=length)
        else:
            seq = rng.uniform(-vmax, vmax, size=length)
        seqs.append(seq)
    return seqs


def test_pursuit_feasible_set_is_robustly_invariant(pan_model, pursuit):
    """200 feasible start states x 5 sequences each = 1000 disturbance sequences, 45 steps.

    The closed loop must stay feasible and never leave the window, the rate limit, the input
    bound or the servo's acceleration bound.
    """
    law = OnlinePursuitLaw(pursuit)
    rng = np.random.default_rng(7)
    w = PAPER.pursuit.window_rad
    vmax = PAPER.pursuit.v_max_rad_s2
    ax = pan_model.axis
    du = ax.servo_input_step(TS)
    starts = _sample_feasible(law, rng, 200, w)
    seqs = _sequences(rng, 1000, 45, vmax)
    tol = 1e-7
    for j, seq in enumerate(seqs):
        x = starts[j // 5].copy()
        for k, v in enumerate(seq):
            u, info = law(x)
            assert info.feasible, f"sequence {j}: infeasible at step {k}, x={x}"
            assert abs(u) <= ax.input_bound + tol
            assert abs(u - x[1]) <= du + tol
            x = pan_model.step(x, u, v)
            assert abs(x[2]) <= w + tol, f"sequence {j}: left the window at step {k}"
            assert abs(x[1]) <= ax.max_rate_rad_s + tol


def test_terminal_set_is_robust_positively_invariant(pan_model, pursuit):
    """One-step check of O_inf under its gain at vertex disturbances, on many samples."""
    P = pursuit.terminal.polytope
    K = pursuit.terminal.K
    rng = np.random.default_rng(3)
    vmax = PAPER.pursuit.v_max_rad_s2
    n_in = 0
    for _ in range(20000):
        x = np.array([0.0, rng.uniform(-2.7, 2.7), rng.uniform(-0.06, 0.06),
                      rng.uniform(-0.5, 0.5)])
        if not P.contains(x):
            continue
        n_in += 1
        u = float(K @ x)
        for v in (-vmax, vmax):
            assert P.contains(pan_model.step(x, u, v), tol=1e-9)
    assert n_in > 200


def test_landing_set_inside_pursuit_feasible_set(pursuit, saccade_law):
    law = OnlinePursuitLaw(pursuit)
    rng = np.random.default_rng(11)
    T = saccade_law.problems.t_set
    lo = np.array([-T.support(-np.eye(4)[i]) for i in range(1, 4)])
    hi = np.array([T.support(np.eye(4)[i]) for i in range(1, 4)])
    for _ in range(100):
        y = rng.uniform(lo, hi)
        assert law(np.r_[rng.uniform(-1, 1), y])[1].feasible


def test_minimum_time_saccade(pan_model, saccade_law):
    """200 random start states: N is the smallest feasible horizon (checked LP by LP), and
    with no model mismatch the state is in T_set after exactly N steps."""
    rng = np.random.default_rng(5)
    T = saccade_law.problems.t_set
    n_checked = 0
    while n_checked < 200:
        x = np.array([
            rng.uniform(-1.5, 1.5),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-0.25, 0.25),
            rng.uniform(-0.8, 0.8),
        ])
        vbar = rng.uniform(-0.6, 0.6)
        p = np.r_[x, vbar]
        u, info = saccade_law(p)
        if info.status is not LawStatus.OPTIMAL:
            continue
        N = info.horizon
        feas = saccade_law.feasible_horizons(p)
        assert feas[N - 1] and not any(feas[: N - 1]), (N, feas)
        # closed loop with no mismatch: the horizon drops by one each step, lands at N
        for k in range(N):
            assert not T.contains(x), f"in T_set early at step {k} of {N}"
            u, info = saccade_law(np.r_[x, vbar])
            assert info.horizon == N - k, (k, N, info)
            x = pan_model.step(x, u, vbar)
        assert T.contains(x, tol=1e-7)
        assert saccade_law(np.r_[x, vbar])[1].status is LawStatus.LANDED
        n_checked += 1


def test_law_reports_infeasibility_as_status(pursuit):
    law = OnlinePursuitLaw(pursuit)
    u, info = law(np.array([0.0, 0.0, 1.0, 0.0]))  # far outside the window
    assert info.status is LawStatus.INFEASIBLE and u == 0.0
    u, info = law(np.array([0.0, 0.0, np.nan, 0.0]))
    assert not info.feasible


def test_inf_norm_pursuit_builds_and_holds_the_window(pan_model):
    import dataclasses

    from oculomotor.control.tuning import Norm

    tuning = dataclasses.replace(PAPER.pursuit, norm=Norm.INF)
    law = OnlinePursuitLaw(build_pursuit(pan_model, tuning))
    rng = np.random.default_rng(2)
    w = tuning.window_rad
    starts = _sample_feasible(law, rng, 10, w)
    for x0 in starts:
        x = x0.copy()
        for v in rng.choice([-1.0, 1.0], size=30) * tuning.v_max_rad_s2:
            u, info = law(x)
            assert info.feasible and np.isfinite(info.cost)
            x = pan_model.step(x, u, v)
            assert abs(x[2]) <= w + 1e-7


def test_pursuit_acceleration_cap_is_respected(pan_model):
    import dataclasses

    cap = math.radians(70)
    tuning = dataclasses.replace(PAPER.pursuit, max_accel_rad_s2=cap)
    law = OnlinePursuitLaw(build_pursuit(pan_model, tuning))
    du = pan_model.axis.servo_input_step(TS, cap)
    rng = np.random.default_rng(4)
    for x in _sample_feasible(law, rng, 30, tuning.window_rad):
        u, _ = law(x)
        rate_next = pan_model.step(x, u, 0.0)[1]
        assert abs(u - x[1]) <= du + 1e-9
        assert abs(rate_next - x[1]) <= cap * TS + 1e-9
