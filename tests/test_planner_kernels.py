"""The saccade planner's compiled passes against the NumPy statements they replace.

The planner's search (:meth:`MinTimePlanner.minimum_horizon`), DAQP's feasibility answers
(:class:`~oculomotor.control.planner._feasible.CondensedHorizon`) and a plan's HiGHS column
bounds set up their bounds in compiled loops. Each must give the very floats the NumPy calls gave (a plan's inputs, and so
every golden trace, follow from them): here the NumPy statements are the reference, on random
starts, targets, boxes and horizons of a servo axis and a double integrator, and the answers
must be equal, not close.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import oculomotor
from oculomotor.control.planner import MinTimePlanner
from oculomotor.control.planner._feasible import _fill_bounds
from oculomotor.control.planner._mintime import _angle_bounds, _candidates
from oculomotor.models.plant import AxisKind, tracking_model
from tests.test_mintime import ROOT

SCENARIO = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
SERVO = SCENARIO.plant.pan
INTEGRATOR = dataclasses.replace(SERVO, kind=AxisKind.DOUBLE_INTEGRATOR, time_constant_s=0.0)


def _planner(axis) -> MinTimePlanner:
    return MinTimePlanner(tracking_model(axis, SCENARIO.plant.camera.period_s),
                          SCENARIO.behavior.saccade)  # fmt: skip


def _reference_bounds(h, psi0, r0, terminal):
    """CondensedHorizon.feasible's bounds as NumPy statements (the code before the kernel):
    ``(ok, bl, bu)``."""
    N = h.N
    free = h._powers @ np.array([psi0, r0])
    phi, rho = free[:, 0], free[:, 1]
    bl, bu = np.full_like(h._bl, 7.0), np.full_like(h._bu, 7.0)
    bl[:N], bu[:N] = -h._U, h._U
    if h.servo:
        bl[0] = max(-h._U, r0 - h.du)
        bu[0] = min(h._U, r0 + h.du)
        if bl[0] > bu[0]:
            return False, None, None
    a, r, s = N, 2 * N, 3 * N - 1
    np.subtract(h._amin, phi, out=bl[a:r])
    np.subtract(h._amax, phi, out=bu[a:r])
    np.subtract(-h._R, rho, out=bl[r : r + N])
    np.subtract(h._R, rho, out=bu[r : r + N])
    plo, phi_hi, vlo, vhi = terminal
    bl[r - 1], bu[r - 1] = plo - phi[-1], phi_hi - phi[-1]
    bl[r + N - 1], bu[r + N - 1] = vlo - rho[-1], vhi - rho[-1]
    if h.servo and N > 1:
        np.add(-h.du, rho[:-1], out=bl[r + N : s + N])
        np.add(h.du, rho[:-1], out=bu[r + N : s + N])
    return math.isfinite(float(bl.sum() + bu.sum())), bl, bu


@pytest.mark.parametrize("axis", [SERVO, INTEGRATOR], ids=["servo", "integrator"])
def test_feasibility_bounds_are_the_numpy_ones(axis):
    pytest.importorskip("daqp")
    planner = _planner(axis)
    rng = np.random.default_rng(24)
    lo, hi, R = axis.angle_min_rad, axis.angle_max_rad, axis.max_rate_rad_s
    checked = 0
    for N in (1, 2, 3, 7, 20, 60):
        h = planner._condensed_lp(N)
        for _ in range(150):
            psi0, r0 = rng.uniform(lo, hi), rng.uniform(-1.2 * R, 1.2 * R)
            c, v = rng.uniform(lo, hi), rng.uniform(-R, R)
            terminal = (c - 0.01, c + 0.01, v - 0.05, v + 0.05)
            if rng.random() < 0.05:
                r0 = math.nan if rng.random() < 0.5 else math.inf
            ok, bl, bu = _reference_bounds(h, psi0, r0, terminal)
            got = _fill_bounds(
                h._powers @ np.array([psi0, r0]), h._bl, h._bu, h._U, h._R, h._amin,
                h._amax, h.du, h.servo, r0, *terminal,
            )  # fmt: skip
            assert got == ok, (N, psi0, r0, terminal)
            if ok:
                np.testing.assert_array_equal(h._bl, bl)
                np.testing.assert_array_equal(h._bu, bu)
                checked += 1
    assert checked > 500


def _reference_candidates(planner, p, catch_up):
    """minimum_horizon's candidate frames as NumPy statements (the code before the kernel):
    the boxes and the runs of possible frames."""
    n = planner.n_cap
    targets = planner.targets(p, n)
    boxes = planner.terminal_boxes(targets, catch_up)
    psi0, r0 = planner._state(p)
    lo_reach, hi_reach = planner.reach(psi0, r0, n)
    w = planner.tuning.landing_window_rad
    possible = (
        (boxes[:, 0] <= boxes[:, 1])
        & (boxes[:, 2] <= boxes[:, 3])
        & (lo_reach <= targets[:, 0] + w)
        & (hi_reach >= targets[:, 0] - w)
    )
    possible[0] = False
    ks = np.flatnonzero(possible)
    runs = np.split(ks, np.flatnonzero(np.diff(ks) > 1) + 1) if ks.size else []
    return targets, boxes, [[int(r[0]), int(r[-1])] for r in runs]


@pytest.mark.parametrize("axis", [SERVO, INTEGRATOR], ids=["servo", "integrator"])
def test_candidate_frames_are_the_numpy_ones(axis):
    planner = _planner(axis)
    rng = np.random.default_rng(25)
    lo, hi, R = axis.angle_min_rad, axis.angle_max_rad, axis.max_rate_rad_s
    runs_seen = set()
    for _ in range(400):
        psi = rng.uniform(lo, hi)
        tgt = rng.uniform(lo, hi) if rng.random() < 0.7 else psi + rng.normal(0.0, 0.05)
        rate, trate = rng.uniform(-R, R) * (rng.random() < 0.7), rng.uniform(-0.8 * R, 0.8 * R)
        p = np.array([psi, rate, tgt - psi, trate - rate, rng.normal(0.0, 0.5)])
        catch_up = bool(rng.random() < 0.3)
        targets, boxes, runs = _reference_candidates(planner, p, catch_up)
        ax, tu = planner.axis, planner.tuning
        rb = ax.max_rate_rad_s if catch_up else min(ax.max_rate_rad_s, tu.landing_rate_rad_s)
        psi0, r0 = planner._state(p)
        got_boxes, got_runs = _candidates(
            targets, psi0, r0, *planner.cam, ax.input_bound, ax.max_rate_rad_s, planner.du,
            ax.kind is AxisKind.VELOCITY_SERVO, ax.angle_min_rad, ax.angle_max_rad,
            tu.landing_window_rad, tu.landing_error_rate_rad_s, rb,
        )  # fmt: skip
        np.testing.assert_array_equal(got_boxes, boxes)
        assert got_runs.tolist() == runs, p
        runs_seen.add(len(runs))
    assert {0, 1} <= runs_seen  # unreachable starts and one stretch both occur


def test_plan_column_bounds_are_the_numpy_ones():
    planner = _planner(SERVO)
    rng = np.random.default_rng(26)
    lo_r, hi_r = SERVO.angle_min_rad, SERVO.angle_max_rad
    empty = 0
    for N in (1, 2, 5, 30):
        lp = planner._lp(N)
        for _ in range(200):
            t = rng.uniform(lo_r, hi_r, N)
            side = rng.choice((-1.0, 1.0))
            pb = (t - 0.01, lp.unbounded[1]) if side < 0 else (lp.unbounded[0], t + 0.01)
            if rng.random() < 0.2:
                pb = lp.unbounded
            c = rng.uniform(lo_r, hi_r)
            terminal = (c - 0.02, c + 0.02, -0.1, 0.1)
            # the statements the kernel replaced
            lo = np.maximum(lp._lo_psi, pb[0])
            hi = np.minimum(lp._hi_psi, pb[1])
            lo[-1], hi[-1] = max(lo[-1], terminal[0]), min(hi[-1], terminal[1])
            ok = not np.any(lo > hi)
            got_lo, got_hi = np.full(N + 1, 7.0), np.full(N + 1, 7.0)
            assert (
                _angle_bounds(lp._lo_psi, lp._hi_psi, pb[0], pb[1], terminal, got_lo, got_hi) == ok
            )
            if ok:
                np.testing.assert_array_equal(got_lo, [*lo, terminal[2]])
                np.testing.assert_array_equal(got_hi, [*hi, terminal[3]])
            else:
                empty += 1
    assert 0 < empty < 800
