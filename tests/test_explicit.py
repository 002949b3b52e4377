"""Explicit laws compiled from the project's own CasADi LPs agree with the online solver."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize

from oculomotor.control.cache import DiskCache
from oculomotor.control.explicit import ExplicitLaw, compile_lp
from oculomotor.control.law import LawStatus
from oculomotor.control.problems import OnlineLP, SolveStatus, build_saccades
from oculomotor.models.plant import tracking_model
from oculomotor.scenario import load_behavior, load_plant

ROOT = Path(__file__).resolve().parents[1]
PTU = load_plant(ROOT / "plants" / "ptu-d46-17.5.toml")
PAPER = load_behavior(ROOT / "behaviors" / "paper.toml")
MODEL = tracking_model(PTU.pan, PTU.camera.period_s, PAPER.pursuit.target_speed_time_constant_s)
LOWER = np.array([PTU.pan.angle_min_rad, -2.6, -0.05, -0.3, -0.5])
UPPER = -LOWER


def lp_cost_with_fixed_input(lp, p, iu, u):
    M = lp.matrices()
    g = M.Gp @ p + M.g0
    fin_u, fin_l = np.isfinite(M.ubg), np.isfinite(M.lbg)
    A_ub = np.vstack([M.Gz[fin_u], -M.Gz[fin_l]])
    b_ub = np.concatenate([M.ubg[fin_u] - g[fin_u], -(M.lbg[fin_l] - g[fin_l])])
    bounds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
              for lo, hi in zip(M.lbx, M.ubx, strict=True)]
    bounds[iu] = (u, u)
    res = scipy.optimize.linprog(M.c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    assert res.status == 0, res.message
    return float(res.fun + M.d @ p)


@pytest.fixture(scope="module")
def saccade_n1(tmp_path_factory):
    problems = build_saccades(MODEL, PAPER.saccade, None)
    lp = problems.horizons[0]
    cache = DiskCache(tmp_path_factory.mktemp("cache"))
    compiled = compile_lp(lp, LOWER, UPPER, u_index=lp.labels["u"].start, cache=cache)
    return lp, compiled, cache


def test_explicit_saccade_agrees_with_online(saccade_n1):
    lp, compiled, _ = saccade_n1
    assert compiled.n_regions > 1 and compiled.complete
    law = ExplicitLaw(compiled, horizon=1)
    online = OnlineLP(lp)
    iu = lp.labels["u"].start
    rng = np.random.default_rng(0)
    # sample near the feasible set: states one step before landing
    n_feasible = 0
    bound = PTU.pan.input_bound
    for _ in range(3000):
        p = rng.uniform(LOWER, UPPER)
        p[2] = rng.uniform(-0.03, 0.03)
        p[3] = rng.uniform(-0.15, 0.15)
        p[1] = rng.uniform(-1.2, 1.2)
        sol = online.solve(p)
        u, info = law(p)
        assert (sol.status is SolveStatus.OPTIMAL) == info.feasible, (p, sol.status, info)
        if not info.feasible:
            continue
        n_feasible += 1
        if abs(u - sol.z[iu]) > 1e-6 * bound:
            # LP optimiser not unique: with u_0 fixed to the explicit input the LP must stay
            # feasible and reach the same optimum
            fixed = lp_cost_with_fixed_input(lp, p, iu, u)
            assert abs(fixed - sol.cost) <= 1e-6 * max(1.0, abs(sol.cost)), (fixed, sol.cost)
    assert n_feasible > 200
    assert law(np.array([0.0, 0.0, 0.3, 0.0, 0.0]))[1].status is LawStatus.INFEASIBLE


def test_cache_hit_and_miss(saccade_n1):
    lp, compiled, cache = saccade_n1
    again = compile_lp(lp, LOWER, UPPER, u_index=lp.labels["u"].start, cache=cache)
    assert again.from_cache and again.key == compiled.key and again.complete
    np.testing.assert_array_equal(again.A, compiled.A)
    tuned = dataclasses.replace(PAPER.saccade, landing_window_rad=math.radians(0.4))
    lp2 = build_saccades(MODEL, tuned, None).horizons[0]
    other = compile_lp(lp2, LOWER, UPPER, u_index=lp2.labels["u"].start, cache=cache)
    assert not other.from_cache and other.key != compiled.key


def test_cli_compile_builds_then_hits_the_cache(tmp_path, capsys):
    from oculomotor.cli import main

    scenario = ROOT / "scenarios" / "paper" / "accel-60.toml"
    args = ["compile", str(scenario), "--laws", "saccade", "--max-n", "1",
            "--cache", str(tmp_path)]
    assert main(args) == 0
    first, progress = capsys.readouterr()
    assert "saccade-N1-pan" in first and " new " in first and "yes" in first
    assert "tree s" in first and "point-location tree" in progress and "regions in" in progress
    assert main(args) == 0
    second, progress = capsys.readouterr()
    assert " hit " in second and " new " not in second
    assert "point-location tree" not in progress  # the tree came from the cache too
    assert list(tmp_path.glob("saccade_N1-*.npz"))


def test_tree_and_hull_are_cached_with_the_law(saccade_n1, tmp_path, monkeypatch):
    """The point-location tree is built once per law and cached; a cached tree answers as
    the built one, and an entry that does not fit the regions is rebuilt, not trusted."""
    import oculomotor.control.explicit._explicit as explicit

    _, compiled, _ = saccade_n1
    cache = DiskCache(tmp_path)
    built = ExplicitLaw(compiled, horizon=1, tree_cache=cache)
    assert len(list(tmp_path.glob("*-tree-*.npz"))) == 1
    calls = []
    real = explicit.HyperplaneTree

    def counting(*args, **kwargs):
        calls.append("arrays" in kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(explicit, "HyperplaneTree", counting)
    loaded = ExplicitLaw(compiled, horizon=1, tree_cache=cache)
    assert calls == [True]  # loaded from the cache, not built
    assert loaded.part.hull_b.size == built.part.hull_b.size > 0
    rng = np.random.default_rng(4)
    for p in rng.uniform(LOWER, UPPER, (500, 5)) * np.array([1, 0.5, 0.05, 0.3, 1]):
        assert loaded(p) == built(p)
    # an entry that does not fit the regions is not trusted (the compiled search does not
    # check bounds): regions it does not have, a child out of range, truncated leaves
    [entry] = tmp_path.glob("*-tree-*.npz")
    with np.load(entry) as data:
        good = {k: data[k] for k in data.files if k != "__meta__"}
    key = explicit.cache_key(explicit.TREE_VERSION, compiled.key)
    p = np.array([0.0, 0.1, 0.01, 0.0, 0.0])
    for name, bad in [
        ("lcand", good["lcand"] + compiled.n_regions),
        ("root", np.array(10**6)),
        ("lptr", good["lptr"][:-1]),
        ("hull_a", good["hull_a"][:, :2]),
    ]:
        cache.store(f"{compiled.name}-tree", key, {**good, name: bad}, {"tree": "x"})
        calls.clear()
        again = ExplicitLaw(compiled, horizon=1, tree_cache=cache)
        assert calls[-1] is False, name  # refused, then built from the vertices
        assert again(p) == built(p)


def test_nan_parameter_is_infeasible_not_nan(saccade_n1):
    _, compiled, _ = saccade_n1
    for clip in (False, True):
        law = ExplicitLaw(compiled, horizon=1, clip=clip)
        u, info = law(np.array([0.0, np.nan, 0.0, 0.0, 0.0]))
        assert info.status is LawStatus.INFEASIBLE and u == 0.0
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        law(np.zeros(4))


def test_incomplete_build_is_backed_by_the_online_lp(saccade_n1):
    """A build stopped early has holes; with a backstop a feasible parameter in a hole is
    solved online (never reported infeasible), and the selection then goes law by law."""
    lp, full, _ = saccade_n1
    part = compile_lp(lp, LOWER, UPPER, u_index=lp.labels["u"].start, max_regions=3)
    assert not part.complete and part.n_regions < full.n_regions
    law = ExplicitLaw(part, horizon=1, backstop=OnlineLP(lp))
    reference = ExplicitLaw(full, horizon=1)
    rng = np.random.default_rng(5)
    holes = 0
    for p in rng.uniform(LOWER, UPPER, (2000, 5)) * np.array([1, 0.5, 0.05, 0.3, 1]):
        u, info = law(p)
        u_ref, info_ref = reference(p)
        assert info.status is info_ref.status, p
        if info.feasible:
            assert abs(info.cost - info_ref.cost) <= 1e-6 * max(1.0, abs(info_ref.cost))
            holes += law.locate(p) < 0
    assert holes > 0 and law.backstop_calls >= holes


def test_native_output_leaves_stdout_and_drops_only_the_licence_notice(capfd):
    """What native solvers print during a build must not reach stdout (it may carry JSON);
    qpOASES's licence notice (printed per solver object) is dropped, anything else is kept."""
    import os

    from oculomotor.control.explicit import native_stdout_to_stderr

    notice = (
        "\nqpOASES -- An Implementation of the Online Active Set Strategy.\n"
        "Copyright (C) 2007-2015 by Hans Joachim Ferreau, Andreas Potschka,\n\n"
        "qpOASES is distributed under the terms of the \nGNU Lesser General Public License 2.1"
        " ... See the GNU Lesser General Public License for more details.\n\n"
    )
    with native_stdout_to_stderr():
        os.write(1, notice.encode())
        os.write(1, b"solver warning: something real\n")
        print(notice)  # CasADi sends some native output through Python's sys.stdout
        print("python-level warning")
    out, err = capfd.readouterr()
    assert out == ""
    assert "solver warning: something real" in err and "python-level warning" in err
    assert "qpOASES" not in err


