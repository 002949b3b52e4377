"""Each unit's health through a hardware run: its faults and recoveries as transitions, and
the bytes each frame puts on its line (the line budget used).

A unit's fault (a timeout, garbage, a lost port) halts that unit and starts its recovery (the
driver's); the run goes on. The eye of a unit in fault is halted (its commands are not sent:
it scans nothing) while the other eyes go on, and the fault and the recovery are each a
:class:`~oculomotor.automaton.chart.Transition` of that eye (from its mode to ``halted``,
cause ``unit_fault``, and back, cause ``unit_recovered``; the numbers say why; ``halted`` is
no mode of the chart, so no saccade or reacquisition is counted from them), in the run's
log, its recording and its report, with one log line each. A unit still in fault
``give_up_s`` after the fault (it has stopped answering, or its port did not come back) ends
the run: it cannot go on, and the CLI exits 3.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from typing import Any

from oculomotor.automaton.chart import Transition
from oculomotor.sim.parts import BaseSink, Sink, Tick

logger = logging.getLogger("oculomotor.hw")

HALTED = "halted"  # the state a transition names while the eye's unit is in fault
UNIT_FAULT = "unit_fault"
UNIT_RECOVERED = "unit_recovered"
GIVE_UP_S = 2.0  # a unit in fault this long has stopped answering: the run ends


class UnitWatch(BaseSink):
    """Watches ``units`` (eye -> :class:`~oculomotor.hw.unit.PtuUnit`) after every tick
    (:meth:`check`, the run loop's ``stop``); transitions go to ``sinks`` and
    :attr:`transitions`."""

    def __init__(
        self, units: Mapping[str, Any], sinks: Sequence[Sink] = (), give_up_s: float = GIVE_UP_S
    ):
        self.units = units
        self.sinks = list(sinks)
        self.give_up_s = give_up_s
        self.transitions: list[Transition] = []
        self.faulted_at: dict[str, float] = {}  # eye -> monotonic time of its fault
        self.fault_s: dict[str, float] = dict.fromkeys(units, 0.0)  # time spent in fault
        self._tick = 0
        self._time_s = 0.0
        self._modes: dict[str, str] = {}
        self._bytes: dict[str, tuple[int, int]] = {}
        self.frame_bytes: dict[str, list[tuple[int, int]]] = {n: [] for n in units}
        self.frame_ticks: dict[str, list[int]] = {n: [] for n in units}  # each one's tick

    def on_tick(self, tick: Tick) -> None:
        self._tick, self._time_s = tick.tick, tick.time_s
        self._modes = {e.name: e.command.mode.label for e in tick.eyes}
        for name, unit in self.units.items():  # the bytes each frame put on the line
            st = unit.driver.stats
            last = self._bytes.get(name)
            now = (st.bytes_out, st.bytes_in)
            if last is not None:
                self.frame_bytes[name].append((now[0] - last[0], now[1] - last[1]))
                self.frame_ticks[name].append(tick.tick)
            self._bytes[name] = now

    def check(self) -> str | None:
        """After a tick: each change of a unit's health as a transition; why the run ends
        (a unit in fault for ``give_up_s``), or None."""
        now = time.monotonic()
        for name, unit in self.units.items():
            healthy = unit.healthy
            if not healthy and name not in self.faulted_at:
                self.faulted_at[name] = now
                fault = unit.fault
                self._emit(name, UNIT_FAULT, {"fault": f"{type(fault).__name__}: {fault}"})
                logger.warning("unit '%s' fault, its eye halted while it recovers: %s", name, fault)
            elif healthy and name in self.faulted_at:
                down = now - self.faulted_at.pop(name)
                self.fault_s[name] += down
                self._emit(name, UNIT_RECOVERED, {"down_s": round(down, 3)})
                logger.warning("unit '%s' recovered after %.2f s; its eye goes on", name, down)
        for name, t in self.faulted_at.items():
            if now - t >= self.give_up_s:
                return (
                    f"fault: {name}: no recovery within {self.give_up_s:g} s: "
                    f"{self.units[name].fault}"
                )
        return None

    def finish(self, result: Any) -> None:
        """The run ended: the time of the faults still in force counted, and the units'
        transitions put in ``result``'s log among the eyes' (in tick order)."""
        now = time.monotonic()
        for name, t in self.faulted_at.items():
            self.fault_s[name] += now - t
        result.transitions = sorted(
            [*result.transitions, *self.transitions], key=lambda tr: tr.tick
        )

    def _emit(self, eye: str, cause: str, numbers: dict[str, Any]) -> None:
        mode = self._modes.get(eye, "scan")
        source, target = (mode, HALTED) if cause == UNIT_FAULT else (HALTED, mode)
        tr = Transition(self._tick, self._time_s, eye, source, target, cause, numbers)
        self.transitions.append(tr)
        for s in self.sinks:
            s.on_transition(tr)
