"""``oculomotor hw``: the scenario's charts and laws in real time against emulated PTU-D46
units (their own processes, real pseudo-terminals, 9600 baud), and the run's safety: a fault
or Ctrl-C stops the run and leaves every unit halted."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest

from oculomotor import load_scenario
from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.hw.d46 import Axis
from oculomotor.hw.emulator import emulator_for, forget
from oculomotor.hw.realtime import (
    command_latency_s,
    parse_assignments,
    run_hw,
    unit_settings,
)
from oculomotor.hw.watch import GIVE_UP_S, UNIT_FAULT, UNIT_RECOVERED
from oculomotor.sim.parts import BaseSink, WallClock

ROOT = Path(__file__).resolve().parents[1]
# the Fig. 4 sinusoid on the paper robot's two units, each eye on its own
TWO_UNITS = ROOT / "scenarios" / "hw" / "two-units-sinusoid.toml"
ONE_EYE = ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml"


def test_two_emulated_units_run_a_paper_scenario_and_are_left_halted(capsys):
    """10 s of the Fig. 4 sinusoid on two emulated units, in real time, each eye on its own:
    the scenario's own [expect] holds as it does in simulation, and both units end at rest
    after a halt. (Its twin with synchronous saccades, head/binocular-sinusoid.toml, met its
    [expect] in 9 of 10 runs: the coordinator's joined saccades can chain on units that
    differ a little, a weakness asymmetric heads show in simulation too; not a test until
    that is fixed.)"""
    code = main(["hw", str(TWO_UNITS), "--ptu", "left=emulate,right=emulate", "--json"])
    out = json.loads(capsys.readouterr().out)
    hw = out["hardware"]
    assert hw["ended"] == "completed" and hw["ticks"] == 300
    assert out["passed"] and code == 0, [e for e in out["expectations"] if not e["passed"]]
    assert {e["check"] for e in out["expectations"]} >= {"min_in_window_fraction", "lost"}
    assert hw["halted"] == {"left": True, "right": True}
    for name, final in hw["emulated_units_final"].items():
        assert final["pan_speed_steps_s"] == 0 and final["tilt_speed_steps_s"] == 0, name
        assert final["halts"] >= 1 and final["last_commands"][-1] == "H", name
        assert final["commands"] > 300  # a velocity command (or two) per frame
        unit = hw["units"][name]
        # the link fits the frame: at 9600 baud a command pair is ~17 ms of a 33 ms frame
        assert unit["link_mean_ms"] < 33.3 and unit["timeouts"] == 0 and unit["faults"] == 0
    assert hw["dropped_frames"] <= 3


class _Stop(BaseSink):
    """Raises KeyboardInterrupt (a Ctrl-C) or calls ``action`` at tick ``at``."""

    def __init__(self, at: int, action=None):
        self.at = at
        self.action = action
        self.fired_at: float | None = None

    def on_tick(self, tick):
        if tick.tick >= self.at and self.fired_at is None:  # a dropped frame may skip `at`
            self.fired_at = tick.time_s
            if self.action is None:
                raise KeyboardInterrupt
            self.action()


@pytest.fixture
def two_inprocess_units():
    names = ("hwrun-left", "hwrun-right")
    emus = [emulator_for(n) for n in names]
    yield {"left": f"ptuemu://{names[0]}", "right": f"ptuemu://{names[1]}"}, emus
    for n in names:
        forget(n)


def _at_rest(emu) -> bool:
    return emu.velocity(Axis.PAN) == 0 and emu.velocity(Axis.TILT) == 0


def test_ctrl_c_stops_the_run_and_halts_every_unit(two_inprocess_units):
    urls, emus = two_inprocess_units
    scenario = load_scenario(TWO_UNITS)
    stop = _Stop(45)
    run = run_hw(scenario, urls, sinks=[stop], stream=None)
    assert run.ended == "interrupted"
    assert run.result.t[-1] == stop.fired_at  # every tick up to the interrupt, kept
    assert not run.summary["passed"] and run.checks == []
    assert run.summary["hardware"]["halted"] == {"left": True, "right": True}
    for emu in emus:
        assert "H" in emu.commands(executed_only=True)[-3:]
        assert _at_rest(emu)


class _SlowStart(BaseSink):
    """A sink that takes ``delay_s`` to start (a recorder opening its file, say) and keeps
    each eye's pan error to its target at the first frame."""

    def __init__(self, delay_s: float):
        self.delay_s = delay_s
        self.first: dict[str, float] = {}

    def on_start(self, info):
        time.sleep(self.delay_s)

    def on_tick(self, tick):
        if not self.first:
            self.first = {e.name: e.state.pan.angle_rad - e.truth[0] for e in tick.eyes}


