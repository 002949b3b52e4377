"""Faults a hardware run survives, and the closed-loop pose (issue 23): the emulator's drawn
line faults and the ``--ptu emulate:PROFILE+KEY=VALUE`` spec; the observer's pose on a unit
whose speed changes are instant (no ramp, unlike the driver's first model) within 0.2 deg
at 9600 baud; a reset unit (echo on again) initialised again; a run with a unit replugged
mid-run and another on a line that loses and garbles replies goes on to its end, each fault
and recovery a transition."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from oculomotor import load_scenario
from oculomotor.errors import ConfigError
from oculomotor.hw.d46 import Axis
from oculomotor.hw.driver import PtuDriver
from oculomotor.hw.emu.faults import GARBAGE, Faults
from oculomotor.hw.emulated import emulator_args
from oculomotor.hw.emulator import Emulator, emulator_for, forget, register
from oculomotor.hw.realtime import run_hw
from oculomotor.hw.watch import UNIT_FAULT, UNIT_RECOVERED
from oculomotor.sim.parts import BaseSink
from tests.test_hw_run import TWO_UNITS

_names = itertools.count()
DEG_PER_STEP = 185.1428 / 3600


def test_drawn_faults_are_each_replys_and_repeatable():
    assert Faults(lost=1.0).draw("*") == (None, 0.0)
    assert Faults(garbled=1.0).draw("*")[0] == GARBAGE.decode("latin-1")
    assert Faults(late=1.0, late_s=1.5).draw("* 12") == ("* 12\r\n", 1.5)
    a, b = (Faults(lost=0.3, garbled=0.3, late=0.3, seed=7) for _ in range(2))
    assert [a.draw("*") for _ in range(50)] == [b.draw("*") for _ in range(50)]
    assert Faults().draw("*") == ("*\r\n", 0.0)


def test_the_emulate_spec_takes_faults_and_refuses_what_it_does_not_know():
    assert emulator_args("emulate", "left") == ("manual", [])
    profile, args = emulator_args("emulate:factory-d46+lost=0.05+seed=3+replug-at=4", "left")
    assert profile == "factory-d46"
    assert args == ["--fault", "lost=0.05", "--seed", "3", "--replug-at", "4"]
    for bad in ("emulate:nope", "emulate+late=2", "emulate+lost=1.5", "emulate+seed=x"):
        with pytest.raises(ConfigError, match="--ptu"):
            emulator_args(bad, "left")


def _sinusoid(d: PtuDriver, seconds: float) -> None:
    t0 = time.monotonic()
    for k in range(round(seconds * 30)):
        d.set_velocity(math.radians(40) * math.cos(2 * math.pi * 0.6 * k / 30), 0.0)
        time.sleep(max(0.0, t0 + (k + 1) / 30 - time.monotonic()))


def test_the_pose_of_a_unit_without_ramps_is_within_0_2_deg_at_9600():
    """factory-d46 changes speed at once; the driver's first hypothesis ramps (off by up to
    100 steps, 5 deg, at a 40 deg/s step). The first informative poll moves the pose to the
    instant hypothesis; from then on each poll's error (measured less predicted) is within
    0.2 deg at p99."""
    name = f"faults-{next(_names)}"
    register(name, Emulator(baud=9600, profile="factory-d46"))
    with PtuDriver(f"ptuemu://{name}", baudrate=9600, poll_interval_s=0.2) as d:
        _sinusoid(d, 1.0)
        assert d.instant_seen[Axis.PAN]
        d.clear_prediction_errors()
        _sinusoid(d, 3.0)
        errors = np.abs(d.prediction_errors()[Axis.PAN]) * DEG_PER_STEP
        assert len(errors) >= 8, d.stats
        assert np.percentile(errors, 99) < 0.2, errors
        assert d.stats.late_replies == 0 and d.stats.faults == 0


def test_a_reset_unit_is_initialised_again():
    """A unit unplugged and plugged back in comes back with its factory settings (echo on):
    the first reply with an echo is a fault whose recovery is the whole init."""
    name = f"faults-{next(_names)}"
    emu = register(name, Emulator(baud=9600, profile="factory-d46"))
    with PtuDriver(f"ptuemu://{name}", baudrate=9600, poll_interval_s=0.2) as d:
        _sinusoid(d, 0.3)
        emu.unplug()
        time.sleep(0.3)
        emu.power_cycle(home=False)
        emu.replug()
        assert emu.echo
        _sinusoid(d, 1.5)
        assert d.healthy and d.stats.recoveries == 1, d.stats.errors
        assert "it was reset" in d.stats.errors[-1]
        assert not emu.echo and not emu.verbose


class _Replug(BaseSink):
    def __init__(self, emu: Emulator, at: int):
        self.emu, self.at, self.done = emu, at, False

    def on_tick(self, tick):
        if tick.tick >= self.at and not self.done:
            self.done = True
            self.emu.unplug()
            time.sleep(0.3)  # the loop stalls with it: a frame or so late
            self.emu.power_cycle(home=False)
            self.emu.replug()


def test_a_run_goes_on_through_a_replug_and_a_bad_line():
    names = (f"faults-left-{next(_names)}", f"faults-right-{next(_names)}")
    left, right = (emulator_for(n) for n in names)
    right.faults.lost = right.faults.garbled = 0.03
    right.faults.reseed(5)
    try:
        urls = {"left": f"ptuemu://{names[0]}", "right": f"ptuemu://{names[1]}"}
        scenario = load_scenario(TWO_UNITS)
        run = run_hw(scenario, urls, sinks=[_Replug(left, 90)], stream=None)
    finally:
        for n in names:
            forget(n)
    assert run.ended == "completed", run.ended
    hw = [tr for tr in run.result.transitions if tr.cause in (UNIT_FAULT, UNIT_RECOVERED)]
    mine = [tr for tr in hw if tr.eye == "left"]
    assert [tr.cause for tr in mine] == [UNIT_FAULT, UNIT_RECOVERED], hw
    assert mine[0].target == "halted" and mine[1].source == "halted"
    units = run.summary["hardware"]["units"]
    assert units["left"]["recoveries"] == 1 and 0 < units["left"]["fault_s"] < 2.0
    assert units["right"]["lost_replies"] + units["right"]["late_replies"] > 0
    assert run.summary["hardware"]["halted"] == {"left": True, "right": True}


def test_hw_check_probes_a_unit_and_says_what_it_found(capsys):
    from oculomotor.cli import main

    name = f"faults-{next(_names)}"
    register(name, Emulator(baud=9600, profile="factory-d46"))
    try:
        assert main(["hw", "--check", f"ptuemu://{name}", "--json"]) == 0
    finally:
        forget(name)
    import json

    found = json.loads(capsys.readouterr().out)
    assert found["axes"]["pan"]["speed_bounds_steps_s"][0] == 31  # the floor it cannot lower
    assert found["axes"]["pan"]["limits_steps"] == [-3090, 3090]
    assert found["speed_changes"]["pan"] == "instant"
    assert found["move"]["moved_deg"] > 0.3
    # back where it started, to within a frame of the move's speed (the two legs are timed
    # by the host's clock)
    from oculomotor.hw.check import MOVE_DEG_S

    frame_steps = MOVE_DEG_S / 30.0 / (185.1428 / 3600.0)
    assert abs(found["move"]["pan_steps"][2] - found["move"]["pan_steps"][0]) <= frame_steps + 1
    assert found["prediction_error_max_deg"]["pan"] < 0.5
    assert main(["hw", "--check", "ptuemu://nowhere?baud=x"]) in (2, 3)


def test_the_slew_ends_where_a_read_says_on_a_line_with_late_replies():
    """A unit without ramps, 10 % of its replies 1.5 s late (seeded): the slew to a start pose
    40 deg away ends there as measured, not as predicted. The prediction's first hypothesis
    ramps and lags an instant speed change by v^2 / 2a (361 steps from rest to 2902
    steps/s); no periodic poll fits between the slew's commands, and after a late reply the
    run's own polls wait for it (1.5 s): the run started, and pursued, on a pose off by
    12.5 deg (the two-unit scenario, seeds 1 and 2)."""
    from oculomotor.hw.realtime import _open_units, _slew

    name = f"faults-{next(_names)}"
    emu = register(name, Emulator(baud=9600, profile="factory-d46"))
    emu.faults.late = 0.1
    emu.faults.reseed(1)
    plant = load_scenario(TWO_UNITS).plant
    try:
        units = _open_units({"left": f"ptuemu://{name}"}, 9600, plant)
        try:
            goal = math.radians(40.0)
            _slew(units, {"left": (goal, 0.0)}, plant.camera.period_s, 15.0)
            off_deg = abs(emu.position(Axis.PAN) * DEG_PER_STEP - 40.0)
            predicted = math.degrees(units["left"].state().pan.angle_rad)
        finally:
            units["left"].close()
    finally:
        forget(name)
    assert off_deg < 0.3, (off_deg, predicted)


def test_a_poll_between_frames_gives_up_by_the_next_frames_command(monkeypatch):
    """A periodic poll whose reply is late (seeded, 20 % of replies 1.5 s late) waits no
    longer than the next frame's velocity pair: waiting out the reply timeout (113 ms at 9600
    baud) held three frames' pairs behind it, and a saccade went on at its old rate for
    them (10 % late replies: an eye lost in the two-unit scenario)."""
    from oculomotor.hw.worker import PtuWorker

    took: list[float] = []
    poll = PtuWorker.do_periodic_poll

    def timed(self):
        t0 = time.monotonic()
        try:
            return poll(self)
        finally:
            took.append(time.monotonic() - t0)

    monkeypatch.setattr(PtuWorker, "do_periodic_poll", timed)
    name = f"faults-{next(_names)}"
    emu = register(name, Emulator(baud=9600, profile="factory-d46"))
    try:
        with PtuDriver(f"ptuemu://{name}", baudrate=9600, poll_interval_s=0.2) as d:
            emu.faults.late = 0.2
            emu.faults.reseed(3)
            took.clear()
            _sinusoid(d, 4.0)
            missed = d.stats.polls_missed
    finally:
        forget(name)
    assert missed > 0 and len(took) > missed, (missed, took)
    assert max(took) < 1 / 30 + 0.02, sorted(took)[-5:]
