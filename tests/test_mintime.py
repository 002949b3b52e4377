"""Minimum-time saccades over the whole range, checked against a directly solved LP.

The reference here is written from the paper's model alone (eq. 1's ``A, B, E`` of the
tracking state ``[psi, psi_dot, e, e_dot]``, eq. 3's limits and terminal set), condensed over
the inputs and solved by scipy's ``linprog``: it shares no code with the planner (which keeps
the camera state as LP variables and solves with HiGHS directly) nor with the CasADi horizon
LPs behind the explicit laws.

For >= 1000 random saccades per axis spanning the whole range (errors up to the range,
camera and target rates, ``v_bar``) the closed loop on the exact plant, with the laws the eye
uses, must land in ``T_set`` within one frame of the reference minimum (exactly at it when
the start lies in ``K_nmax``), violating no limit on the way and never passing a still
target by more than the landing window.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize

import oculomotor
from oculomotor.control.law import LawStatus
from oculomotor.control.planner import MinTimePlanner, PlannedSaccadeLaw
from oculomotor.control.problems import landing_set
from oculomotor.models.plant import AxisKind, AxisSim, TrackingModel
from oculomotor.sim.run import scenario_laws

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
N_SAMPLES = 1000
N_FULL_SCAN = 60  # samples per axis whose every shorter horizon is checked infeasible
TOL = 1e-6


@pytest.fixture(scope="module")
def laws(default_law_cache):
    return scenario_laws(SCENARIO, "explicit", stream=None)


class ReferenceLP:
    """Eq. 3 for one horizon, condensed: ``x_k = A^k x0 + sum_j A^(k-1-j) (B u_j + E v)``."""

    def __init__(self, model: TrackingModel, tuning):
        self.m = model
        self.t = tuning
        ax = model.axis
        self.du = (
            ax.servo_input_step(model.period_s)
            if ax.kind is AxisKind.VELOCITY_SERVO
            else math.inf
        )

    def _predict(self, x0: np.ndarray, v: float, N: int):
        A, B, E = self.m.A, self.m.B, self.m.E
        free = np.empty((N + 1, 4))  # the state with u = 0
        gain = np.zeros((N + 1, 4, N))  # d x_k / d u_j
        free[0] = x0
        for k in range(N):
            free[k + 1] = A @ free[k] + E * v
            gain[k + 1] = A @ gain[k]
            gain[k + 1][:, k] += B
        return free, gain

    def solve(self, x0: np.ndarray, v: float, N: int, *, rate_bound: float | None = None):
        """The inputs (N,) of a feasible solution, or None."""
        ax, t = self.m.axis, self.t
        free, gain = self._predict(x0, v, N)
        rows, rhs = [], []

        def le(k: int, i: int, bound: float) -> None:  # x_k[i] <= bound
            rows.append(gain[k][i])
            rhs.append(bound - free[k][i])

        def ge(k: int, i: int, bound: float) -> None:
            rows.append(-gain[k][i])
            rhs.append(free[k][i] - bound)

        for k in range(1, N + 1):
            le(k, 1, ax.max_rate_rad_s)
            ge(k, 1, -ax.max_rate_rad_s)
            le(k, 0, ax.angle_max_rad)
            ge(k, 0, ax.angle_min_rad)
        if math.isfinite(self.du):
            for j in range(N):  # |u_j - psi_dot_j| <= du
                row = -gain[j][1].copy()
                row[j] += 1.0
                rows += [row, -row]
                rhs += [self.du + free[j][1], self.du - free[j][1]]
        wr = t.landing_rate_rad_s if rate_bound is None else rate_bound
        for i, b in ((1, wr), (2, t.landing_window_rad), (3, t.landing_error_rate_rad_s)):
            le(N, i, b)
            ge(N, i, -b)
        U = ax.input_bound
        res = scipy.optimize.linprog(
            np.zeros(N), A_ub=np.array(rows), b_ub=np.array(rhs), bounds=[(-U, U)] * N,
            method="highs",
        )  # fmt: skip
        return res.x if res.status == 0 else None

    def feasible(self, x0, v, N, **kw) -> bool:
        return N >= 1 and self.solve(x0, v, N, **kw) is not None


def _closed_loop(law, model: TrackingModel, p0: np.ndarray, limit: int):
    """Run ``law`` on the exact plant with the target predicted from ``p0`` (as the eye does
    during a saccade). Returns (frames to LANDED or None, the states, the raw inputs)."""
    sim = AxisSim(model.axis, model.period_s)
    T = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]])
    Mt, et = (T @ model.A)[:, 2:4], T @ model.E
    psi, r = float(p0[0]), float(p0[1])
    tgt = np.array([p0[0] + p0[2], p0[1] + p0[3]])
    v = float(p0[4])
    states, inputs = [], []
    for k in range(limit + 1):
        p = np.array([psi, r, tgt[0] - psi, tgt[1] - r, v])
        states.append(p)
        u, info = law(p)
        if info.status is LawStatus.LANDED:
            return k, np.array(states), np.array(inputs)
        if not info.feasible:
            return None, np.array(states), np.array(inputs)
        inputs.append((u, r))
        psi, r, _ = sim.step(psi, r, u)
        tgt = Mt @ tgt + et * v
    return None, np.array(states), np.array(inputs)


def _samples(axis, rng: np.random.Generator, n: int) -> np.ndarray:
    lo, hi = axis.angle_min_rad, axis.angle_max_rad
    R = axis.max_rate_rad_s
    psi = rng.uniform(lo, hi, n)
    tgt = rng.uniform(lo, hi, n)
    # a third near the target (inside and around K_nmax), the rest anywhere in the range
    near = rng.random(n) < 1 / 3
    tgt[near] = np.clip(psi[near] + rng.normal(0.0, math.radians(3.0), near.sum()), lo, hi)
    rate = rng.uniform(-0.6 * R, 0.6 * R, n) * (rng.random(n) < 0.7)
    trate = rate + rng.uniform(-math.radians(40), math.radians(40), n) * (rng.random(n) < 0.6)
    vbar = rng.uniform(-math.radians(120), math.radians(120), n) * (rng.random(n) < 0.5)
    # near ones move slowly relative to the camera, so that many start inside K_nmax
    rate[near] *= 0.1
    trate[near] = rate[near] + rng.uniform(-math.radians(5), math.radians(5), near.sum())
    still = rng.random(n) < 0.3  # still targets: the overshoot check
    trate[still], vbar[still] = 0.0, 0.0
    return np.column_stack([psi, rate, tgt - psi, trate - rate, vbar])


@pytest.mark.parametrize("axis_name", ["pan", "tilt"])
def test_closed_loop_lands_at_the_lp_minimum_over_the_whole_range(laws, axis_name):
    axis_laws = getattr(laws, axis_name)
    law = axis_laws.saccade
    assert isinstance(law, PlannedSaccadeLaw)
    model, tuning = axis_laws.model, SCENARIO.behavior.saccade
    ax = model.axis
    ref = ReferenceLP(model, tuning)
    t_set = landing_set(tuning)
    rng = np.random.default_rng(17 if axis_name == "pan" else 18)
    P = _samples(ax, rng, N_SAMPLES)
    du = ref.du
    n_max = tuning.n_max
    landed = exact = scanned = catch_ups = unreachable = from_rest = 0
    largest = 0.0
    for i, p0 in enumerate(P):
        N, states, inputs = _closed_loop(law, model, p0, law.planner.n_cap + 5)
        caught_up = N is not None and not t_set.contains(states[-1][:4])
        if N is None or caught_up:
            # T_set not landed: the reference must agree no horizon lands (checked where
            # the planner searched: every horizon it could not exclude without an LP)
            if N is None:
                unreachable += 1
            else:
                catch_ups += 1
            for k in sorted(set(np.linspace(1, law.planner.n_cap, 12).astype(int))):
                assert not ref.feasible(p0[:4], p0[4], int(k)), (axis_name, i, p0, k)
            continue
        landed += 1
        largest = max(largest, abs(p0[2]))
        # no limit violated on the way
        if inputs.size:
            u, r = inputs[:, 0], inputs[:, 1]
            assert np.all(np.abs(u) <= ax.input_bound + TOL)
            assert np.all(np.abs(u - r) <= du + TOL)
        assert np.all(np.abs(states[:, 1]) <= ax.max_rate_rad_s + TOL)
        assert np.all(states[:, 0] >= ax.angle_min_rad - TOL)
        assert np.all(states[:, 0] <= ax.angle_max_rad + TOL)
        if N == 0:
            continue
        # within one frame of the reference minimum; exactly at it inside K_nmax
        assert ref.feasible(p0[:4], p0[4], N), (axis_name, i, p0, N)
        assert not ref.feasible(p0[:4], p0[4], N - 2), (axis_name, i, p0, N)
        if N <= n_max:
            assert not ref.feasible(p0[:4], p0[4], N - 1), (axis_name, i, p0, N)
            exact += 1
        if i < N_FULL_SCAN * 3 and scanned < N_FULL_SCAN:
            scanned += 1
            for k in range(1, N - 1):
                assert not ref.feasible(p0[:4], p0[4], k), (axis_name, i, p0, N, k)
        # from rest, a still target is never passed by more than the landing window
        if p0[1] == 0.0 and p0[3] == 0.0 and p0[4] == 0.0 and p0[2] != 0.0:
            from_rest += 1
            side = math.copysign(1.0, p0[2])
            assert np.all(side * states[:, 2] >= -tuning.landing_window_rad - TOL), (i, p0)
    # the samples span what the test claims
    assert landed >= 0.8 * N_SAMPLES, (landed, catch_ups, unreachable)
    assert exact >= 100
    assert from_rest >= 40
    assert largest >= 0.7 * (ax.angle_max_rad - ax.angle_min_rad)


def test_reference_and_planner_agree_on_feasibility_per_horizon(laws):
    """The planner's LP and the reference decide the same horizons feasible (sampled)."""
    axis_laws = laws.pan
    planner: MinTimePlanner = axis_laws.saccade.planner
    ref = ReferenceLP(axis_laws.model, SCENARIO.behavior.saccade)
    rng = np.random.default_rng(3)
    P = _samples(axis_laws.model.axis, rng, 150)
    disagree = 0
    for p in P:
        for N in rng.integers(1, 60, 3):
            a = planner.feasible(p, int(N))
            b = ref.feasible(p[:4], p[4], int(N))
            disagree += a != b
    assert disagree == 0


