"""The driver against units that are not the one it was written with: every emulator profile
(:mod:`oculomotor.hw.emu.profile`) and profiles Hypothesis draws from the reply forms, the
factory lower speed bound (never a speed under it on the wire), and ``oculomotor hw`` ending
with exit 3 when a unit fails, before or during the run."""

from __future__ import annotations

import itertools
import json
import re
import threading
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from oculomotor.cli import main
from oculomotor.errors import PtuLimitError, PtuProtocolError
from oculomotor.hw.d46 import Axis, Kind, is_limit_error, parse_reply
from oculomotor.hw.driver import PtuDriver
from oculomotor.hw.emu.axes import Factory
from oculomotor.hw.emu.profile import (
    MANUAL,
    PROFILES,
    VERBOSE_TEXTS,
    Echo,
    LimitBehaviour,
    Profile,
    ResetReply,
)
from oculomotor.hw.emulator import Emulator, emulator_for, forget, register

ROOT = Path(__file__).resolve().parents[1]
TWO_UNITS = ROOT / "scenarios" / "hw" / "two-units-sinusoid.toml"
ONE_EYE = ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml"
PLANT_ACCEL = {Axis.PAN: 6000, Axis.TILT: 6000}
PLANT_SPEED = {Axis.PAN: 2902, Axis.TILT: 2902}
_names = itertools.count()


def _speeds_sent(emu: Emulator) -> list[int]:
    """Every speed the unit was sent in a PS / TS command (steps/s)."""
    out = []
    for c in emu.commands():
        m = re.fullmatch(r"[PT]S(-?\d+)", c.upper())
        if m:
            out.append(int(m.group(1)))
    return out


def _drive(profile: Profile) -> None:
    """Init on a unit of ``profile`` (banner on), check what it reports, make small moves."""
    name = f"profile-{next(_names)}"
    emu = register(name, Emulator(profile=profile, banner=True))
    try:
        with PtuDriver(
            f"ptuemu://{name}",
            accel_steps_s2=PLANT_ACCEL,
            upper_speed_steps_s=PLANT_SPEED,
            open_timeout_s=5.0,
        ) as d:
            floor = profile.lower_floor
            for a in (Axis.PAN, Axis.TILT):
                info = d.info[a]
                ax = emu.axes[a]
                assert (info.lo, info.hi) == (ax.lo, ax.hi)
                assert info.resolution.arcsec_per_step == pytest.approx(ax.arcsec)
                assert info.upper_speed == PLANT_SPEED[a] and info.accel == PLANT_ACCEL[a]
                # lowered to 0 where the unit lets it, else the unit's floor
                assert info.lower_speed == floor == ax.lower
                assert info.base_speed == profile.factory.base
            changed = {c.setting: c for c in d.changes}
            if profile.factory.lower > 0:
                assert changed["PL"].before == profile.factory.lower
                assert changed["PL"].after == floor
            step = d.resolution(Axis.PAN).to_rad(1)
            # a rate in the bound's dead band, then one well above it, then a stop
            for rate_steps in (0.4 * floor, 0.7 * floor, 200.0, 0.0):
                d.set_velocity(rate_steps * step, -rate_steps * step)
                time.sleep(0.12)
                assert d.healthy, d.fault
            assert emu.position(Axis.PAN) > 10 and emu.position(Axis.TILT) < -10
            d.halt()
            time.sleep(0.1)
            p = d.query_position()
            assert abs(p[0] - emu.position(Axis.PAN)) <= 1
            assert abs(d.predicted()[Axis.PAN][0] - emu.position(Axis.PAN)) <= 2
            sent = _speeds_sent(emu)
            assert sent and all(v == 0 or abs(v) >= floor for v in sent), sent
            if floor:  # the bound itself stood in for 0.7 x the bound; 0.4 x went to 0
                assert floor in sent and 0 not in sent
    finally:
        forget(name)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_the_driver_runs_every_profile(name):
    _drive(PROFILES[name])


@st.composite
def profiles(draw: st.DrawFn) -> Profile:
    floor = draw(st.sampled_from([0, 0, 10, 31]))
    lower = draw(st.sampled_from([floor, max(floor, 31)]))
    return MANUAL.replace(
        name="drawn",
        factory=Factory(lower=lower, echo=draw(st.booleans()), verbose=draw(st.booleans())),
        lower_floor=floor,
        ramps=draw(st.booleans()),
        echo=draw(st.sampled_from(list(Echo))),
        banner_prompt=draw(st.booleans()),
        reset_reply=draw(st.sampled_from(list(ResetReply))),
        verbose=draw(st.sampled_from(sorted(VERBOSE_TEXTS))),
        position_error=draw(st.sampled_from(["! Illegal argument", "! Illegal position arg"])),
        limits=draw(st.sampled_from(list(LimitBehaviour))),
    )


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(profiles())
def test_the_driver_runs_profiles_drawn_from_the_reply_forms(profile):
    _drive(profile)


