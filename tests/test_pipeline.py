"""The run pipeline (:mod:`oculomotor.pipeline`): one object from a scenario to its summary,
and every front end's figures are its figures: ``run --json`` prints its summary, a sweep's
row flattens it, and its files are whole or absent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from oculomotor import load_scenario, simulate
from oculomotor.cli import main
from oculomotor.pipeline import Outputs, RunPlan, to_json
from oculomotor.research.sweep import Param, _flat, plan_sweep, run_spec
from oculomotor.sim.metrics import check_expectations, summary
from oculomotor.sim.parts import BaseSink, SimClock

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "scenarios" / "paper" / "accel-100.toml"  # 1.45 s, one eye
HEAD = ROOT / "scenarios" / "head" / "search-then-track.toml"  # two eyes, camera noise


def _without_wall_time(summ: dict) -> dict:
    return {k: v for k, v in summ.items() if k != "wall_time_s"}


def test_the_summary_is_the_simulators_and_run_json_prints_it(capsys):
    sc = load_scenario(SHORT)
    report = RunPlan(sc).run()
    result = simulate(sc)
    direct = summary(sc, result, check_expectations(sc, result))
    assert _without_wall_time(json.loads(report.json())) == _without_wall_time(
        json.loads(to_json(direct))
    )
    code = main(["run", str(SHORT), "--json"])
    printed = json.loads(capsys.readouterr().out)
    assert _without_wall_time(printed) == _without_wall_time(json.loads(report.json()))
    assert code == report.exit_code
    assert report.table().splitlines()[-1] == ("PASSED" if report.passed else "FAILED")


def test_a_sweep_row_holds_the_pipelines_summary_of_its_run():
    plan = plan_sweep(HEAD, [Param("scenario.duration_s", (4.0,))], repeat=2)
    spec = plan.runs[1]  # a derived seed, not the file's
    row = run_spec(spec)
    sc = load_scenario(HEAD, (*spec.values, ("scenario.seed", spec.seed)))
    report = RunPlan(sc).run()
    want: dict = {}
    for k in ("passed", "sim_time_s", "eyes", "head"):
        _flat(k, report.summary[k], want)
    assert want and {k: row[k] for k in want} == want
    assert row["transitions"] == len(report.summary["transitions"])
    for c in report.checks:
        assert row[f"expect.{c.check}.{c.eye}.passed"] == c.passed


class _Boom(BaseSink):
    def on_tick(self, tick):
        if tick.tick == 10:
            raise RuntimeError("a sink fails mid-run")


def test_files_are_whole_or_absent(tmp_path):
    sc = load_scenario(SHORT)
    outputs = Outputs(trace=tmp_path / "t.parquet", recording=tmp_path / "r.rrd")
    with pytest.raises(RuntimeError, match="mid-run"):
        RunPlan(sc, outputs=outputs, sinks=[_Boom()]).run()
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no file, no .partial
    report = RunPlan(sc, outputs=outputs).run()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.rrd", "t.parquet"]
    assert report.summary["recording"] == str(outputs.recording)
    assert report.summary["trace"] == str(outputs.trace)


def test_a_run_stopped_before_its_end_is_not_checked_and_does_not_pass():
    sc = load_scenario(SHORT)
    plan = RunPlan(sc)
    rig = plan.rig()
    ticks = []

    class _Count(BaseSink):
        def on_tick(self, tick):
            ticks.append(tick.tick)

    ran = plan.drive(
        rig,
        SimClock(rig.period_s, rig.n_ticks),
        [_Count()],
        stop=lambda: "stopped" if len(ticks) == 5 else None,
    )
    assert ran.ended == "stopped" and len(ran.result.t) == 5 and ran.max_tick_s > 0
    report = plan.report(ran, {"extra": 1})
    assert report.checks == [] and not report.passed and report.exit_code == 1
    assert list(report.summary)[-1] == "extra"
    fresh = plan.rig()
    whole = plan.report(plan.drive(fresh, SimClock(fresh.period_s, fresh.n_ticks)))
    assert whole.ended == "completed" and whole.checks
