"""Replies paired with their commands by sequence (oculomotor.hw.link's books): a reply that
comes late, after its exchange gave up, is never taken for another command's, whether it
comes before a later query is written (its value would be that query's answer), during a
later command's exchange (a value where an acknowledgement is due), or among drawn lost,
garbled and late replies (Hypothesis, a few examples: each is real time)."""

from __future__ import annotations

import itertools
import threading
import time

import pytest
import serial
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import oculomotor.hw.driver  # noqa: F401  (registers the ptuemu:// handler)
from oculomotor.errors import PtuProtocolError, PtuTimeout
from oculomotor.hw.d46 import Axis, Cmd
from oculomotor.hw.emulator import Emulator, register
from oculomotor.hw.link import LinkStats, PtuLink

_names = itertools.count()
BAUD = 115200


def link_to(emu: Emulator, timeout_s: float = 0.05) -> PtuLink:
    name = f"resync-{next(_names)}"
    register(name, emu)
    link = PtuLink(
        name, f"ptuemu://{name}", BAUD, timeout_s, serial.serial_for_url,
        threading.Condition(threading.RLock()), LinkStats(),
    )  # fmt: skip
    link.open()
    link.exchange_retry([(Cmd.ECHO_OFF, None, None)], tolerant=True)
    link.exchange_retry([(Cmd.TERSE, None, None)], tolerant=True)
    return link


def place(emu: Emulator, pan: int) -> None:
    """Put the emulated pan axis at rest at ``pan`` (no command: no reply owed)."""
    with emu._cond:
        m = emu.axes[Axis.PAN].motion
        m.advance(emu.now())
        m.position, m.velocity, m.plan, m.end_position = float(pan), 0.0, [], None


def pan(link: PtuLink) -> int:
    r, _ = link.exchange([(Cmd.POSITION, Axis.PAN, None)])
    assert isinstance(r[0].value, int)
    return r[0].value


def test_a_late_value_is_not_the_next_querys_answer():
    emu = Emulator(baud=BAUD)
    link = link_to(emu)
    place(emu, 500)
    emu.faults.reply_delay_s = 0.25
    with pytest.raises(PtuTimeout):
        pan(link)  # its '* 500' comes 0.25 s later, owed
    assert link.value_owed
    place(emu, 800)
    link.reply_timeout_s = 0.6
    assert pan(link) == 800  # not the late '* 500'
    assert link._stats.late_replies == 1 and not link.value_owed


def test_a_late_value_during_a_command_pays_its_own_query():
    emu = Emulator(baud=BAUD)
    link = link_to(emu)
    place(emu, 500)
    emu.faults.reply_delay_s = 0.15
    with pytest.raises(PtuTimeout):
        pan(link)
    link.reply_timeout_s = 0.6
    # the late '* 500' arrives while this acknowledgement is due: it is the query's, paid
    link.exchange([(Cmd.SPEED, Axis.PAN, 100)])
    assert link._stats.late_replies == 1 and link.owed == 0


def test_a_late_refusal_is_not_the_next_querys():
    """A refusal that comes after its exchange gave up (the factory unit's answer to PL0,
    late on a loaded machine) was taken for the next query's reply: 'the unit refused PR',
    and the unit was refused at init. The line is in order: it is the earlier command's."""
    emu = Emulator(baud=BAUD)
    link = link_to(emu)
    place(emu, 500)
    emu.faults.reply_delay_s = 0.15
    with pytest.raises(PtuTimeout):
        link.exchange([(Cmd.SPEED, Axis.PAN, 10**6)])  # refused, 0.15 s late: owed
    assert link.owed == 1
    link.reply_timeout_s = 0.6
    assert pan(link) == 500  # its '! Maximum allowable ...' pays the speed's, not this
    assert link._stats.late_replies == 1 and link.owed == 0


def _a_speed_given_up():
    """A link whose first command, a speed the unit refuses, timed out: its refusal comes
    0.3 s late (owed); the line answers on time again."""
    emu = Emulator(baud=BAUD)
    link = link_to(emu)
    emu.faults.reply_delay_s = 0.3
    with pytest.raises(PtuTimeout):
        link.exchange([(Cmd.SPEED, Axis.PAN, 10**6)])
    emu.faults.reply_delay_s = 0.0
    return emu, link


def test_a_commands_own_refusal_is_its_own_with_an_earlier_trys_still_to_come():
    """A command retried after its first try's reply is late (owed): the retry's refusal,
    on time, is the retry's (the first try's comes later, out of order, and pays what is
    owed), not a late one taken for the earlier try while the retry times out (which refused
    factory units at init on a line with 10 % of its replies 1.5 s late)."""
    _emu, link = _a_speed_given_up()
    with pytest.raises(PtuProtocolError, match="refused 'PS"):
        link.exchange([(Cmd.SPEED, Axis.PAN, 10**6)])
    time.sleep(0.4)
    link.drain()  # the first try's refusal, late: paid, not raised
    assert link.owed == 0 and link._stats.late_replies == 1


def test_an_acknowledgement_on_time_is_a_speeds_not_a_late_commands():
    """A command given up on (its refusal 0.3 s late), then a speed sent without waiting and
    acknowledged at once: the acknowledgement pays the speed's, so the late refusal pays the
    given-up command's and is no refusal of the speed (which ended slews on factory units
    with 10 % of replies 1.5 s late: 'the unit refused a command', PL0's late refusal)."""
    _emu, link = _a_speed_given_up()
    link.send([(Cmd.SPEED, Axis.PAN, 100)])
    time.sleep(0.05)
    link.drain()  # the speed's '*'
    time.sleep(0.35)
    link.drain()  # the first command's refusal, late: paid, not raised
    assert link.owed == 0 and link._stats.late_replies == 1


@settings(
    max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(
    seed=st.integers(0, 2**16),
    lost=st.sampled_from([0.0, 0.1]),
    garbled=st.sampled_from([0.0, 0.1]),
    late=st.sampled_from([0.1, 0.3]),
)
def test_drawn_faults_never_give_another_querys_value(seed, lost, garbled, late):
    emu = Emulator(baud=BAUD)
    link = link_to(emu, timeout_s=0.03)
    link.horizon_s = 0.4  # the drawn late replies are 0.2 s late
    emu.faults.late_s = 0.2
    emu.faults.lost, emu.faults.garbled, emu.faults.late = lost, garbled, late
    emu.faults.reseed(seed)
    answered = 0
    for i in range(12):
        place(emu, 100 * i - 600)
        try:
            value = pan(link)
        except (PtuTimeout, PtuProtocolError):
            continue
        assert value == 100 * i - 600, (i, value, link._stats)
        answered += 1
    assert answered >= 3
