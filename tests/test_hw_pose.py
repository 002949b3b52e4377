"""A position poll answered late is a reading whose time is not known: the unit may have read
its position any time between the query's arrival and its reply. Where the reading is off the
pose by no more than the motion over that lag, it is no evidence against the pose: it
corrects nothing and is not counted as a prediction error. A reading further off is
evidence, however late (a unit that slipped, a replug), and is taken.

Measured on a loaded machine, before: polls 4-6 ms late read 3-5 steps ahead at 730
steps/s, and once corrected the next poll was as far off the other way (p99 0.39 deg, the
issue asks under 0.2)."""

from __future__ import annotations

import itertools
import time

from oculomotor.hw.d46 import Axis, AxisMotion
from oculomotor.hw.driver import PtuDriver
from oculomotor.hw.emulator import Emulator, forget, register
from oculomotor.hw.motion import MotionModel
from tests.test_hw_faults import _sinusoid

_names = itertools.count()


def _cruising(v: float) -> MotionModel:
    m = MotionModel()
    m.axes[Axis.PAN] = AxisMotion(0.0, v, 0.0, enforce=False)
    m.instant[Axis.PAN] = AxisMotion(0.0, v, 0.0, enforce=False)
    return m


def test_a_late_reading_ahead_along_the_motion_is_explained_by_its_lag():
    m = _cruising(730.0)  # at t = 1 s: 730 steps, going on at 730 steps/s
    assert m.explained_by_lag(Axis.PAN, 1.0, 734, 0.005)  # read 5 ms late: 3.65 steps on
    assert not m.explained_by_lag(Axis.PAN, 1.0, 734, 0.0)  # on time: 4 steps off
    assert not m.explained_by_lag(Axis.PAN, 1.0, 727, 0.005)  # behind: no lag explains it
    assert not m.explained_by_lag(Axis.PAN, 1.0, 745, 0.005)  # beyond the motion over it
    m = _cruising(-730.0)
    assert m.explained_by_lag(Axis.PAN, 1.0, -734, 0.005)
    assert not m.explained_by_lag(Axis.PAN, 1.0, -727, 0.005)


def test_late_polls_are_not_counted_and_a_real_error_is_still_taken():
    """Replies 10 ms late while the unit follows a sinusoid: the polls read on time are
    counted as answered too late to use, and none moves the pose further than a poll on time
    could; then the unit's axis is put 40 steps off (a slip) and the replies come 30 ms late:
    the next poll takes it, and the pose follows the unit."""
    name = f"pose-{next(_names)}"
    emu = register(name, Emulator(baud=9600, profile="factory-d46"))
    try:
        with PtuDriver(f"ptuemu://{name}", baudrate=9600, poll_interval_s=0.2) as d:
            _sinusoid(d, 1.0)
            d.clear_prediction_errors()
            emu.faults.reply_delay_s = 0.01
            _sinusoid(d, 1.5)
            assert d.stats.polls_untimed >= 3, d.stats
            # what was taken is within what a poll on time tells nothing from
            assert all(abs(e) <= 1.5 for e in d.prediction_errors()[Axis.PAN]), d.stats
            emu.faults.reply_delay_s = 0.03  # later still than the recent polls
            with emu._cond:
                motion = emu.axes[Axis.PAN].motion
                motion.advance(emu.now())
                motion.position += 40
            _sinusoid(d, 1.0)
            errors = d.prediction_errors()[Axis.PAN]
            assert any(abs(e) > 30 for e in errors), errors  # the slip, taken late
            t = time.monotonic()
            with emu._cond:
                true = emu.axes[Axis.PAN].motion.at(emu.to_emu(t))[0]
            assert abs(d.predicted(t)[Axis.PAN][0] - true) < 8
    finally:
        forget(name)


def test_the_trace_carries_the_line_budget_and_the_pose_error(tmp_path):
    """``hw --trace``: each eye's row of a frame has the share of the frame's line time its
    unit's bytes took each way, and the pose's prediction error at a poll read in the frame
    (null in the others), with their units in the file's metadata beside the others'."""
    import json

    import pyarrow.parquet as pq

    from oculomotor import load_scenario
    from oculomotor.hw.emulator import emulator_for
    from oculomotor.hw.realtime import run_hw
    from oculomotor.pipeline import Outputs
    from oculomotor.sim.frames import METADATA_KEY
    from tests.test_hw_run import ONE_EYE

    path = tmp_path / "hw.parquet"
    emulator_for("pose-trace")
    try:
        ran = run_hw(
            load_scenario(ONE_EYE),
            {"left": "ptuemu://pose-trace"},
            duration_s=2.0,
            outputs=Outputs(trace=path),
            stream=None,
        )
    finally:
        forget("pose-trace")
    table = pq.read_table(path)
    units = json.loads(table.schema.metadata[METADATA_KEY])["units"]
    assert units["line_out_fraction"] == "1" and units["pose_error_pan_deg"] == "deg"
    rows = table.to_pylist()
    assert len(rows) == len(ran.result.t)
    budget = [r["line_out_fraction"] for r in rows if r["line_out_fraction"] is not None]
    assert len(budget) >= len(rows) - 1 and all(0 <= b < 1 for b in budget), budget
    assert sum(budget) > 0.1 * len(budget)  # a speed pair, 16 of 32 characters, most frames
    errors = [r["pose_error_pan_deg"] for r in rows if r["pose_error_pan_deg"] is not None]
    n = ran.summary["hardware"]["units"]["left"]["prediction_error_deg"]["pan"]["n"]
    assert 5 <= len(errors) <= n and all(abs(e) < 0.5 for e in errors), (errors, n)
