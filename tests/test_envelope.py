"""The envelope study (``oculomotor study envelope``) on a small grid: its tables follow its
rows, its limits come from the plant and behaviour, and the lost cells are the lost runs."""

from __future__ import annotations

import math

import pyarrow.parquet as pq
import pytest

from oculomotor.research.envelope import (
    IN_WINDOW,
    LOST,
    SCENARIO,
    Limits,
    envelope_study,
    scenario_limits,
)
from oculomotor.research.studies import _scenario


def test_limits_are_the_sinusoid_formulas_and_the_plant_s_bounds():
    lim = scenario_limits(_scenario(SCENARIO))
    # the lab PTU: 300 deg/s^2 and 149 deg/s (its plant file, in steps); pursuit's cap
    assert lim.unit_accel_deg_s2 == pytest.approx(300.0, abs=0.1)
    assert lim.unit_rate_deg_s == pytest.approx(149.2, abs=0.1)
    assert lim.pursuit_accel_deg_s2 == pytest.approx(90.0)
    at = lim.amplitude_at(0.6)
    w = 2 * math.pi * 0.6
    assert at["unit_accel"] * w * w == pytest.approx(lim.unit_accel_deg_s2)
    assert at["unit_rate"] * w == pytest.approx(lim.unit_rate_deg_s)
    # the example: 10 deg at 0.70 Hz needs 193 deg/s^2 and 44 deg/s, within the unit
    assert lim.within_unit(0.70, 10.0) and not lim.within_unit(0.9, 10.0)
    assert not Limits(90.0, 300.0, 40.0).within_unit(0.70, 10.0)  # beyond a slow unit's rate


GRID = {
    "frequencies_hz": (0.3, 1.2),
    "amplitudes_deg": (10.0,),
    "noises_deg": (0.0, 0.02),
    "latencies_frames": (0,),
    "repeat": 2,
    "stream": None,
}


def test_envelope_study_on_a_small_grid(tmp_path):
    res = envelope_study(tmp_path, workers=2, **GRID)
    assert res.figure.stat().st_size > 10_000
    motion = pq.read_table(res.parquets[0]).to_pylist()
    sensor = pq.read_table(res.parquets[1]).to_pylist()
    assert len(motion) == 2 and len(sensor) == 2 * 2
    cells = {(r["frequency_hz"], r["amplitude_deg"]): r for r in res.motion}
    slow, fast = cells[(0.3, 10.0)], cells[(1.2, 10.0)]
    # 0.3 Hz is pursuit's (35 deg/s^2); 1.2 Hz needs 568 deg/s^2, beyond the unit's 300
    assert slow["within_unit"] and not fast["within_unit"]
    assert slow["in_window_median"] == pytest.approx(1.0) and slow["lost"] == 0
    assert fast["lost"] == 1 and fast["in_window_median"] < 0.5
    # each cell is its rows: the lost count and the median of the runs' time in window
    by_f = {r["targets[0].azimuth.frequency_hz"]: r for r in motion}
    assert fast["lost"] == int(by_f[1.2][LOST])
    assert fast["in_window_median"] == pytest.approx(by_f[1.2][IN_WINDOW])
    assert all(r["runs"] == 2 for r in res.sensor)
    assert "| 1.2 | 10 |" in res.markdown and "Camera noise x latency" in res.markdown
    assert (tmp_path / "envelope.md").read_text().strip() == res.markdown.strip()
    # run again: every run is already in the tables, none is run twice
    again = envelope_study(tmp_path, workers=1, **GRID)
    assert sum(r.ran for r in again.reports) == 0 and again.motion == res.motion
