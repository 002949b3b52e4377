"""The default tuning's explicit laws, checked against the online LPs they were compiled from.

For every law an eye uses (pursuit, saccade horizons N = 1..n_max; pan and tilt where they
differ): 10,000 parameters sampled in the LP's feasible set (hit-and-run, independent of the
explicit solution) all fall in a region, and the explicit input agrees with the online one, or,
where the LP's optimiser is not unique, is feasible with the online optimal cost; parameters
outside the feasible set are reported infeasible. The minimum-time selection picks the online
smallest feasible horizon on 1,000 samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.control.cache import DiskCache
from oculomotor.control.explicit import ExplicitLaw, compile_lp
from oculomotor.control.law import LawStatus
from oculomotor.control.laws import LawKind, compile_jobs
from oculomotor.control.problems import OnlineLP, SolveStatus
from oculomotor.peers.compare import fixed_input_cost  # the reference LP, first input fixed
from oculomotor.sim.run import scenario_laws
from tests.feasible import sample_feasible

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
N_FEASIBLE = 10_000
N_OUTSIDE = 1_000
TOL = 1e-6


@pytest.fixture(scope="module")
def compiled(default_law_cache):
    cache = DiskCache(default_law_cache)
    b = SCENARIO.behavior
    jobs = compile_jobs(SCENARIO.plant, b.pursuit, b.saccade)
    return [
        (job, compile_lp(job.lp, job.lower, job.upper, u_index=job.u_index, cache=cache))
        for job in jobs
    ]


def test_every_default_law_compiles_complete(compiled):
    labels = {job.label for job, _ in compiled}
    n_max = SCENARIO.behavior.saccade.n_max
    # the eye needs no fallback law: beyond K_nmax the minimum-time plan takes over
    assert "pursuit-pan" in labels and "fallback-pan" not in labels
    assert {f"saccade-N{N}-pan" for N in range(1, n_max + 1)} <= labels
    for job, c in compiled:
        assert c.complete and c.n_regions >= 1, job.label


@pytest.mark.parametrize(
    "label",
    ["pursuit-pan", "saccade-N1-pan", "saccade-N2-pan", "saccade-N3-pan",
     "saccade-N1-tilt", "saccade-N2-tilt", "saccade-N3-tilt"],
)  # fmt: skip
def test_coverage_and_agreement(compiled, label):
    found = [(j, c) for j, c in compiled if j.label == label]
    if not found:
        pytest.skip(f"{label} is shared with another axis's law")
    job, c = found[0]
    law = ExplicitLaw(c, job.horizon, clip=job.kind is LawKind.FALLBACK, tree_cache=DiskCache())
    online = OnlineLP(job.lp)
    M = job.lp.matrices()
    bound = job.lp.ubx[job.u_index]
    rng = np.random.default_rng(7)
    P = sample_feasible(job.lp, job.lower, job.upper, N_FEASIBLE, rng)
    missing, disagree, tie_checked = [], [], 0
    for p in P:
        if law.locate(p) < 0:  # in no region (a backstop would hide it: ask the regions)
            missing.append(p)
            continue
        u, info = law(p)
        sol = online.solve(p)
        assert sol.status is SolveStatus.OPTIMAL, (label, p, sol.raw_status)
        u_on = float(sol.z[job.u_index])
        if abs(u - u_on) <= TOL * bound:
            continue
        tie_checked += 1
        cost = fixed_input_cost(M, p, job.u_index, u)
        if cost is None or abs(cost - sol.cost) > TOL * max(1.0, abs(sol.cost)):
            disagree.append((p, u, u_on, cost, sol.cost))
    assert not missing, f"{label}: {len(missing)} feasible samples in no region, e.g. {missing[0]}"
    assert not disagree, f"{label}: {len(disagree)} disagreements, e.g. {disagree[0]}"
    # outside: uniform samples in the box that the online LP finds infeasible
    Q = rng.uniform(job.lower, job.upper, (N_OUTSIDE, job.lower.size))
    outside = 0
    for q in Q:
        if online.solve(q).status is SolveStatus.INFEASIBLE:
            outside += 1
            assert law.locate(q) < 0 and law(q)[1].status is LawStatus.INFEASIBLE, (label, q)
    if job.kind is not LawKind.FALLBACK:  # the fallback is feasible everywhere
        assert outside > 0, f"{label}: no infeasible sample drawn; the box is the feasible set?"


def test_minimum_time_selection_matches_online(compiled):
    rng = np.random.default_rng(11)
    explicit = scenario_laws(SCENARIO, "explicit", stream=None).axes
    online = scenario_laws(SCENARIO, "online").axes
    n_max = SCENARIO.behavior.saccade.n_max
    for axis, name in enumerate(("pan", "tilt")):
        # the selection over K_1..K_nmax (what the plan of mintime extends beyond K_nmax)
        ex, on = explicit[axis].saccade.near, online[axis].saccade.near
        lp3 = next(j for j, _ in compiled if j.label == f"saccade-N{n_max}-{name}")
        # half inside K_{n_max} (all horizons get exercised), half anywhere in the domain
        P = np.vstack(
            [
                sample_feasible(lp3.lp, lp3.lower, lp3.upper, 500, rng),
                rng.uniform(*on.domain, (500, 5)),
            ]
        )
        seen = set()
        for p in P:
            feas = on.feasible_horizons(p)
            want = (
                0
                if on.problems.t_set.contains(p[:4])
                else next((N for N, f in enumerate(feas, start=1) if f), None)
            )
            got = ex.horizon_at(p)
            assert got == want, (axis, p, got, want, feas)
            seen.add(want)
            # the one compiled call equals the selection law by law, answer for answer
            (u, info), (u_ref, info_ref) = ex(p), ex._call_by_law(p)
            assert info == info_ref and abs(u - u_ref) <= 1e-12, (p, info, info_ref)
        assert {1, 2, 3, None} <= seen, seen


@pytest.mark.parametrize("stem", ["sinusoid-0.60hz", "accel-180"])
def test_explicit_and_online_runs_agree(compiled, stem):
    """The default (explicit) run is the online run: same transitions, same trajectory."""
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / f"{stem}.toml")
    ex = oculomotor.simulate(sc)
    on = oculomotor.simulate(sc, backend="online")
    key = [(t.tick, t.source, t.target, t.cause) for t in ex.transitions]
    assert key == [(t.tick, t.source, t.target, t.cause) for t in on.transitions]
    assert len(ex.saccades("left")) >= 1
    np.testing.assert_allclose(ex.eyes["left"].pan, on.eyes["left"].pan, atol=1e-6, rtol=0)


def test_cli_run_online_and_explicit(compiled, capsys):
    import json

    from oculomotor.cli import main

    path = str(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
    assert main(["run", path, "--json"]) == 0
    explicit = json.loads(capsys.readouterr().out)
    assert main(["run", path, "--json", "--online"]) == 0
    online = json.loads(capsys.readouterr().out)
    assert explicit["eyes"]["left"]["saccades"] == online["eyes"]["left"]["saccades"] >= 1


def test_unknown_backend_is_a_clear_error():
    with pytest.raises(oculomotor.ConfigError, match="backend"):
        oculomotor.simulate(SCENARIO, backend="fast")


def _brute_force(parts, p, landing, domain, tol):
    """The law table's answer by exhaustive search (no tree, no hull, no packing): the first
    law, and in it the lowest-indexed region, holding the clipped and pinned parameter."""
    if np.any(np.isnan(p)):
        return -1, -1, 0.0
    if landing is not None:
        H, h = landing
        if np.all(H @ p[: H.shape[1]] <= h + 1e-9):
            return -2, -1, 0.0
    q0 = p if domain is None else np.clip(p, *domain)
    for k, part in enumerate(parts):
        q = q0.copy()
        q[part.pinned] = 0.5 * (part.lower + part.upper)[part.pinned]
        if part.clip:
            q = np.clip(q, part.lower, part.upper)
        elif np.any(q < part.lower) or np.any(q > part.upper):
            continue
        worst = np.maximum.reduceat(part.A @ q - part.b, part.rptr[:-1])
        holding = np.flatnonzero(worst <= tol)
        if holding.size:
            r = int(holding[0])
            return k, r, float(part.u_gain[r] @ q + part.u_offset[r])
    return -1, -1, 0.0


def test_law_tables_equal_an_exhaustive_search(compiled):
    """The compiled kernel (tree descent, hull test, packed buffers) answers as an exhaustive
    search over every region does, for single laws and the stacked minimum-time selection,
    inside and around their boxes."""
    laws = scenario_laws(SCENARIO, "explicit", stream=None)
    rng = np.random.default_rng(5)
    for axis in laws.axes:
        sel = axis.saccade.near
        fallback = [] if sel.fallback is None else [sel.fallback.part]
        cases = [
            (axis.pursuit.table, [axis.pursuit.part], None, None,
             axis.pursuit.compiled.lower, axis.pursuit.compiled.upper),
            (sel.table, [h.part for h in sel.horizons] + fallback,
             (sel.t_set.H, sel.t_set.h), sel.domain, *sel.domain),
        ]  # fmt: skip
        for table, parts, landing, domain, lo, hi in cases:
            span = hi - lo
            # K_nmax: every horizon inside
            near = parts[-1 - len(fallback)] if len(parts) > 1 else parts[0]
            X = np.vstack(
                [
                    rng.uniform(lo - 0.2 * span, hi + 0.2 * span, (1000, lo.size)),
                    rng.uniform(near.lower, near.upper, (1000, lo.size)),
                ]
            )
            seen = set()
            for x in X:
                k, r, u, _ = table.evaluate(x)
                assert table.kernel_call(x)[:2] == (k, u)
                bk, br, bu = _brute_force(parts, x, landing, domain, table._tol)
                assert (k, r) == (bk, br), x
                assert abs(u - bu) <= 1e-9 * max(1.0, abs(bu)), x
                seen.add(k)
            assert len(seen) >= 2, seen  # found and not found, or several horizons
