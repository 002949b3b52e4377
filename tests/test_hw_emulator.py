"""The emulated PTU-D46 (oculomotor.hw.emulator): its protocol, motion, wire timing and
faults, through the in-process ``ptuemu://`` handler and a real pseudo-terminal."""

from __future__ import annotations

import itertools
import time

import pytest
import serial

import oculomotor.hw.driver  # noqa: F401  (registers the ptuemu:// handler)
from oculomotor.hw.d46 import Axis, LineSplitter, parse_reply
from oculomotor.hw.emulator import Emulator, emulator_for, forget, register, serve_pty

_names = itertools.count()


def open_emu(baud: int = 115200, **kw):
    name = f"emu-test-{next(_names)}"
    emu = register(name, Emulator(baud=baud, **kw))
    port = serial.serial_for_url(f"ptuemu://{name}", timeout=0.5)
    return emu, port, name


def ask(port, text: bytes, n: int = 1, timeout: float = 2.0) -> list[str]:
    sp, lines = LineSplitter(), []
    end = time.monotonic() + timeout
    port.write(text)
    while len(lines) < n and time.monotonic() < end:
        lines += sp.feed(port.read(max(1, port.in_waiting)))
    return lines


def test_factory_echo_verbose_then_terse():
    _emu, port, _ = open_emu()
    assert ask(port, b"PP ") == ["PP * Current Pan position is 0"]
    assert ask(port, b"ED ") == ["ED *"]
    assert ask(port, b"PR TN ", 2) == ["* Pan resolution is 185.1428 seconds arc per position",
                                       "* Minimum Tilt position is -907"]
    assert ask(port, b"FT\rPX\rTX\rPU PA V ", 6)[:5] == ["*", "* 3090", "* 604", "* 2902",
                                                         "* 2000"]


def test_errors_of_the_unit():
    _emu, port, _ = open_emu()
    ask(port, b"ED FT ", 2)
    assert ask(port, b"PP4000 TP-1000 PS3000 XY PPx PR5 ", 6) == [
        "! Maximum allowable Pan position is 3090", "! Minimum allowable Tilt position is -907",
        "! Maximum allowable Pan speed is 2902", "! Illegal Command", "! Illegal argument",
        "! Illegal argument"]
    assert ask(port, b"LD PP4000 L ", 3) == ["*", "*", "* LD"]


def test_wire_timing_at_9600_baud():
    _emu, port, _ = open_emu(baud=9600)
    ask(port, b"ED FT ", 2)
    t = time.monotonic()
    assert ask(port, b"PX ") == ["* 3090"]
    dt = time.monotonic() - t
    expected = (3 + 7) * 10 / 9600  # command in, reply out up to its CR
    assert expected <= dt < expected + 0.01


def test_a_move_follows_the_trapezoid_and_await_replies_at_its_end():
    emu, port, _ = open_emu(time_scale=4.0)
    ask(port, b"ED FT PS1000 PA2000 ", 4)
    t = time.monotonic()
    assert ask(port, b"PP2000 A ", 2, timeout=5) == ["*", "*"]
    # 0.5 s up, 1.5 s cruise, 0.5 s down = 2.5 s emulated
    assert (time.monotonic() - t) * 4.0 == pytest.approx(2.5, abs=0.08)
    assert emu.position(Axis.PAN) == 2000.0
    assert ask(port, b"PO-500 A PP ", 3, timeout=5) == ["*", "*", "* 1500"]


def test_slaved_moves_wait_for_await():
    emu, port, _ = open_emu(time_scale=10.0)
    ask(port, b"ED FT S PP300 ", 4)
    time.sleep(0.05)
    assert emu.position(Axis.PAN) == 0.0
    ask(port, b"A ", 1, timeout=5)
    assert emu.position(Axis.PAN) == 300.0


def test_velocity_mode_ramps_and_stops_at_the_limit_with_a_notice():
    emu, port, _ = open_emu(time_scale=10.0)
    ask(port, b"ED FT CV ", 3)
    lines = ask(port, b"TS2000 ", 2, timeout=3)
    assert lines == ["*", "!T"]
    assert emu.position(Axis.TILT) == 604 and emu.velocity(Axis.TILT) == 0.0
    assert ask(port, b"TS TD ", 2) == ["* 0", "* 0"]
    ask(port, b"PS-1000 ", 1)
    time.sleep(0.1)  # 1 s emulated: 0.5 s ramp (250 steps) + 0.5 s at 1000
    assert emu.position(Axis.PAN) == pytest.approx(-750, abs=25)
    ask(port, b"H ", 1)
    time.sleep(0.1)
    assert emu.velocity(Axis.PAN) == 0.0