def test_large_steps_take_the_rate_and_acceleration_bound():
    """On the lab PTU (300 deg/s^2, 149 deg/s), steps of 10-90 deg from rest land close to the
    time a rate- and acceleration-limited axis needs (the servo lag adds a few frames)."""
    laws = scenario_laws(SCENARIO, "explicit", stream=None)
    law, model = laws.pan.saccade, laws.pan.model
    ax = model.axis
    for amp_deg in (10.0, 20.0, 40.0, 60.0, 90.0, 180.0, 300.0):
        amp = math.radians(amp_deg)
        p0 = np.array([ax.angle_min_rad + 0.01, 0.0, amp, 0.0, 0.0])
        N, states, _ = _closed_loop(law, model, p0, 200)
        assert N is not None
        a, r = ax.max_accel_rad_s2, ax.max_rate_rad_s
        bound = 2 * math.sqrt(amp / a) if amp < r * r / a else amp / r + r / a
        t = N * model.period_s
        assert bound - model.period_s <= t <= bound + 0.2, (amp_deg, t, bound)
        assert np.min(states[:, 2]) >= -math.radians(0.5) - TOL  # no overshoot


def test_an_outrunning_target_is_unreachable_and_a_fast_one_is_caught_up(laws):
    law = laws.pan.saccade
    d = math.radians
    # accelerating away at more than the unit can: no landing of any kind
    _, info = law(np.array([0.0, 0.0, d(5.0), d(50.0), d(400.0)]))
    assert info.status is LawStatus.INFEASIBLE
    # moving at 100 deg/s, steadily: T_set (camera rate <= 60 deg/s) is out of reach, but the
    # unit can match it: a catch-up that ends on the target's angle and rate
    p0 = np.array([d(-100.0), 0.0, d(10.0), d(100.0), d(25.0)])  # v_bar = rate / tau_t
    N, states, _ = _closed_loop(law, laws.pan.model, p0, 200)
    assert N is not None and not landing_set(SCENARIO.behavior.saccade).contains(states[-1][:4])
    assert abs(states[-1, 2]) <= d(0.5) + TOL and abs(states[-1, 3]) <= d(1.0) + TOL


