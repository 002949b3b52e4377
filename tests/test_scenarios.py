"""Every scenario runs and its [expect] holds; runs are repeatable; the CLI contract."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.cli import main
from oculomotor.sim.metrics import check_expectations, summary
from oculomotor.sim.run import scenario_laws

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").rglob("*.toml"))
_RESULTS: dict[Path, tuple] = {}


def run(path: Path):
    if path not in _RESULTS:
        sc = oculomotor.load_scenario(path)
        _RESULTS[path] = (sc, oculomotor.simulate(sc))
    return _RESULTS[path]


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_expectations_hold(path):
    sc, res = run(path)
    if path.parent.name == "real" and not sc.expectations:
        # a real-world twin waiting for an eye that holds it: it must run, whole
        assert len(res.t) == round(sc.duration_s / sc.plant.camera.period_s)
        return
    assert sc.expectations, f"{path} has no [expect] checks"
    checks = check_expectations(sc, res)
    failed = [c for c in checks if not c.passed]
    assert not failed, failed


def test_saccade_rate_does_not_decrease_with_acceleration():
    """Among the trackable ones (those that expect the target never lost)."""
    accel = sorted(
        (p for p in SCENARIOS if p.parent.name == "paper" and p.stem.startswith("accel-")
         and not run(p)[1].lost("left")),
        key=lambda p: int(p.stem.split("-")[1]),
    )
    assert len(accel) >= 4
    rates = []
    for p in accel:
        sc, res = run(p)
        rates.append(len(res.saccades("left")) / res.sim_time_s)
    assert all(b >= a for a, b in zip(rates, rates[1:], strict=False)), rates
    assert rates[-1] > rates[0]


def test_low_frequency_needs_no_saccade_high_frequency_does():
    sins = sorted(p for p in SCENARIOS if p.stem.startswith("sinusoid-"))
    assert len(sins) >= 5
    results = [run(p)[1] for p in sins]
    counts = [len(r.saccades("left")) for r in results]
    assert counts[0] == 0 and counts[-1] >= 1
    # at the highest frequency the saccades bring the target back: never lost, in the window
    assert not results[-1].lost("left") and results[-1].in_window_fraction("left") > 0.95


def test_same_seed_identical_arrays():
    path = ROOT / "scenarios" / "paper" / "accel-400.toml"
    sc = oculomotor.load_scenario(path)
    sc = dataclasses.replace(sc, camera=dataclasses.replace(sc.camera,
                                                            noise_rad=math.radians(0.05)))
    laws = scenario_laws(sc, "online")
    a = oculomotor.simulate(sc, laws=laws)
    b = oculomotor.simulate(sc, laws=laws)
    for name, arr in a.eyes["left"].arrays().items():
        np.testing.assert_array_equal(arr, b.eyes["left"].arrays()[name], err_msg=name)
    assert [t.__dict__ for t in a.transitions] == [t.__dict__ for t in b.transitions]
    c = oculomotor.simulate(dataclasses.replace(sc, seed=sc.seed + 1), laws=laws)
    assert not np.array_equal(a.eyes["left"].err_pan, c.eyes["left"].err_pan)


def test_transitions_are_recorded_with_numbers():
    sc, res = run(ROOT / "scenarios" / "paper" / "accel-400.toml")
    causes = [t.cause for t in res.transitions]
    # beyond the unit's acceleration: the saccade is refused at onset (no landing exists)
    assert causes[:2] == ["pursuit_failed", "unreachable"]
    assert res.transitions[1].tick == res.transitions[0].tick
    assert all(type(t.cause) is str and type(t.source) is str for t in res.transitions)
    first = res.transitions[0]
    assert first.source == "smooth_pursuit" and first.target == "saccade"
    assert "pan_v_bar_deg_s2" in first.numbers and first.tick >= 0
    modes = res.eyes["left"].mode
    assert modes[first.tick + 1] == oculomotor.Mode.SCAN  # never moved ballistically


def test_cli_run_json(capsys):
    path = ROOT / "scenarios" / "paper" / "accel-60.toml"
    code = main(["run", str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["passed"] is True
    assert {"scenario", "passed", "sim_time_s", "wall_time_s", "eyes", "expectations"} <= set(out)
    eye = out["eyes"]["left"]
    assert {"saccades", "in_window_fraction", "lost", "time_in_mode_s"} <= set(eye)
    assert set(eye["time_in_mode_s"]) == {"scan", "smooth_pursuit", "saccade", "reacquire"}
    for e in out["expectations"]:
        assert {"check", "passed", "value", "limit"} <= set(e)
    assert out["transitions"] == []  # pursuit alone at 60 deg/s^2


def test_cli_run_json_lists_transitions(capsys):
    path = ROOT / "scenarios" / "paper" / "accel-400.toml"
    main(["run", str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    first = out["transitions"][0]
    assert first["cause"] == "pursuit_failed" and first["eye"] == "left"
    assert {"tick", "time_s", "source", "target", "numbers"} <= set(first)


def test_cli_exit_1_when_an_expectation_fails(tmp_path, capsys):
    src = (ROOT / "scenarios" / "paper" / "accel-400.toml").read_text()
    src = src.replace("lost = true", "lost = false")
    bad = tmp_path / "scenarios" / "x.toml"
    bad.parent.mkdir()
    bad.write_text(src.replace('plant = "ptu-d46-17.5-lab"',
                               f'plant = "{ROOT / "plants" / "ptu-d46-17.5-lab.toml"}"')
                   .replace('behavior = "paper"',
                            f'behavior = "{ROOT / "behaviors" / "paper.toml"}"'))
    assert main(["run", str(bad)]) == 1
    assert "FAILED" in capsys.readouterr().out


def test_summary_matches_result():
    sc, res = run(ROOT / "scenarios" / "paper" / "accel-140.toml")
    s = summary(sc, res, check_expectations(sc, res))
    assert s["eyes"]["left"]["saccades"] == len(res.saccades("left"))
    assert math.isclose(sum(s["eyes"]["left"]["time_in_mode_s"].values()), res.sim_time_s,
                        rel_tol=1e-9, abs_tol=1e-3)


def test_cli_png_figure(tmp_path, capsys):
    out = tmp_path / "fig" / "run.png"
    out.parent.mkdir()  # an output's folder must exist (one rule for every output, issue 27)
    path = ROOT / "scenarios" / "paper" / "accel-140.toml"
    assert main(["run", str(path), "--json", "--png", str(out)]) == 0
    summary_ = json.loads(capsys.readouterr().out)
    assert summary_["figure"] == str(out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_cli_exit_2_when_controllers_cannot_be_built(tmp_path, capsys):
    (tmp_path / "plants").mkdir()
    (tmp_path / "behaviors").mkdir()
    (tmp_path / "scenarios").mkdir()
    for sub, name in (("plants", "ptu-d46-17.5-lab.toml"), ("behaviors", "paper.toml")):
        (tmp_path / sub / name).write_text((ROOT / sub / name).read_text())
    beh = tmp_path / "behaviors" / "paper.toml"
    beh.write_text(beh.read_text().replace("landing_rate_deg_s = 60.0",
                                           "landing_rate_deg_s = 140.0"))
    sc = tmp_path / "scenarios" / "x.toml"
    sc.write_text((ROOT / "scenarios" / "paper" / "accel-60.toml").read_text())
    assert main(["run", str(sc)]) == 2
    err = capsys.readouterr().err
    assert "T_set is not inside the smooth-pursuit feasible set" in err
    assert "landing_rate_deg_s" in err
