"""The fast online backend (DAQP, set up once per LP) answers as the HiGHS online laws do.

For the default tuning's pursuit and minimum-time saccade laws: on a few hundred parameters
inside each LP's feasible set (hit-and-run, :mod:`tests.feasible`) and as many drawn anywhere
in its box (most of them infeasible), both solvers agree on feasibility, on the horizon, and
on the optimal cost (within 1e-6); where the first inputs differ (an LP optimiser need not be
unique), the DAQP input fixed in the LP reaches the HiGHS optimal cost.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.control.law import LawStatus
from oculomotor.control.laws import Backend, LawKind, compile_jobs, online_solver
from oculomotor.control.problems import (
    DaqpLP,
    OnlineLP,
    OnlineMinTimeSaccadeLaw,
    OnlinePursuitLaw,
    SolveStatus,
    build_pursuit,
    build_saccades,
)
from oculomotor.models.plant import tracking_model
from tests.feasible import sample_feasible
from tests.test_explicit_laws import fixed_input_cost

pytest.importorskip("daqp")

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
TOL = 1e-6
N_EACH = 200


@pytest.fixture(scope="module")
def jobs():
    b = SCENARIO.behavior
    return compile_jobs(SCENARIO.plant, b.pursuit, b.saccade)


def _params(job, rng):
    inside = sample_feasible(job.lp, job.lower, job.upper, N_EACH, rng)
    anywhere = rng.uniform(job.lower, job.upper, (N_EACH, job.lower.size))
    return np.vstack([inside, anywhere])


def _same_cost(a: float, b: float) -> bool:
    return abs(a - b) <= TOL * max(1.0, abs(b))


def test_daqp_lp_agrees_with_highs_on_every_default_lp(jobs):
    rng = np.random.default_rng(3)
    for job in jobs:
        fast, ref = DaqpLP(job.lp), OnlineLP(job.lp)
        M = job.lp.matrices()
        bound = job.lp.ubx[job.u_index]
        infeasible = 0
        for p in _params(job, rng):
            a, b = fast.solve(p), ref.solve(p)
            assert a.status is b.status, (job.label, p, a.raw_status, b.raw_status)
            if b.status is not SolveStatus.OPTIMAL:
                infeasible += 1
                continue
            assert _same_cost(a.cost, b.cost), (job.label, p, a.cost, b.cost)
            u = float(a.z[job.u_index])
            if abs(u - b.z[job.u_index]) > TOL * bound:
                fixed = fixed_input_cost(M, p, job.u_index, u)
                assert fixed is not None and _same_cost(fixed, b.cost), (job.label, p, u)
        assert 0 < infeasible < 2 * N_EACH, (job.label, infeasible)


@pytest.fixture(scope="module")
def pan_problems():
    b = SCENARIO.behavior
    model = tracking_model(
        SCENARIO.plant.pan, SCENARIO.plant.camera.period_s, b.pursuit.target_speed_time_constant_s
    )
    pursuit = build_pursuit(model, b.pursuit)
    return pursuit, build_saccades(model, b.saccade, pursuit)


def test_daqp_pursuit_law_answers_as_the_highs_law(jobs, pan_problems):
    pursuit, _ = pan_problems
    fast = OnlinePursuitLaw(pursuit, solver=DaqpLP)
    ref = OnlinePursuitLaw(pursuit)
    job = next(j for j in jobs if j.kind is LawKind.PURSUIT)
    statuses = set()
    for p in _params(job, np.random.default_rng(5)):
        (u, info), (_, info_ref) = fast(p), ref(p)
        assert info.status is info_ref.status and info.horizon == info_ref.horizon, p
        statuses.add(info.status)
        if info.feasible:
            assert _same_cost(info.cost, info_ref.cost), (p, info, info_ref)
        else:
            assert u == 0.0 and info.cost == np.inf
    assert statuses == {LawStatus.OPTIMAL, LawStatus.INFEASIBLE}


def test_daqp_saccade_selection_answers_as_the_highs_one(jobs, pan_problems):
    _, saccades = pan_problems
    fast = OnlineMinTimeSaccadeLaw(saccades, fallback=False, solver=DaqpLP)
    ref = OnlineMinTimeSaccadeLaw(saccades, fallback=False)
    n_max = SCENARIO.behavior.saccade.n_max
    job = next(j for j in jobs if j.label == f"saccade-N{n_max}-pan")
    horizons = set()
    for p in _params(job, np.random.default_rng(9)):
        info, info_ref = fast(p)[1], ref(p)[1]
        assert info.status is info_ref.status and info.horizon == info_ref.horizon, p
        horizons.add(info.horizon)
        if info.status is LawStatus.OPTIMAL:
            assert _same_cost(info.cost, info_ref.cost), (p, info, info_ref)
    assert {1, 2, 3, None} <= horizons, horizons


def test_online_backend_is_daqp_and_highs_stays_reachable():
    assert online_solver(Backend.ONLINE) is DaqpLP
    assert online_solver("online-highs") is OnlineLP
    laws = oculomotor.sim.run.scenario_laws(SCENARIO, "online")
    assert isinstance(laws.pan.pursuit._solver, DaqpLP)


@pytest.fixture(scope="module")
def recorded():
    """The pursuit and saccade parameters of the pan axis, in the order a run of the paper
    scenario asks them (the explicit laws' run, both eyes interleaved)."""
    from oculomotor.bench import Recording
    from oculomotor.sim.run import scenario_laws, simulate

    laws = scenario_laws(SCENARIO, "explicit")
    rec = laws.replace_laws(lambda axis, kind, law: Recording(law))
    simulate(SCENARIO, laws=rec)
    pan = rec.axes[0]
    return pan.pursuit.calls, pan.saccade.calls


def test_warm_started_daqp_agrees_with_highs_on_recorded_inputs(recorded, pan_problems):
    """On a run's own inputs, in their order (each solve starts from the last one's active
    set), the DAQP laws answer as the HiGHS laws; and they do start warm (fewer iterations)."""
    pursuit, saccades = pan_problems
    pursuit_calls, saccade_calls = recorded
    assert len(pursuit_calls) > 100 and len(saccade_calls) > 20
    laws = (
        (OnlinePursuitLaw(pursuit, solver=DaqpLP), OnlinePursuitLaw(pursuit), pursuit_calls),
        (
            OnlineMinTimeSaccadeLaw(saccades, fallback=False, solver=DaqpLP),
            OnlineMinTimeSaccadeLaw(saccades, fallback=False),
            saccade_calls,
        ),
    )
    for fast, ref, calls in laws:
        for p in calls:
            info, info_ref = fast(p)[1], ref(p)[1]
            assert info.status is info_ref.status and info.horizon == info_ref.horizon, p
            if info.feasible:
                assert _same_cost(info.cost, info_ref.cost), (p, info, info_ref)
    solver = OnlinePursuitLaw(pursuit, solver=DaqpLP)._solver
    model = solver._model
    iterations: dict[bool, list[int]] = {True: [], False: []}

    class Counting:  # DAQP's model, its iterations kept
        update = model.update

        def solve(self):
            out = model.solve()
            iterations[solver.warm].append(out[3]["iterations"])
            return out

    solver._model = Counting()
    for warm in (False, True):
        solver.warm = warm
        solver.reset()
        for p in pursuit_calls:
            solver.solve(p)
    assert np.median(iterations[True]) * 5 < np.median(iterations[False]), iterations


def test_reset_replays_a_warm_started_law_bit_identically(recorded, pan_problems):
    """After reset() a warm-started law answers a sequence as a fresh one does, bit for bit,
    whatever it solved before (each run starts with reset_laws)."""
    from oculomotor.control.law import reset_laws
    from oculomotor.sim.run import scenario_laws

    pursuit, _ = pan_problems
    calls = recorded[0]
    fresh = OnlinePursuitLaw(pursuit, solver=DaqpLP)
    used = OnlinePursuitLaw(pursuit, solver=DaqpLP)
    for p in calls[::-3]:  # another history first
        used(p)
    used.reset()
    for p in calls:
        (u, info), (v, info_v) = fresh(p), used(p)
        assert u == v and info == info_v, p
    # a run's laws: every online law and its solvers are reset by reset_laws
    laws = scenario_laws(SCENARIO, "online")
    assert reset_laws([laws]) == 4
    for axis in laws.axes:
        assert axis.pursuit._solver._cold
        assert all(s._cold for s in axis.saccade.near._solvers)