# ------------------------------------------------------------------ the unit's side
def _talk(emu: Emulator, text: str, wait_s: float = 0.15) -> str:
    emu.receive(text.encode())
    time.sleep(wait_s)
    return emu.take().decode("latin-1")


def test_a_factory_unit_refuses_speeds_under_its_bound_with_the_manuals_message():
    emu = Emulator(profile="factory-d46", baud=1_000_000)
    _talk(emu, "ED FT CV ")
    assert _talk(emu, "PL20 ") == "! Motor speed cannot be less than 31 pos/sec\r\n"
    assert _talk(emu, "PS10 ") == "! Motor speed cannot be less than 31 pos/sec\r\n"
    assert _talk(emu, "PS0 PS40 PL ") == "*\r\n*\r\n* 31\r\n"
    assert emu.velocity(Axis.PAN) == 40  # no ramp: at once


def test_the_reply_forms_of_the_profiles():
    factory = Emulator(profile="factory-d46", banner=True, baud=1_000_000)
    assert _talk(factory, "").endswith("Initializing...\r\n*\r\n")  # the banner's prompt
    assert _talk(factory, "PP ") == "PP * Current Pan position is 0\r\n"  # echo, then reply
    old = Emulator(profile="old-firmware", baud=1_000_000, pan_range=(-50, 50))
    _talk(old, "ED ")
    assert _talk(old, "PR ") == "* 185.1428 seconds arc per Pan position\r\n"
    assert _talk(old, "PPx ") == "! Illegal position argument\r\n"
    assert _talk(old, "PP99999 A FT PP ", 0.5).endswith("* 50\r\n")  # clamped, silently
    assert _talk(old, "R ", 0.05) == "!T!T!P!P*\r\n"  # at once, while it homes


def test_the_parser_takes_every_reply_form():
    r = parse_reply("!T!T!P!P*")
    assert r.ok and r.notices == (Axis.TILT, Axis.TILT, Axis.PAN, Axis.PAN)
    assert parse_reply("!P").kind is Kind.NOTICE
    for table in VERBOSE_TEXTS.values():
        for text in table.values():
            assert parse_reply("* " + text.format(name="Tilt", value=-907)).value == -907, text
    assert is_limit_error("Maximum allowable Pan position is 3090")
    assert not is_limit_error("Illegal position argument")
    assert issubclass(PtuLimitError, PtuProtocolError)


# ------------------------------------------------------------------ oculomotor hw, exit 3
def test_a_unit_that_fails_at_init_exits_3_with_one_line(capsys):
    emu = emulator_for("profiles-dead")
    emu.faults.no_reply = True
    try:
        code = main(["hw", str(ONE_EYE), "--ptu", "left=ptuemu://profiles-dead"])
    finally:
        forget("profiles-dead")
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3, err
    assert err[-1].startswith("error: the hardware run cannot go on:") and "left" in err[-1]
    assert not any("internal error" in line for line in err)


def test_a_fault_mid_run_exits_3(capsys):
    emu = emulator_for("profiles-fault", profile=PROFILES["factory-d46"])
    done = threading.Event()

    def unplug_once_running():
        while not done.is_set():
            if sum(c.upper().startswith(("PS", "TS", "HP", "HT")) for c in emu.commands()) > 60:
                emu.unplug()
                return
            time.sleep(0.02)

    t = threading.Thread(target=unplug_once_running, daemon=True)
    t.start()
    try:
        code = main(["hw", str(ONE_EYE), "--ptu", "left=ptuemu://profiles-fault", "--json"])
    finally:
        done.set()
        forget("profiles-fault")
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["hardware"]["ended"].startswith("fault: left"), out["hardware"]["ended"]
    assert code == 3
    assert captured.err.strip().splitlines()[-1].startswith("error: the hardware run cannot go on")


# ------------------------------------------------------------------ the scenario
def test_two_factory_units_run_the_two_unit_scenario(capsys):
    """The two-unit scenario on two factory-like units (lower speed bound 31 that cannot be
    lowered, no ramps, echo after the command, banner with its prompt), each in its own
    process: it completes and meets its [expect]."""
    ptu = "left=emulate:factory-d46,right=emulate:factory-d46"
    code = main(["hw", str(TWO_UNITS), "--ptu", ptu, "--json"])
    out = json.loads(capsys.readouterr().out)
    hw = out["hardware"]
    assert hw["ended"] == "completed" and hw["ticks"] >= 297, hw["ended"]
    assert out["passed"] and code == 0, [e for e in out["expectations"] if not e["passed"]]
    for name, unit in hw["units"].items():
        assert unit["faults"] == 0 and unit["timeouts"] == 0, name
    assert hw["halted"] == {"left": True, "right": True}


def test_an_unknown_profile_is_refused_naming_the_option(capsys):
    code = main(["hw", str(ONE_EYE), "--ptu", "left=emulate:nonesuch"])
    err = capsys.readouterr().err
    assert code == 2 and "--ptu" in err and "factory-d46" in err


def test_emulate_ptu_lists_its_profiles(capsys):
    assert main(["emulate-ptu", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert all(f"'{name}':" in text for name in PROFILES), text
