"""``oculomotor run --trace FILE.parquet``: one row per eye and tick with the documented
columns, equal to the run's arrays; nothing is left behind by an interrupted run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

import oculomotor
from oculomotor.cli import main
from oculomotor.sim.sinks import ParquetTraceSink

ROOT = Path(__file__).resolve().parents[1]
HEAD = ROOT / "scenarios" / "head" / "binocular-sinusoid.toml"


def test_trace_rows_equal_the_run(tmp_path):
    sc = oculomotor.load_scenario(HEAD)
    path = tmp_path / "t.parquet"
    sink = ParquetTraceSink(path, rows_per_group=100)  # several row groups
    res = oculomotor.simulate(sc, sinks=[sink], stream=None)
    table = pq.read_table(path)
    assert tuple(table.column_names) == ParquetTraceSink.COLUMNS
    assert table.num_rows == len(res.t) * len(res.eyes)
    assert pq.ParquetFile(path).num_row_groups > 1
    d = table.to_pydict()
    for eye, tr in res.eyes.items():
        rows = [i for i, e in enumerate(d["eye"]) if e == eye]
        assert [d["tick"][i] for i in rows] == list(range(len(res.t)))
        for col, arr in (("pan_deg", tr.pan), ("tilt_rate_deg_s", tr.tilt_rate),
                         ("target_pan_deg", tr.target_pan), ("err_tilt_deg", tr.err_tilt)):  # fmt: skip
            np.testing.assert_allclose([d[col][i] for i in rows], np.degrees(arr), err_msg=col)
        np.testing.assert_array_equal([d["horizon_pan"][i] for i in rows], tr.horizon_pan)
        np.testing.assert_array_equal([d["visible"][i] for i in rows], tr.visible)
        modes = [oculomotor.Mode(int(m)).label for m in tr.mode]
        assert [d["mode"][i] for i in rows] == modes
    assert not list(tmp_path.glob("*.partial"))


def test_cli_trace(tmp_path, capsys, monkeypatch):
    path = tmp_path / "run.parquet"
    assert main(["run", str(HEAD), "--json", "--trace", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["trace"] == str(path)
    assert pq.read_table(path).num_rows == 2 * 300

    import oculomotor.sim.run as run

    real = run.run_rig

    def interrupted(rig, clock, sinks=(), **kwargs):
        real(rig, clock, (), **kwargs)  # the trace never sees an end
        for s in sinks:
            if isinstance(s, ParquetTraceSink):
                s.on_start(oculomotor.RunInfo("x", 1 / 30, 1, ("left",)))
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "run_rig", interrupted)
    other = tmp_path / "other.parquet"
    assert main(["run", str(HEAD), "--json", "--trace", str(other)]) == 130
    assert not list(tmp_path.glob("other*"))
