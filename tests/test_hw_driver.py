"""The PTU-D46 driver (oculomotor.hw.driver) and its actuator (oculomotor.hw.unit) against the
emulator: faults end in bounded time in a typed error with a halt sent, and the driver
recovers; a relative move is never sent twice; over a real pseudo-terminal at 9600 baud the
prediction from the commands matches the emulated unit; two units do not stall each other."""

from __future__ import annotations

import itertools
import math
import time

import pytest

from oculomotor.automaton.chart import Mode
from oculomotor.automaton.eye import Command
from oculomotor.errors import OculomotorError
from oculomotor.hw.d46 import Axis
from oculomotor.hw.driver import (
    PtuDisconnected,
    PtuDriver,
    PtuError,
    PtuLimitError,
    PtuProtocolError,
    PtuTimeout,
)
from oculomotor.hw.emulator import Emulator, register, serve_pty
from oculomotor.hw.priority import realtime_priority
from oculomotor.hw.unit import PtuUnit

_names = itertools.count()
FAST = dict(baudrate=115200, reply_timeout_s=0.03, backoff_s=(0.02, 0.2), poll_interval_s=None)


def emulated(baud: int = 115200, **kw) -> tuple[Emulator, str]:
    name = f"drv-test-{next(_names)}"
    return register(name, Emulator(baud=baud, **kw)), f"ptuemu://{name}"


def wait_for(pred, timeout_s: float) -> float:
    t = time.monotonic()
    while not pred():
        assert time.monotonic() - t < timeout_s, "condition not met in time"
        time.sleep(0.005)
    return time.monotonic() - t


def test_errors_are_the_projects():
    for e in (PtuTimeout, PtuProtocolError, PtuLimitError, PtuDisconnected):
        assert issubclass(e, PtuError) and issubclass(e, OculomotorError)


def test_init_through_banner_echo_and_verbose():
    emu, url = emulated(banner=True)
    with PtuDriver(url, **FAST) as d:
        assert not emu.echo and not emu.verbose and emu.velocity_mode
        assert d.info[Axis.PAN].lo == -3090 and d.info[Axis.TILT].hi == 604
        assert d.info[Axis.PAN].resolution.arcsec_per_step == 185.1428
        assert d.version.startswith("Pan-Tilt Controller v2.14.0")
        assert emu.commands()[:2] == ["ED", "FT"]
    assert emu.commands()[-1] == "H"  # close() halts


FAULTS = {
    "no_reply": (lambda e: setattr(e.faults, "no_reply", True),
                 lambda e: setattr(e.faults, "no_reply", False), PtuTimeout),
    "partial": (lambda e: setattr(e.faults, "partial", True),
                lambda e: setattr(e.faults, "partial", False), PtuTimeout),
    "garbage": (lambda e: setattr(e.faults, "garbage", True),
                lambda e: setattr(e.faults, "garbage", False), PtuProtocolError),
    # every reply later than the link's silence bound (0.4 s, then 0.4 s after a probe): the
    # unit has stopped answering in time (a speed is not waited for, so replies a little late
    # are only paid late)
    "late": (lambda e: setattr(e.faults, "reply_delay_s", 1.2),
             lambda e: setattr(e.faults, "reply_delay_s", 0.0), PtuTimeout),
    "notice": (lambda e: e.inject_notice(Axis.TILT), lambda e: None, PtuLimitError),
    "unplug": (lambda e: e.unplug(), lambda e: e.replug(), PtuTimeout),
    "vanish": (lambda e: e.unplug(vanish=True), lambda e: e.replug(), PtuDisconnected),
    "power_cycle": (lambda e: e.power_cycle(), lambda e: None, PtuError),
}


