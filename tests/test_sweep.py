"""Sweeps (``oculomotor sweep``, :mod:`oculomotor.research.sweep`): values over the files,
the plan refused before anything runs, the same table from the process pool and from Dask,
resumption, error rows."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from oculomotor import load_scenario
from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.research.sweep import (
    Param,
    parse_param,
    plan_sweep,
    read_rows,
    run_sweep,
)
from oculomotor.scenario.overrides import parse_key

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "scenarios" / "paper" / "accel-100.toml"  # 1.45 s, one eye
# 3 accelerations x 2 v_max, the second v_max beyond what the unit can hold (its laws cannot
# be built: every run of it must be an error row, and the others must still run)
PARAMS = (
    Param("targets[0].azimuth.acceleration_deg_s2", (60.0, 100.0, 140.0)),
    Param("behavior.pursuit.v_max_deg_s2", (30.0, 2000.0)),
)


def _table(path: Path):
    return pq.read_table(path).drop(["wall_time_s"])


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "pool.parquet"
    plan = plan_sweep(SHORT, PARAMS, repeat=2, backend="online")
    report = run_sweep(plan, out, workers=2, stream=None)
    return plan, out, report


# ------------------------------------------------------------------ keys, values, plan
def test_keys_name_the_file_they_set():
    assert parse_key("targets[0].azimuth.frequency_hz") == (
        "scenario",
        ("targets", 0, "azimuth", "frequency_hz"),
    )
    assert parse_key("behavior.pursuit.v_max_deg_s2") == ("behavior", ("pursuit", "v_max_deg_s2"))
    assert parse_key("plant.axes.pan.max_accel_steps_s2") == (
        "plant",
        ("axes", "pan", "max_accel_steps_s2"),
    )
    for bad in ("", "a..b", "targets[x]", "behavior", "0abc"):
        with pytest.raises(ConfigError):
            parse_key(bad)


def test_values_read_as_toml_or_bare_words():
    p = parse_param('behavior.scan.policy=chameleon,"human",owl')
    assert p.values == ("chameleon", "human", "owl")
    p = parse_param("x.y=1, -2.5,true,[1, 2]")
    assert p.values == (1, -2.5, True, [1, 2])
    for bad in ("novalue", "k=", "k=1,,2"):
        with pytest.raises(ConfigError, match="--param"):
            parse_param(bad)


def test_overrides_reach_all_three_files():
    sc = load_scenario(
        SHORT,
        {
            "targets[0].azimuth.acceleration_deg_s2": 120.0,
            "behavior.pursuit.window_deg": 4.0,
            "plant.axes.pan.max_accel_steps_s2": 3000,
        },
    )
    assert sc.targets[0].azimuth.acceleration_rad_s2 == pytest.approx(2.0943951)
    assert sc.behavior.pursuit.window_rad == pytest.approx(0.0698131701)
    assert sc.plant.pan.max_accel_rad_s2 == pytest.approx(3000 * 185.1428 / 3600 * 0.01745329252)
    # the files themselves are untouched
    assert load_scenario(SHORT).behavior.pursuit.window_rad == pytest.approx(0.0523598776)


@pytest.mark.parametrize(
    ("param", "named"),
    [
        ("targets[0].azimuth.acceleration_dg_s2=1,2", "targets[0].azimuth.acceleration_dg_s2"),
        ("behavior.pursuit.v_max_deg_s2=30,fast", "behavior.pursuit.v_max_deg_s2"),
        ("plant.axes.pan.max_accel_steps_s2=-5", "plant.axes.pan.max_accel_steps_s2"),
        ("targets[4].range_m=2", "targets[4].range_m"),
        ("scenario.seed=1,2", "scenario.seed"),
    ],
)
def test_a_bad_param_is_refused_before_anything_runs(tmp_path, capsys, param, named):
    out = tmp_path / "s.parquet"
    code = main(["sweep", str(SHORT), "--param", param, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert f"--param {named}" in err
    assert not out.exists() and not Path(str(out) + ".partial.jsonl").exists()
    assert "sweep:" not in err  # no progress bar: nothing started


def test_seeds_are_paired_across_combinations_and_differ_across_repeats():
    plan = plan_sweep(SHORT, PARAMS, repeat=3, backend="online")
    by_repeat: dict[int, set[int]] = {}
    for run in plan.runs:
        by_repeat.setdefault(run.repeat, set()).add(run.seed)
    assert all(len(s) == 1 for s in by_repeat.values())
    assert len({next(iter(s)) for s in by_repeat.values()}) == 3
    unique = plan_sweep(SHORT, PARAMS, repeat=3, backend="online", unique_seeds=True)
    assert len({r.seed for r in unique.runs}) == len(unique.runs)
    assert len({r.run_id for r in plan.runs}) == len(plan.runs)
    # runs that share a tuning share its laws: 2 v_max values, 2 tunings for 18 runs
    assert sorted(plan.tunings.values()) == [9, 9]


def test_auto_picks_online_for_short_work_and_explicit_for_long():
    short = plan_sweep(SHORT, PARAMS[:1], repeat=1, backend="auto")
    assert {r.backend for r in short.runs} == {"online"}
    long = plan_sweep(SHORT, PARAMS[:1], repeat=20, backend="auto")
    assert {r.backend for r in long.runs} == {"explicit"}


# ------------------------------------------------------------------ running
def test_rows_one_per_run_with_swept_columns_and_error_rows(pool_sweep):
    plan, out, report = pool_sweep
    rows = pq.read_table(out).to_pylist()
    assert report.ran == len(rows) == len(plan.runs) == 12
    for row, spec in zip(rows, plan.runs, strict=True):
        assert row["run_id"] == spec.run_id and row["seed"] == spec.seed
        assert row["targets[0].azimuth.acceleration_deg_s2"] == dict(spec.values)[PARAMS[0].key]
        if row["behavior.pursuit.v_max_deg_s2"] == 2000.0:
            assert row["status"] == "error"
            assert "ControllerBuildError" in row["error"] and "v_max" in row["error"]
        else:
            assert row["status"] in ("ok", "failed") and row["error"] is None
            assert row["eyes.left.saccades"] >= 0
            assert row["sim_time_s"] == pytest.approx(1.4667, abs=0.04)
            assert "research.isi_mean_s" in row
    assert report.errors == 6


def test_a_second_invocation_runs_nothing(pool_sweep, tmp_path):
    plan, out, _ = pool_sweep
    before = _table(out)
    again = run_sweep(plan, out, workers=2, stream=None)
    assert again.ran == 0 and again.skipped == len(plan.runs)
    assert _table(out).equals(before)


def test_dask_local_cluster_gives_the_same_table(pool_sweep, tmp_path):
    pytest.importorskip("dask.distributed")
    plan, out, _ = pool_sweep
    dask_out = tmp_path / "dask.parquet"
    report = run_sweep(plan, dask_out, dask_local=2, stream=None)
    assert report.ran == len(plan.runs)
    assert _table(dask_out).equals(_table(out))


def test_an_interrupted_sweep_resumes_from_its_partial_rows(pool_sweep, tmp_path):
    plan, out, _ = pool_sweep
    done = pq.read_table(out).to_pylist()
    resumed = tmp_path / "resumed.parquet"
    partial = Path(str(resumed) + ".partial.jsonl")
    # four rows finished, then the process died while writing the fifth line
    partial.write_text("".join(json.dumps(r) + "\n" for r in done[:4]) + json.dumps(done[4])[:20])
    assert len(read_rows(resumed)) == 4
    report = run_sweep(plan, resumed, workers=1, stream=None)
    assert report.skipped == 4 and report.ran == 8
    assert not partial.exists()
    assert _table(resumed).equals(_table(out))


def test_cli_sweep_prints_a_summary(tmp_path, capsys):
    out = tmp_path / "cli.parquet"
    code = main(
        [
            "sweep",
            str(SHORT),
            "--param",
            "targets[0].azimuth.acceleration_deg_s2=60,100",
            "--out",
            str(out),
            "--workers",
            "1",
            "--backend",
            "online",
            "--json",
        ]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    assert summary["ran"] == 2 and summary["errors"] == 0
    assert pq.read_table(out).num_rows == 2


def test_linked_keys_vary_together():
    p = parse_param("targets[0].azimuth.acceleration_deg_s2+scenario.duration_s=100:1.45,200:0.85")
    assert p.keys == ("targets[0].azimuth.acceleration_deg_s2", "scenario.duration_s")
    assert p.values == ((100, 1.45), (200, 0.85))
    plan = plan_sweep(SHORT, [p], repeat=1, backend="online")
    assert [dict(r.values) for r in plan.runs] == [
        {"targets[0].azimuth.acceleration_deg_s2": 100, "scenario.duration_s": 1.45},
        {"targets[0].azimuth.acceleration_deg_s2": 200, "scenario.duration_s": 0.85},
    ]
    with pytest.raises(ConfigError, match="joined by ':'"):
        parse_param("a.b+c.d=1:2,3")