def test_the_first_frame_meets_the_units_on_their_flying_start(two_inprocess_units):
    """The units run up to pass their start poses at the target's rates at t = 0; the first
    frame is taken then, however long the run's setup takes (a sink slow to start here). Set
    up after the run-up, frame 0 found the units 0.25 s x 37.6 deg/s = 9 deg past the target,
    and a longer setup under load (~60 ms) was enough to start the eye with a saccade that
    never landed."""
    urls, _ = two_inprocess_units
    scenario = load_scenario(TWO_UNITS)
    slow = _SlowStart(0.25)
    run = run_hw(scenario, urls, sinks=[slow, _Stop(3)], stream=None)
    assert run.ended == "interrupted" and set(slow.first) == {"left", "right"}
    for name, error in slow.first.items():
        assert abs(error) < math.radians(0.5), (name, math.degrees(error))


def test_a_unit_that_stops_answering_ends_the_run_and_halts_the_other(two_inprocess_units):
    """Unplugged for good: the fault is a transition of that eye within a second (its eye
    halted, the other going on), the run ends when the unit has not come back within
    GIVE_UP_S, and every unit that can be told is halted."""
    urls, (left, right) = two_inprocess_units
    scenario = load_scenario(TWO_UNITS)
    unplugged = []

    def unplug():
        right.unplug()
        unplugged.append(time.monotonic())

    t0 = time.monotonic()
    run = run_hw(scenario, urls, sinks=[_Stop(30, unplug)], stream=None)
    took = time.monotonic() - unplugged[0]
    assert run.ended.startswith("fault: right"), run.ended
    faults = [tr for tr in run.result.transitions if tr.cause == UNIT_FAULT]
    assert [tr.eye for tr in faults] == ["right"] and faults[0].target == "halted"
    assert faults[0].tick < 30 + 30  # detected within a second of frames
    assert not [tr for tr in run.result.transitions if tr.eye == "left" and tr.tick > 30
                and tr.cause in (UNIT_FAULT, UNIT_RECOVERED)]  # fmt: skip
    assert len(run.result.t) < 30 + 30 + GIVE_UP_S * 30  # then given up on
    assert took < GIVE_UP_S + 3.0, took  # bounded: typed error, halt, shutdown
    assert run.summary["hardware"]["halted"]["left"] is True
    assert run.summary["hardware"]["halted"]["right"] is False  # it could not be told
    assert _at_rest(left) and left.commands(executed_only=True)[-1] == "H"
    assert time.monotonic() - t0 < 30


def test_units_are_set_to_the_plant_and_their_command_latency():
    scenario = load_scenario(ONE_EYE)
    plant = scenario.plant
    plain = unit_settings(plant)
    assert plain["accel_steps_s2"] == {Axis.PAN: 5833, Axis.TILT: 5833}
    assert plain["upper_speed_steps_s"] == {Axis.PAN: 2902, Axis.TILT: 2902}
    Ts = plant.camera.period_s
    timed = unit_settings(plant, Ts, 9600)
    factor = Ts / (Ts - command_latency_s(9600))
    assert timed["accel_steps_s2"][Axis.PAN] == round(5833 * factor)
    with pytest.raises(ConfigError, match="--baud"):
        unit_settings(plant, Ts, 1200)


def test_the_wall_clock_drops_frames_it_cannot_run_on_time():
    clock = WallClock(0.02, 10)
    ticks = []
    for k, t in clock:
        ticks.append((k, t))
        if k == 2:
            time.sleep(0.07)  # a slow frame: the next three are gone, not run late
    ks = [k for k, _ in ticks]
    assert ks[:3] == [0, 1, 2] and ks[-1] == 9 and len(ks) < 10
    assert clock.dropped == 10 - len(ks)
    assert all(t == pytest.approx(k * 0.02) for k, t in ticks)


@pytest.mark.parametrize(
    ("ptu", "message"),
    [
        ("left", "EYE=VALUE"),
        ("middle=/dev/null", "expected an eye of the scenario"),
        ("left=a,left=b", "twice"),
    ],
)
def test_bad_unit_assignments_are_refused_naming_the_option(capsys, ptu, message):
    code = main(["hw", str(ONE_EYE), "--ptu", ptu])
    err = capsys.readouterr().err
    assert code == 2 and "--ptu" in err and message in err