def test_a_reset_planner_plans_as_a_fresh_one(laws):
    """reset() keeps the HiGHS instances (a run does not build them again) but clears their
    solver state: after another history, the plans are a fresh planner's, bit for bit."""
    model, tuning = laws.pan.model, SCENARIO.behavior.saccade
    states = _samples(model.axis, np.random.default_rng(11), 40)
    used = MinTimePlanner(model, tuning)
    for p in states[::-1]:  # another history first: warm bases, tightened angle bounds
        used.plan(p)
    kept = dict(used._lps)
    assert len(kept) > 5
    used.reset()
    assert used._lps == kept  # the instances are kept
    fresh = MinTimePlanner(model, tuning)
    planned = 0
    for p in states:
        a, b = fresh.plan(p), used.plan(p)
        assert (a is None) == (b is None), p
        if a is not None:
            planned += 1
            assert a.horizon == b.horizon and a.lp_solves == b.lp_solves, p
            np.testing.assert_array_equal(a.u, b.u)
            np.testing.assert_array_equal(a.x, b.x)
    assert planned > 20


@pytest.mark.parametrize("axis_name", ["pan", "tilt"])
def test_condensed_feasibility_answers_as_the_highs_horizon_lps(laws, axis_name):
    """The search's yes/no answers (DAQP on the LP condensed over the inputs) are the
    horizon HiGHS LPs' on states over the whole range, at horizons short and long, into
    T_set and into the catch-up box."""
    pytest.importorskip("daqp")
    axis_laws = getattr(laws, axis_name)
    planner = MinTimePlanner(axis_laws.model, SCENARIO.behavior.saccade)
    assert planner._condensed is not None
    rng = np.random.default_rng(23)
    answers = []
    for i, p in enumerate(_samples(axis_laws.model.axis, rng, 150)):
        psi0, r0 = planner._state(p)
        catch_up = i % 3 == 0
        n = min(planner.n_cap, 60)
        boxes = planner.terminal_boxes(planner.targets(p, n), catch_up)
        for k in rng.integers(1, n + 1, 4):
            box = planner._box(boxes[k])
            if box[0] > box[1] or box[2] > box[3]:
                continue
            fast = planner._condensed_lp(int(k)).feasible(psi0, r0, box)
            ref = planner._lp(int(k)).solve(psi0, r0, box, planner) is not None
            assert fast == ref, (axis_name, int(k), p, catch_up)
            answers.append(fast)
    assert 50 < sum(answers) < len(answers) - 50, (sum(answers), len(answers))