def test_region_vertices_from_the_solver_match_an_independent_enumeration(saccade_n1):
    """compile_lp keeps the vertices the solver found (its Qhull call per region, mapped from
    its scaled coordinates); they equal a fresh enumeration of each stored region. The box
    is off-centre, so the map's offset matters."""
    from oculomotor.control.polytope import region_vertices

    lp = saccade_n1[0]
    lo, hi = LOWER * np.array([1, 1, 0.5, 1, 1]), UPPER * np.array([0.5, 1, 1, 0.5, 1])
    compiled = compile_lp(lp, lo, hi, u_index=lp.labels["u"].start)
    assert compiled.n_regions > 10
    for i in range(compiled.n_regions):
        A, b = compiled.region(i)
        mine = compiled.verts[compiled.vptr[i] : compiled.vptr[i + 1]]
        ref = region_vertices(A, b, lo, hi)
        assert ref is not None and mine.shape[0] > 0, i
        dist = np.linalg.norm(mine[:, None, :] - ref[None, :, :], axis=2)
        assert dist.min(axis=1).max() < 1e-8 and dist.min(axis=0).max() < 1e-8, i


def test_lifted_region_vertices_span_the_free_parameters():
    """A parameter the problem ignores makes each region a cylinder over the box: its
    vertices are the solver's vertices at every corner along the free parameters."""
    from oculomotor.control.mpqp._solver import Region, _lift
    from oculomotor.control.polytope import region_vertices

    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [1.0, 1.0]])
    b = np.array([1.0, 0.5, 1.0, 0.0, 1.5])
    V = region_vertices(A, b, np.array([-0.5, 0.0]), np.array([1.0, 1.0]))
    reg = Region(A, b, np.zeros((1, 2)), np.zeros(1), (), None, None, V)
    used, lower, upper = np.array([0, 2]), np.array([-0.5, -3.0, 0.0]), np.array([1.0, 2.0, 1.0])
    lifted = _lift(reg, used, lower, upper)
    ref = region_vertices(lifted.A, lifted.b, lower, upper)
    assert lifted.V.shape == ref.shape == (2 * V.shape[0], 3)
    np.testing.assert_allclose(np.unique(lifted.V.round(9), axis=0),
                               np.unique(ref.round(9), axis=0))