@pytest.mark.parametrize("fault", list(FAULTS))
def test_a_fault_ends_in_a_typed_error_a_halt_and_recovery(fault):
    start, stop, kind = FAULTS[fault]
    emu, url = emulated(time_scale=10.0 if fault == "power_cycle" else 1.0)
    with PtuDriver(url, **FAST) as d:
        for k in range(5):
            d.set_velocity(0.05 * (k + 1), -0.02)
            time.sleep(0.02)
        wait_for(lambda: emu.velocity(Axis.PAN) != 0, 1.0)
        n_log = len(emu.log)
        start(emu)
        k = 0

        def faulted() -> bool:
            nonlocal k
            k += 1
            d.set_velocity(0.1 + 0.001 * (k % 7), -0.02)  # the loop keeps commanding
            return d.fault is not None

        assert wait_for(faulted, 1.0) < 1.0
        assert isinstance(d.fault, kind) or isinstance(d.last_error, kind), d.stats.errors
        if fault != "vanish":  # a port that is gone takes no halt
            assert d.stats.halts_sent >= 2
        if fault not in ("unplug", "vanish", "power_cycle"):
            wait_for(lambda: "H" in emu.commands()[n_log:], 0.05)  # the unit got the halt
        stop(emu)
        wait_for(lambda: d.healthy, 5.0)
        if fault == "power_cycle":
            assert not emu.echo and not emu.verbose
        assert "H" in emu.commands()[n_log:]
        d.set_velocity(-0.03, 0.0)
        wait_for(lambda: emu.velocity(Axis.PAN) < 0, 1.0)  # commands work again
        assert d.healthy


def test_a_relative_move_is_never_retried_blindly():
    emu, url = emulated()
    with PtuDriver(url, mode="position", **FAST) as d:
        d.move_by(100, 0)
        assert emu.position(Axis.PAN) == 100
        emu.faults.no_reply = True
        with pytest.raises(PtuTimeout):
            d.move_by(50, 0, timeout_s=2.0)
        time.sleep(0.3)  # recovery attempts go on meanwhile
        emu.faults.no_reply = False
        wait_for(lambda: d.healthy, 5.0)
        sent = emu.commands()
        assert sent.count("PO50") == 1  # swallowed once, never sent again
        assert "PP" in sent[sent.index("PO50"):]  # the position was re-read instead
        assert d.predicted()[Axis.PAN][0] == 100  # the swallowed move did not happen
        # an absolute move is retried once after a timeout
        emu.faults.no_reply = True
        n = len(emu.log)
        with pytest.raises(PtuTimeout):
            d.move_to(500, None, timeout_s=2.0)
        assert emu.commands()[n:n + 2] == ["PP500", "PP500"]
        emu.faults.no_reply = False
        wait_for(lambda: d.healthy, 5.0)
        d.move_to(500, -200)
        assert (emu.position(Axis.PAN), emu.position(Axis.TILT)) == (500, -200)


def test_track_a_sinusoid_over_a_real_pty_at_9600_baud():
    # at the priority a hw run asks for (oculomotor.hw.priority), which the emulator's and the
    # driver's threads, started inside, inherit: on busy cores the link time is the
    # scheduler's otherwise (a frame's pair took longer than the frame under two busy processes)
    emu = Emulator(baud=9600, banner=True)
    with realtime_priority(), serve_pty(emu) as server, PtuDriver(
        server.device_path, baudrate=9600, poll_interval_s=None
    ) as d:
        unit = PtuUnit(d, pan_axis_sign=-1)
        assert unit.healthy and d.info[Axis.TILT].lo == -907
        period = 1 / 30
        t0 = time.monotonic()
        applied = []
        for k in range(int(3.0 / period)):
            t = k * period
            u_pan = 0.6 * math.cos(2 * math.pi * 0.5 * t)
            u_tilt = 0.25 * math.sin(2 * math.pi * 0.7 * t)
            applied.append(unit.apply(Command(Mode.SMOOTH_PURSUIT, u_pan, u_tilt, -1, -1)))
            time.sleep(max(0.0, t0 + (k + 1) * period - time.monotonic()))
        st = d.stats
        assert st.max_link_s < period and st.ticks >= 80 and st.timeouts == 0
        assert st.superseded <= 3
        # what apply returned is what went out: whole steps/s, sign mapped
        res = d.info[Axis.PAN].resolution
        assert abs(applied[0][0] - 0.6) <= res.rad_per_step
        print(f"\nlink per tick at 9600: last {st.last_link_s * 1e3:.1f} ms, mean "
              f"{st.mean_link_s * 1e3:.1f} ms, max {st.max_link_s * 1e3:.1f} ms")
        d.halt()
        wait_for(lambda: emu.velocity(Axis.PAN) == 0 and emu.velocity(Axis.TILT) == 0, 2.0)
        pred = d.predicted()
        errs = [abs(pred[a][0] - emu.position(a)) for a in (Axis.PAN, Axis.TILT)]
        print(f"prediction error (steps): pan {errs[0]:.3f}, tilt {errs[1]:.3f}; emulated "
              f"pan {emu.position(Axis.PAN):.1f}")
        assert abs(emu.position(Axis.PAN)) > 50  # it did move
        assert max(errs) <= 1.0
        assert unit.state().pan.angle_rad == pytest.approx(-res.to_rad(pred[Axis.PAN][0]))


