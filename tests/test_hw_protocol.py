"""The PTU-D46 protocol layer (oculomotor.hw.d46): encoding, reply parsing, line splitting,
step <-> radian conversion and the motion model, without any I/O."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from oculomotor.errors import ConfigError
from oculomotor.hw.d46 import (
    Axis,
    AxisMotion,
    Cmd,
    EncodeError,
    Kind,
    LineSplitter,
    ReplyError,
    Resolution,
    encode,
    parse_number,
    parse_reply,
    plan_move,
)

SETTABLE = [c for c in Cmd if c.settable]
UNSIGNED = [c for c in SETTABLE if c.arg.name == "UNSIGNED_OR_QUERY"]


@given(st.sampled_from(SETTABLE), st.sampled_from(list(Axis)),
       st.integers(-9_999_999, 9_999_999), st.sampled_from([b" ", b"\r"]))
def test_encode_round_trips(cmd, axis, value, delim):
    if cmd in UNSIGNED:
        value = abs(value)
    data = encode(cmd, axis, value, delimiter=delim)
    assert data.endswith(delim)
    token = data[:-1].decode("ascii")
    assert token[:2] == axis.value + cmd.letters
    assert parse_number(token[2:]) == value


@given(st.sampled_from([c for c in Cmd if c.queryable]), st.sampled_from(list(Axis)))
def test_queries_are_the_letters_and_the_delimiter(cmd, axis):
    data = encode(cmd, axis if cmd.per_axis else None)
    assert data == (cmd.spelled(axis) + " ").encode()


def test_unit_wide_and_halt_spellings():
    assert encode(Cmd.HALT_AXIS, Axis.TILT) == b"HT "
    assert encode(Cmd.HALT) == b"H "
    assert encode(Cmd.LIMITS_ENABLE, delimiter=b"\r") == b"LE\r"
    assert encode(Cmd.CONTROL_VELOCITY) == b"CV "
    assert encode(Cmd.SPEED, Axis.PAN, -500) == b"PS-500 "


@pytest.mark.parametrize("args, key, text", [
    ((Cmd.POSITION, Axis.PAN, 1.5), "value", "integer"),
    ((Cmd.POSITION, Axis.PAN, True), "value", "integer"),
    ((Cmd.ACCEL, Axis.PAN, -1), "value", "non-negative"),
    ((Cmd.POSITION, None, 10), "axis", "axis"),
    ((Cmd.HALT, Axis.PAN, None), "axis", "no axis"),
    ((Cmd.RESOLUTION, Axis.PAN, 5), "value", "no value"),
    ((Cmd.OFFSET, Axis.PAN, None), "value", "integer"),
    ((Cmd.POSITION, Axis.PAN, 10**8), "value", "<="),
])
def test_bad_arguments_are_named(args, key, text):
    with pytest.raises(EncodeError) as ei:
        encode(*args)
    assert isinstance(ei.value, ValueError) and isinstance(ei.value, ConfigError)
    assert ei.value.key == key and text in str(ei.value)


@given(st.one_of(st.integers(-10**7, 10**7),
                 st.floats(-1e6, 1e6, allow_nan=False).map(lambda x: round(x, 4))))
def test_terse_and_verbose_values_round_trip(n):
    for line in (f"* {n}", f"* Current Pan position is {n}\r\n", f"* {n}\r"):
        r = parse_reply(line)
        assert r.kind is Kind.SUCCESS and r.value == n and type(r.value) is type(n)


@pytest.mark.parametrize("line, kind, value", [
    ("*", Kind.SUCCESS, None),
    ("* ", Kind.SUCCESS, None),
    ("* 1000", Kind.SUCCESS, 1000),
    ("* -907", Kind.SUCCESS, -907),
    ("* 185.1428", Kind.SUCCESS, 185.1428),
    ("* Current Pan position is 1000", Kind.SUCCESS, 1000),
    ("* Pan resolution is 185.1428 seconds arc per position", Kind.SUCCESS, 185.1428),
    ("* Minimum Tilt position is -907.", Kind.SUCCESS, -907),
    ("* LE", Kind.SUCCESS, "LE"),
    ("* Pan-Tilt Controller v2.14.0(C3/E)...", Kind.SUCCESS,
     "Pan-Tilt Controller v2.14.0(C3/E)..."),
    ("! Maximum allowable Pan position is 3090", Kind.ERROR, 3090),
    ("! Illegal Command", Kind.ERROR, "Illegal Command"),
    ("! Illegal argument", Kind.ERROR, "Illegal argument"),
    ("!P", Kind.NOTICE, "P"),
    ("!T\r\n", Kind.NOTICE, "T"),
])
def test_every_reply_form(line, kind, value):
    r = parse_reply(line)
    assert r.kind is kind and r.value == value
    if kind is Kind.NOTICE:
        assert r.axis is Axis(value)


def test_echo_before_the_reply_is_kept_apart():
    r = parse_reply(b"PP * 1000\r\n")
    assert r.echo == "PP" and r.value == 1000
    assert parse_reply("ED *").echo == "ED"


@pytest.mark.parametrize("line", ["", "Initializing...", "\x00\xfe#@%\x7f~\xff", "!", "PP1000"])
def test_no_reply_is_a_reply_error(line):
    with pytest.raises(ReplyError):
        parse_reply(line)


ENDINGS = st.sampled_from([b"\r", b"\n", b"\r\n"])
LINE = st.text(st.characters(min_codepoint=32, max_codepoint=126), min_size=1, max_size=30)


@given(st.lists(st.tuples(LINE, ENDINGS), min_size=1, max_size=8),
       st.lists(st.integers(0, 400), max_size=6))
def test_splitter_takes_any_ending_and_any_cut(lines, cuts):
    stream = b"".join(t.encode() + e for t, e in lines)
    pieces, last = [], 0
    for c in sorted(cuts):
        c = min(c, len(stream))
        pieces.append(stream[last:c])
        last = c
    pieces.append(stream[last:])
    sp = LineSplitter()
    out = [line for p in pieces for line in sp.feed(p)]
    assert out == [t for t, _ in lines]
    assert sp.pending == b""


def test_splitter_keeps_a_partial_line():
    sp = LineSplitter()
    assert sp.feed(b"* 10") == []
    assert sp.pending == b"* 10"
    assert sp.feed(b"00\r") == ["* 1000"]
    assert sp.feed(b"\n*\n") == ["*"]  # the LF of a split CRLF ends nothing


@given(st.integers(-10**6, 10**6), st.floats(1.0, 500.0))
def test_steps_radians_round_trip(n, arcsec):
    r = Resolution(arcsec)
    assert r.to_steps(r.to_rad(n)) == n


def test_resolution_numbers_and_rounding():
    r = Resolution(185.1428)
    assert math.degrees(r.rad_per_step) == pytest.approx(0.0514286, abs=1e-7)
    assert r.to_steps(r.to_rad(10.49)) == 10
    assert r.to_steps(r.to_rad(-10.51)) == -11
    assert r.to_steps(r.to_rad(2.5)) == 3 and r.to_steps(r.to_rad(-2.5)) == -3
    with pytest.raises(ConfigError):
        Resolution(0)


@given(st.floats(-3000, 3000), st.floats(-2000, 2000), st.floats(-3000, 3000),
       st.floats(50, 3000), st.floats(100, 5000))
def test_a_move_lands_on_its_target_within_its_bounds(p, v, target, speed, accel):
    m = AxisMotion(p, v, 0.0, enforce=False)
    m.command_position(0.0, target, speed, accel)
    end = m.settle_time()
    assert m.at(end + 1.0) == (pytest.approx(target), 0.0)
    for d, a in plan_move(p, v, target, speed, accel):
        assert d >= 0 and abs(a) <= accel + 1e-9
    # the speed never exceeds the bound (or the initial speed, while braking from it)
    peak = max(abs(m.at(end * k / 50)[1]) for k in range(51))
    assert peak <= max(speed, abs(v)) + 1e-6


def test_velocity_ramp_is_exact_and_stops_at_an_enforced_limit():
    m = AxisMotion(0.0, 0.0, 0.0, lo=-100, hi=1000)
    m.command_velocity(0.0, 500.0, 2000.0)  # 0.25 s ramp, 62.5 steps
    assert m.at(0.25) == (pytest.approx(62.5), pytest.approx(500.0))
    assert m.at(1.0) == (pytest.approx(62.5 + 375.0), pytest.approx(500.0))
    hit = m.advance(10.0)
    assert hit == pytest.approx(0.25 + (1000 - 62.5) / 500)
    assert (m.position, m.velocity) == (1000, 0.0)