def test_faults_swallow_cut_garble_delay_and_notice():
    emu, port, _ = open_emu()
    ask(port, b"ED FT ", 2)
    emu.faults.no_reply = True
    assert ask(port, b"PP ", timeout=0.1) == []
    assert emu.log[-1].text == "PP" and not emu.log[-1].executed
    emu.faults.no_reply = False
    emu.faults.partial = True
    port.write(b"PX ")
    time.sleep(0.05)
    assert port.read(100) == b"* 3"
    emu.faults.partial = False
    emu.faults.garbage = True
    with pytest.raises(ValueError):
        parse_reply(ask(port, b"PX ")[0])
    emu.faults.garbage = False
    emu.faults.reply_delay_s = 0.2
    t = time.monotonic()
    assert ask(port, b"PX ") == ["* 3090"] and time.monotonic() - t >= 0.2
    emu.faults.reply_delay_s = 0.0
    emu.inject_notice(Axis.PAN)
    assert ask(port, b"") == ["!P"]


def test_unplug_replug_and_vanish():
    emu, port, name = open_emu()
    ask(port, b"ED FT ", 2)
    emu.unplug()
    assert ask(port, b"PX ", timeout=0.1) == []
    emu.replug()
    assert ask(port, b"PX ") == ["* 3090"]
    emu.unplug(vanish=True)
    with pytest.raises(serial.SerialException):
        port.write(b"PX ")
    with pytest.raises(serial.SerialException):
        serial.serial_for_url(f"ptuemu://{name}")
    emu.replug()
    port2 = serial.serial_for_url(f"ptuemu://{name}", timeout=0.5)
    assert ask(port2, b"PX ") == ["* 3090"]


def test_power_cycle_rehomes_to_factory_defaults():
    emu, port, _ = open_emu(time_scale=20.0, banner=True)
    time.sleep(0.05)
    port.reset_input_buffer()  # the start-up banner
    ask(port, b"ED FT PP1000 A ", 4, timeout=3)
    assert emu.position(Axis.PAN) == 1000
    emu.power_cycle()
    assert emu.echo and emu.verbose
    homing = emu.homing_time_s()
    assert 4.0 < homing < 10.0  # pan's full sweep at the factory speed
    time.sleep(0.1)
    assert emu.position(Axis.PAN) != 1000  # travelling to its limits
    time.sleep(homing / 20.0 + 0.1)
    assert emu.position(Axis.PAN) == 0.0 and emu.position(Axis.TILT) == 0.0
    lines = ask(port, b"PP ", 3)
    assert lines[0].startswith("Pan-Tilt Controller") and lines[-1] == (
        "PP * Current Pan position is 0")


def test_url_parameters_and_the_registry():
    name = f"emu-test-{next(_names)}"
    port = serial.serial_for_url(f"ptuemu://{name}?baud=4800&banner=1&time_scale=2",
                                 timeout=0.5)
    emu = emulator_for(name)
    assert (emu.baud, emu.banner, emu.time_scale) == (4800, True, 2.0)
    assert port.read(20).startswith(b"Pan-Tilt")
    with pytest.raises(serial.SerialException, match="colour"):
        serial.serial_for_url(f"ptuemu://{name}?colour=red")
    forget(name)


def test_served_on_a_real_pseudo_terminal():
    with serve_pty(Emulator(baud=9600, banner=True)) as server:
        port = serial.Serial(server.device_path, 9600, timeout=0.5)
        try:
            time.sleep(0.15)
            port.reset_input_buffer()
            assert ask(port, b"ED FT PX\r", 3) == ["ED *", "*", "* 3090"]
            t = time.monotonic()
            assert ask(port, b"TN ") == ["* -907"]
            assert time.monotonic() - t >= (3 + 7) * 10 / 9600
        finally:
            port.close()
        # a client may go and come back (the server keeps the pty alive)
        port = serial.Serial(server.device_path, 9600, timeout=0.5)
        try:
            assert ask(port, b"PX ") == ["* 3090"]
        finally:
            port.close()