def test_every_eye_needs_a_unit_and_an_unopenable_port_is_named(capsys):
    code = main(["hw", str(TWO_UNITS), "--ptu", "left=emulate"])
    assert code == 2 and "none for ['right']" in capsys.readouterr().err
    code = main(["hw", str(ONE_EYE), "--ptu", "left=/dev/does-not-exist"])
    err = capsys.readouterr().err
    assert code == 2 and "--ptu" in err and "/dev/does-not-exist" in err


def test_assignments_parse():
    assert parse_assignments("left=/dev/ttyUSB0, right=ptuemu://x", "--ptu", ["left", "right"]) == {
        "left": "/dev/ttyUSB0",
        "right": "ptuemu://x",
    }
    assert parse_assignments(None, "--camera", ["left"]) == {}


def test_emulate_ptu_serves_a_pty_and_reports_its_final_state():
    import serial

    from oculomotor.hw.realtime import EmulatorProcess

    proc = EmulatorProcess.start(9600)
    try:
        with serial.Serial(proc.device_path, 9600, timeout=1.0) as port:
            port.write(b"ED FT V ")
            deadline = time.monotonic() + 3
            got = b""
            while b"Controller" not in got and time.monotonic() < deadline:
                got += port.read(64)
            assert b"Pan-Tilt Controller" in got
    finally:
        final = proc.stop()
    assert final is not None and final["pan_steps"] == 0 and final["commands"] >= 3


def test_a_camera_feeds_the_eye_through_the_detector(tmp_path):
    """``--camera left=FILE``: each frame of the video is read and searched by the detector
    and the eye measures through it (here a still target kept at the image centre: the eye
    stays in smooth pursuit on every frame)."""
    import cv2
    import numpy as np

    scenario = load_scenario(ONE_EYE)
    cam = scenario.plant.camera
    frame = np.full((cam.height_px, cam.width_px, 3), 170, np.uint8)
    cv2.circle(frame, (cam.width_px // 2, cam.height_px // 2), 10, (40, 40, 40), -1)
    path = tmp_path / "centre.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 30.0, frame.shape[1::-1])
    if not writer.isOpened():
        pytest.skip("no OpenCV video writer for MJPG in .avi on this machine")
    for _ in range(60):
        writer.write(frame)
    writer.release()
    emulator_for("hwrun-camera")
    try:
        run = run_hw(
            scenario,
            {"left": "ptuemu://hwrun-camera"},
            {"left": str(path)},
            duration_s=1.0,
            stream=None,
        )
    finally:
        forget("hwrun-camera")
    assert run.ended == "completed" and len(run.result.t) >= 28
    eye = run.result.eyes["left"]
    assert eye.visible.all()  # the detector found the disc in every frame taken in
    assert run.summary["eyes"]["left"]["final_mode"] == "smooth_pursuit"
    assert run.summary["hardware"]["halted"] == {"left": True}


def test_a_camera_that_cannot_be_opened_is_named(capsys, tmp_path):
    code = main(
        ["hw", str(ONE_EYE), "--ptu", "left=emulate", "--camera", f"left={tmp_path}/none.avi"]
    )
    err = capsys.readouterr().err
    assert code == 2 and "--camera" in err and "none.avi" in err


def test_a_hardware_run_is_recorded_for_rerun(tmp_path, capsys):
    """``oculomotor hw --rrd FILE``: the same recorder as a simulated run, renamed into place
    when the run ends (a real run's data is kept even when its [expect] fails)."""
    emulator_for("hwrun-rrd")
    out = tmp_path / "hw.rrd"
    try:
        code = main(
            [
                "hw",
                str(ONE_EYE),
                "--ptu",
                "left=ptuemu://hwrun-rrd",
                "--duration",
                "1.0",
                "--rrd",
                str(out),
                "--json",
            ]
        )
    finally:
        forget("hwrun-rrd")
    summary = json.loads(capsys.readouterr().out)
    assert code == 1 and summary["hardware"]["ended"] == "completed"  # 1 s misses [expect]
    assert summary["recording"] == str(out)
    assert out.stat().st_size > 10_000 and not Path(str(out) + ".partial").exists()