def test_software_limits_stop_before_the_unit_does():
    emu, url = emulated(time_scale=1.0)
    with PtuDriver(url, **FAST) as d:
        res = d.info[Axis.TILT].resolution
        end = time.monotonic() + 1.5
        while time.monotonic() < end:  # full speed up into the tilt limit (604)
            d.set_velocity(0.0, res.to_rad(2902))
            time.sleep(1 / 30)
        assert d.stats.clamps > 0 and d.stats.notices == 0 and d.healthy
        assert 590 <= emu.position(Axis.TILT) <= 604 - 1
        assert "!T" not in [e.text for e in emu.log]


def test_two_units_one_unplugged_does_not_stall_the_other():
    emu_a, url_a = emulated(baud=9600)
    emu_b, url_b = emulated(baud=9600)
    kw = dict(reply_timeout_s=0.05, backoff_s=(0.05, 0.4), poll_interval_s=None)
    with PtuDriver(url_a, **kw) as a, PtuDriver(url_b, **kw) as b:
        emu_a.unplug(vanish=True)
        n_b = len(emu_b.log)
        t0 = time.monotonic()
        for k in range(30):
            r = 0.05 + 0.01 * k
            ta = time.monotonic()
            a.set_velocity(r, -r)
            b.set_velocity(r, -r)
            assert time.monotonic() - ta < 0.005  # apply never waits on the wire
            time.sleep(max(0.0, t0 + (k + 1) / 30 - time.monotonic()))
        sent_b = [c for c in emu_b.commands()[n_b:] if c.startswith(("PS", "TS"))]
        assert len(sent_b) >= 2 * 28  # B kept its 30 Hz
        assert b.healthy and not a.healthy
        assert isinstance(a.fault, PtuDisconnected)
        emu_a.replug()
        wait_for(lambda: a.healthy, 5.0)
        assert a.stats.reconnects >= 1


def test_polls_interleave_with_commands_at_9600():
    """A speed pair is written and not waited for, so a position poll fits in the frame's
    line time at 9600 baud even with a new rate every frame (the poll is sent only when it
    ends before the next command is due)."""
    _emu, url = emulated(baud=9600)
    with PtuDriver(url, poll_interval_s=0.2) as d:
        for _ in range(40):  # the same rate each tick: the link is free for polls
            d.set_velocity(0.1, 0.0)
            time.sleep(1 / 30)
        assert d.stats.polls >= 1 and d.stats.max_poll_error_steps <= 1.0
        n = d.stats.polls
        for k in range(30):  # a new rate every tick: polls between the commands
            d.set_velocity(0.1 + 0.01 * k, 0.0)
            time.sleep(1 / 30)
        assert d.stats.polls >= n + 3 and d.stats.late_replies == 0, d.stats
        assert d.stats.max_poll_error_steps <= 3.0  # a thread switch at 450 steps/s: 2 steps


def test_settings_are_set_at_init_and_again_after_a_power_cycle():
    """The unit is set to the plant's speed and acceleration (the factory's 2000 steps/s^2
    is not what the laws were built for), and a power cycle, which restores the factory
    values, is followed by an init that sets them again."""
    emu, url = emulated(time_scale=10.0)
    accel = {Axis.PAN: 5833, Axis.TILT: 4000}
    upper = {Axis.PAN: 2902, Axis.TILT: 2500}
    with PtuDriver(url, accel_steps_s2=accel, upper_speed_steps_s=upper, **FAST) as d:
        assert {a: d.info[a].accel for a in Axis} == accel
        assert {a: d.info[a].upper_speed for a in Axis} == upper
        emu.power_cycle()
        d.set_velocity(0.1, 0.0)
        assert wait_for(lambda: d.fault is not None, 2.0) < 2.0
        wait_for(lambda: d.healthy, 5.0)
        assert d.healthy
        assert {a: d.info[a].accel for a in Axis} == accel
        assert emu.commands(executed_only=True).count("PA5833") == 2  # init, re-init
    with pytest.raises(ValueError, match="accel_steps_s2"):
        PtuDriver(url, accel_steps_s2={Axis.PAN: 0}, **FAST)
