"""The unit's pose an eye sees is the pose at its frame's time, whenever the loop gets to the
frame: a loop that stalls (a file's first import as the run starts, a collection, a busy
machine) must not show the eye a unit that moved on while the target did not.

At the Fig. 4 sinusoid's start the target moves at 38 deg/s: 13 ms of a stall is 0.5 deg,
and the eye, started on its target, took that for a failed pursuit at the first frame and
never held the target again (0.07 of the frames in window; the simulated eye does the same
from 0.5 deg off at t = 0). That was the CI failure of
test_two_factory_units_run_the_two_unit_scenario; these tests make the stalls on purpose.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from oculomotor.hw import realtime
from oculomotor.hw.realtime import run_hw
from oculomotor.scenario import load_scenario
from oculomotor.sim.parts import BaseSink

ROOT = Path(__file__).resolve().parents[1]
ONE_EYE = ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml"
PERIOD_S = 1 / 30


class _Stalls(BaseSink):
    """Stalls the loop: ``start_s`` as the run starts (after the units are on their start
    line), and ``tick_s`` after each tick of ``ticks`` (so the next frame runs late). Keeps
    each frame's pan error of the unit's pose against the target's (deg)."""

    def __init__(self, start_s: float = 0.0, ticks: tuple[int, ...] = (), tick_s: float = 0.0):
        self.start_s, self.ticks, self.tick_s = start_s, ticks, tick_s
        self.errors: dict[int, float] = {}

    def on_start(self, info):
        time.sleep(self.start_s)

    def on_tick(self, tick):
        eye = tick.eyes[0]
        self.errors[tick.tick] = math.degrees(eye.truth[0] - eye.state.pan.angle_rad)
        if tick.tick in self.ticks:
            time.sleep(self.tick_s)


# the [expect] checks of holding the target (the paper's saccade timing near the direction
# changes is its own, and a loaded machine's, not the pose's)
HELD = ("saccades_reacquire", "min_in_window_fraction", "lost")


def _held(ran) -> bool:
    failed = [c for c in ran.checks if c.check in HELD and not c.passed]
    assert ran.ended == "completed" and not failed, (ran.ended, failed)
    return {c.check for c in ran.checks} >= set(HELD)


def _run(stalls: _Stalls):
    scenario = load_scenario(ONE_EYE)
    return run_hw(scenario, {"left": "emulate:factory-d46"}, sinks=[stalls], stream=None)


def test_a_stall_as_the_run_starts_leaves_the_eye_on_its_target():
    """100 ms between the end of the run-up and the first frame (a trace file's first
    import of pyarrow took 70 ms): the eye's first frame still finds the unit on its target,
    and the eye holds it."""
    stalls = _Stalls(start_s=0.1)
    ran = _run(stalls)
    first = min(stalls.errors)
    assert abs(stalls.errors[first]) < 0.25, (first, stalls.errors[first])
    assert _held(ran)


def test_frames_run_late_see_the_unit_where_it_was_at_their_time():
    """Frames run 15 ms late near the target's fastest (t = 0.83 s and 1.67 s, the 0.6 Hz
    sinusoid's zero crossings, 38 deg/s): the pose each sees is its frame's, on the curve of
    its neighbours' (no step of the lateness times the rate, 0.5 deg), and the eye holds
    the target."""
    late = (24, 49)  # the frames after these run a period + 15 ms after them
    stalls = _Stalls(ticks=late, tick_s=PERIOD_S + 0.015)
    ran = _run(stalls)
    e = stalls.errors
    steps = [e[k + 1] - (e[k] + e[k + 2]) / 2 for k in late if {k, k + 1, k + 2} <= set(e)]
    assert steps and all(abs(s) < 0.15 for s in steps), steps
    assert _held(ran)


def test_a_stall_after_the_run_up_leaves_the_first_frame_on_its_target(monkeypatch):
    """The loop stalls 20 ms between the run-up's end and the first frame (0.75 deg of the
    target's motion): the first frame sees the unit where it was at t = 0, and the eye holds
    its target. (A stall longer than a period drops the frames after the first, and the eye,
    whose estimator steps a period a frame, loses the target: not the driver's to mend.)"""
    run_up = realtime._run_up

    def stalled(*args):
        t0 = run_up(*args)
        time.sleep(0.02)
        return t0

    monkeypatch.setattr(realtime, "_run_up", stalled)
    stalls = _Stalls()
    ran = _run(stalls)
    assert min(stalls.errors) == 0 and abs(stalls.errors[0]) < 0.25, stalls.errors.get(0)
    assert _held(ran)
