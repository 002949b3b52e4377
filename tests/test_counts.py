"""Honest counts: a saccade refused at onset (``unreachable``, 0 s spent) is counted apart from
the saccades made, in the summary, its table and the report; a sweep's summary counts the whole
table it leaves, and says whose ``[expect]`` judged its conditions (``--expect``)."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from oculomotor import load_scenario
from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.pipeline import RunPlan
from oculomotor.research.report import ReportRow, markdown
from oculomotor.research.sweep import Param, parse_expect, plan_sweep, run_sweep
from oculomotor.sim.metrics import finished_saccade_table

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"


@pytest.fixture(scope="module")
def refused_run():
    """accel-400: beyond the unit's acceleration, its one saccade is refused at onset."""
    return RunPlan(load_scenario(PAPER / "accel-400.toml"), backend="online").run()


def test_a_saccade_refused_at_onset_is_not_a_saccade(refused_run):
    res = refused_run.result
    assert [t.cause for t in res.transitions[:2]] == ["pursuit_failed", "unreachable"]
    assert res.saccades("left") == []
    assert res.refused_saccades("left") == [res.transitions[0]]
    eye = refused_run.summary["eyes"]["left"]
    assert eye["saccades"] == 0 and eye["saccades_refused"] == 1
    assert finished_saccade_table(res) == []  # nothing for the main sequence either
    head, row = refused_run.table().splitlines()[2:4]
    assert "refused" in head and row.split()[1:3] == ["0", "1"]


def test_the_report_table_has_a_refused_column(refused_run):
    eyes = refused_run.summary["eyes"]
    row = ReportRow("accel-400", "x.toml", "passed", eyes, [], None, None, 1.0)
    lines = markdown([row], "x").splitlines()
    header = [c.strip() for c in lines[4].split("|")]
    cells = [c.strip() for c in lines[6].split("|")]
    assert cells[header.index("saccades")] == "0" and cells[header.index("refused")] == "1"


# ------------------------------------------------------------------ sweeps
ACCEL = "targets[0].azimuth.acceleration_deg_s2"


def test_expect_items_are_parsed_and_refused_by_name():
    assert parse_expect([]) == ("base", {})
    assert parse_expect(["none"]) == ("none", {})
    assert parse_expect(["60=a.toml", "100.0=b.toml"]) == (
        "per-condition",
        {"60": "a.toml", "100.0": "b.toml"},
    )
    for bad in (["nothing"], ["60="], ["60=a.toml", "60=b.toml"]):
        with pytest.raises(ConfigError, match="--expect"):
            parse_expect(bad)
    with pytest.raises(ConfigError, match=r"--expect.*none for \['100'\]"):
        plan_sweep(PAPER / "accel-100.toml", [Param(ACCEL, (60, 100))], expect=["60=x.toml"])


def test_each_condition_is_judged_by_its_own_file(tmp_path):
    files = [f"60={PAPER / 'accel-60.toml'}", f"140={PAPER / 'accel-140.toml'}"]
    plan = plan_sweep(
        PAPER / "accel-100.toml", [Param(ACCEL, (60, 140))], backend="online", expect=files
    )
    assert plan.expect == "per-condition" and "each condition's own file" in plan.describe()
    assert [Path(s.expect).name for s in plan.runs] == ["accel-60.toml", "accel-140.toml"]
    out = tmp_path / "own.parquet"
    report = run_sweep(plan, out, workers=1, stream=None)
    rows = pq.read_table(out).to_pylist()
    assert [r["expect"] for r in rows] == ["accel-60.toml", "accel-140.toml"]
    # 60 deg/s^2 is tracked by pursuit alone: accel-60's max_saccades = 0 judges it (the
    # swept file's min_saccades = 1 would fail it)
    assert rows[0]["expect.max_saccades.left.passed"] is True
    assert (
        "expect.min_saccades.left.passed" not in rows[0]
        or rows[0]["expect.min_saccades.left.passed"] is None
    )
    assert rows[1]["expect.min_saccades.left.passed"] is True
    assert [r["status"] for r in rows] == ["ok", "ok"]
    base = plan_sweep(PAPER / "accel-100.toml", [Param(ACCEL, (60,))], backend="online")
    assert base.runs[0].run_id != plan.runs[0].run_id  # another judge: another run
    assert report.summary()["expect"] == "per-condition" and report.summary()["ok"] == 2


def test_a_sweep_summary_counts_the_whole_table(tmp_path, capsys):
    out = tmp_path / "sweep.parquet"
    common = ["sweep", str(PAPER / "accel-100.toml"), "--out", str(out), "--workers", "1",
              "--backend", "online", "--json", "--expect", "none"]  # fmt: skip
    assert main([*common, "--param", f"{ACCEL}=60"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert main([*common, "--param", f"{ACCEL}=60,100"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert first["rows"] == first["ran"] == 1
    assert second["ran"] == 1 and second["skipped_already_done"] == 1
    assert second["rows"] == second["ok"] == 2 and second["expect"] == "none"
    assert all(k == k.lower() and " " not in k and "/" not in k for k in second)
    assert second["runs_per_s"] > 0
