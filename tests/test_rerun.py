"""The rerun recorder: a recording read back with rerun's own reader holds each eye's mode
timeline exactly as the run's transitions, one row per tick for every scalar series, the 3D
view's entities; ``oculomotor run --rrd`` writes a file only for a run that completed."""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

import oculomotor
from oculomotor.cli import main
from oculomotor.viz.rerun_sink import RerunSink, recording

ROOT = Path(__file__).resolve().parents[1]


def read(path: Path) -> dict[str, dict[str, list]]:
    """Temporal columns per entity path, concatenated over chunks."""
    out: dict[str, dict[str, list]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        if chunk.is_static:
            continue
        cols = out.setdefault(chunk.entity_path, {})
        for name, values in chunk.to_record_batch().to_pydict().items():
            if "RowId" not in name:
                cols.setdefault(name, []).extend(values)
    return out


def seconds(x) -> float:
    return x.total_seconds() if isinstance(x, dt.timedelta) else float(x) / 1e9


@pytest.mark.parametrize(
    "scenario", ["scenarios/paper/sinusoid-0.60hz.toml", "scenarios/head/binocular-sinusoid.toml"]
)
def test_recording_holds_the_run(tmp_path, scenario):
    sc = oculomotor.load_scenario(ROOT / scenario)
    path = tmp_path / "run.rrd"
    rec = recording(sc.name, tuple(e.name for e in sc.eyes), path=str(path))
    res = oculomotor.simulate(sc, sinks=[RerunSink(rec)], stream=None)
    rec.flush()
    rec.disconnect()
    data = read(path)
    n = len(res.t)
    for eye in res.eyes:
        mode = data[f"/head/{eye}/mode"]
        trs = res.transitions_of(eye)
        first = oculomotor.Mode(int(res.eyes[eye].mode[0])).label
        assert len(trs) >= 4
        order = np.argsort(mode["tick"], kind="stable")  # chunks need not come in time order
        got = [(mode["tick"][i], mode["StateChange:state"][i][0]) for i in order]
        assert got == [(0, first)] + [(t.tick, t.target) for t in trs]
        times = sorted(seconds(t) for t in mode["sim_time"])
        assert times == pytest.approx([0.0] + [t.time_s for t in trs], abs=1e-9)
        texts = data[f"/head/{eye}/transitions"]["TextLog:text"]
        assert len(texts) == len(trs) and all(t.cause in x[0] for t, x in zip(trs, texts))
        for series in ("pan/angle_deg", "pan/error_deg", "tilt/target_deg", "horizon/pan"):
            col = data[f"/head/{eye}/{series}"]
            assert sorted(col["tick"]) == list(range(n)), series
        pan = data[f"/head/{eye}/pan/angle_deg"]
        by_tick = dict(zip(pan["tick"], (v[0] for v in pan["Scalars:scalars"]), strict=True))
        np.testing.assert_allclose([by_tick[k] for k in range(n)], np.degrees(res.eyes[eye].pan))
        assert len(data[f"/world/{eye}/camera"]["tick"]) == n
    assert len(data["/world/targets"]["tick"]) == n
    # the coordinator's region timeline: independent at the start, then its changes
    changes = [t for t in res.transitions if t.eye == "head"]
    if len(res.eyes) < 2:
        assert "/head/coordination/mode" not in data
        return
    region = data["/head/coordination/mode"]
    order = np.argsort(region["tick"], kind="stable")
    got = [(region["tick"][i], region["StateChange:state"][i][0]) for i in order]
    assert changes and got == [(0, "independent")] + [(t.tick, t.target) for t in changes]


def test_cli_rrd_writes_the_file_only_for_a_complete_run(tmp_path, capsys, monkeypatch):
    path = tmp_path / "r.rrd"
    scenario = str(ROOT / "scenarios" / "paper" / "accel-140.toml")
    assert main(["run", scenario, "--json", "--rrd", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["recording"] == str(path) and path.stat().st_size > 1000
    assert not list(tmp_path.glob("*.partial"))
    assert "/head/left/mode" in read(path)

    import oculomotor.sim.run as run

    def broken(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "run_rig", broken)
    other = tmp_path / "other.rrd"
    assert main(["run", scenario, "--json", "--rrd", str(other)]) == 130
    assert not other.exists() and not list(tmp_path.glob("other*"))
    capsys.readouterr()
    assert main(["run", scenario, "--rrd", str(tmp_path / "no" / "such" / "x.rrd")]) == 2
    assert "key '--rrd'" in capsys.readouterr().err
