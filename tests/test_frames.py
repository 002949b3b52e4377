"""A run as a data frame: ``SimResult.to_arrow()`` / ``to_pandas()`` / ``to_polars()`` are the
table the Parquet trace holds (``pd.read_parquet`` of a trace equals ``to_pandas()`` of its
run), with the file's metadata (scenario, its file's hash, seed, version, units) and nulls,
not empty strings, where a value does not exist."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

import oculomotor
from oculomotor.pipeline import Outputs, RunPlan
from oculomotor.sim.frames import METADATA_KEY, UNITS, metadata_of

pd = pytest.importorskip("pandas")

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("rel", ["paper/accel-100.toml", "head/binocular-sinusoid.toml"])
def test_the_trace_read_by_pandas_is_the_result_as_a_frame(tmp_path, rel):
    sc = oculomotor.load_scenario(ROOT / "scenarios" / rel)
    trace = tmp_path / "t.parquet"
    report = RunPlan(sc, outputs=Outputs(trace=trace), stream=None).run()
    meta = metadata_of(sc)
    frame = report.result.to_pandas(meta)
    read = pd.read_parquet(trace)
    pd.testing.assert_frame_equal(read, frame, check_exact=True)
    stored = json.loads(pq.read_schema(trace).metadata[METADATA_KEY])
    assert stored == meta == frame.attrs
    assert stored["scenario"] == sc.name and stored["seed"] == sc.seed
    assert stored["scenario_sha256"] == hashlib.sha256(Path(sc.source).read_bytes()).hexdigest()
    assert stored["oculomotor_version"] == oculomotor.__version__
    assert stored["units"]["pan_rate_deg_s"] == "deg/s" and set(stored["units"]) == set(UNITS)
    assert report.result.to_arrow(meta).equals(pq.read_table(trace))
    if len(sc.eyes) == 1:  # no coordinator: nulls, never ''
        assert read["coordination"].isna().all()
    else:
        assert set(read["coordination"]) <= {"independent", "synchronous"}


def test_to_polars_where_installed():
    polars = pytest.importorskip("polars")
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "accel-60.toml")
    frame = oculomotor.simulate(sc, stream=None).to_polars()
    assert isinstance(frame, polars.DataFrame) and frame.height == round(sc.duration_s * 30)
