"""The eye's run-to-completion engine: one frame in, the record of the frame out.

A frame (:meth:`EyeEngine.begin`, then :meth:`EyeEngine.finish`) runs, in order: measurement
(or none) -> IK -> estimate -> guards -> transitions (run to completion, at most
:data:`MAX_MICROSTEPS`) -> the new mode's law, and returns an
:class:`~oculomotor.automaton.eye.records.EyeStep`. Between the two a coordinator may fire
events (:meth:`EyeEngine.fire` then :meth:`EyeEngine.settle`): the new mode's guards run on
the same frame.

The chart states the topology; the engine takes its transitions in one of two ways
(:class:`ChartEngine`) and records every one, with its cause and numbers, to its listeners.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable, Mapping

from oculomotor.automaton.chart import Event, EyeChart, Mode, Transition
from oculomotor.automaton.eye import actions
from oculomotor.automaton.eye.guards import Guard, bind_guards, cued
from oculomotor.automaton.eye.memory import EyeMemory
from oculomotor.automaton.eye.parts import EyeParts
from oculomotor.automaton.eye.records import EyeHooks, EyeState, EyeStep, Observation
from oculomotor.errors import SimulationError

MAX_MICROSTEPS = 4
# Each mode's label, indexed by the mode (an int): a frame counts its frames by label, and
# ``Mode.label`` is two Python-level enum lookups.
LABELS = tuple(m.label for m in sorted(Mode))
assert [int(m) for m in sorted(Mode)] == list(range(len(LABELS)))  # modes index tuples
STARTS_SACCADE = frozenset((Event.DETECTED_FAR, Event.PURSUIT_FAILED, Event.SEEN_FAR, Event.CUED))
ENDS_SACCADE = frozenset((Event.LANDED, Event.SACCADE_TIMEOUT))


class ChartEngine(enum.Enum):
    """How an eye takes a transition of its chart.

    ``TABLE`` (the default): the target comes from the chart's own transition table
    (:meth:`EyeChart.guard_table`) and the chart instance's configuration is set to it
    directly, ~2 us; no chart callbacks run (the chart states topology only).
    ``LIBRARY``: python-statemachine's ``send`` with its whole callback machinery, ~100 us a
    transition, which a simulation of many saccades would spend most of its time in. Both
    give the same transitions (tested on every paper scenario).
    """

    TABLE = "table"
    LIBRARY = "library"


class EyeEngine:
    """Runs an eye's frames over its parts and memory (see the module)."""

    def __init__(
        self,
        parts: EyeParts,
        memory: EyeMemory,
        engine: ChartEngine = ChartEngine.TABLE,
        guards: Mapping[Event | str, Guard] | None = None,
    ):
        self.parts = parts
        self.memory = memory
        self.kind = ChartEngine(engine)
        self.chart = EyeChart(self._on_change, start=memory.mode)
        table = EyeChart.guard_table()
        self.guards = bind_guards(table, guards)
        # what a frame tries, indexed by the mode (an int: a dict keyed by an enum hashes it
        # in Python on every frame): each mode's guards without the coordinator's own event,
        # whose guard never holds (GUARDS' ``cued``; a replacement for it is kept)
        self.frame_guards = tuple(
            tuple((ev, g) for ev, g in self.guards.get(mode, ()) if g is not cued)
            for mode in sorted(Mode)
        )
        self.targets = {(mode, ev): target for mode, row in table.items() for ev, target in row}
        self.listeners: list[Callable[[Transition], None]] = []
        # the unit's states of the last frames: an image reaches the eye the camera's latency
        # after it was taken, from the pose the unit had then
        self.poses: deque[EyeState] = deque(maxlen=parts.tracker.latency + 1)

    # ------------------------------------------------------------------ transitions
    def fire(self, event: Event, numbers: dict[str, object]) -> None:
        """Take ``event`` now, recorded with ``numbers``; an event the current mode does not
        take is a :class:`SimulationError`."""
        m = self.memory
        allowed = [ev for ev, _ in self.guards[m.mode]]
        if event not in allowed:
            raise SimulationError(
                f"eye '{self.parts.name}': event '{event.value}' is not allowed in mode "
                f"'{m.mode.label}'; expected one of {[e.value for e in allowed]}"
            )
        if event in STARTS_SACCADE:
            # the acceleration comes from a pursuit's long track only (see start_saccade)
            actions.start_saccade(self.parts, m, with_accel=m.mode is Mode.SMOOTH_PURSUIT)
            numbers.update(actions.vbar_numbers(m))
        f = m.frame
        f.cause_numbers = numbers
        f.cause = event.value
        if self.kind is ChartEngine.TABLE:
            source, target = m.mode, self.targets[(m.mode, event)]
            self.chart.current_state_value = target.label
            self._on_change(event.value, source.label, target.label)
        else:
            self.chart.send(event.value)
        actions.enter(self.parts, m, m.mode)

    def _on_change(self, event: str, source: str, target: str) -> None:
        m = self.memory
        m.mode = Mode[target.upper()]
        f = m.frame
        record = Transition(
            tick=f.tick,
            time_s=f.time_s,
            eye=self.parts.name,
            source=source,
            target=target,
            cause=f.cause,
            numbers=dict(f.cause_numbers),
        )
        f.transitions.append(record)
        for listener in self.listeners:
            listener(record)

    # ------------------------------------------------------------------ a frame
    def begin(
        self,
        tick: int,
        time_s: float,
        state: EyeState,
        obs: Observation | Callable[[], Observation | None] | None,
        hooks: EyeHooks | None,
    ) -> None:
        """The first half of a frame: measurement, estimate, guards and transitions.

        ``obs`` may be a function giving the frame's observation: it is called only if the
        eye takes the frame in (not in a saccade, not during a scan move), once, so a source
        that processes images processes none while the eye is ballistic."""
        m = self.memory
        f = m.frame
        f.tick, f.time_s = tick, time_s
        missed = tick - f.last_tick - 1 if f.last_tick >= 0 else 0
        f.last_tick = tick
        if missed > 0:
            actions.skip_frames(self.parts, m, state, missed)
        f.transitions = []
        poses = self.poses
        poses.append(state)
        f.capture = poses[0] if len(poses) == poses.maxlen else None
        f.real = state
        unit = m.unit
        if unit is not None:  # the state the frame's command will meet
            state = unit.observe(state)
            self.parts.tracker.lead = unit.delay
        f.hooks = hooks
        self.parts.laws.clear()
        if m.mode is Mode.SMOOTH_PURSUIT:
            m.pursuit.coasted = m.pursuit.coasted + 1 if obs is None else 0
        # The frame goes into the estimate once, by the first mode of this tick that uses
        # images: not a saccade or a scan move (ballistic), but the reacquire a saccade lands
        # in this tick does take it.
        f.estimated = False
        f.microsteps = 0
        f.taken = None
        if m.mode is Mode.SCAN and not m.scan.landed:
            obs = None
        if callable(obs):
            f.pending = obs
            obs = None
        else:
            f.pending = None
        f.state, f.obs = state, obs
        f.open = True
        self.settle()

    def settle(self, hold: bool = True) -> None:
        """Run the current mode's guards on this frame until none fires (run to completion).
        ``hold``: ask the frame's hooks before a saccade ends on its own guard."""
        m = self.memory
        f = m.frame
        state = f.state
        if state is None or not f.open:
            raise SimulationError(f"eye '{self.parts.name}': a frame's guards before update()")
        hooks = f.hooks if hold else None
        while True:
            mode = m.mode
            blind = mode is Mode.SACCADE or (mode is Mode.SCAN and not m.scan.landed)
            if not blind and not f.estimated:
                if f.pending is not None:  # the frame is processed now, and only now
                    f.obs = f.pending()
                    f.pending = None
                m.frames_processed[LABELS[mode]] += 1
                f.taken = f.obs
                self.estimate(state, f.obs)
                f.estimated = True
            seen = None if blind else f.obs
            for event, guard in self.frame_guards[mode]:
                numbers = guard(self.parts, m, state, seen)
                if numbers is not None:
                    if (
                        hooks is not None
                        and event in ENDS_SACCADE
                        and hooks.hold_exit(self.parts.name, event, numbers)
                    ):
                        return  # a coordinator lands the eyes together
                    f.microsteps += 1
                    if f.microsteps > MAX_MICROSTEPS:
                        raise SimulationError(
                            f"eye '{self.parts.name}': more than {MAX_MICROSTEPS} transitions "
                            f"at tick {f.tick} (Zeno loop)"
                        )
                    self.fire(event, numbers)
                    break
            else:
                return

    def estimate(self, state: EyeState, obs: Observation | None) -> None:
        """The frame into the track (the tracker's update), seen from the pose the unit had
        when the image was taken."""
        m = self.memory
        f = m.frame
        capture = f.real if f.capture is None else f.capture
        self.parts.tracker.update(m.track, state if capture is None else capture, obs)

    def finish(self, state: EyeState) -> EyeStep:
        """The second half of a frame: the current mode's law, and the frame's record."""
        m = self.memory
        f = m.frame
        unit = m.unit
        if unit is not None:
            state = f.state if state is f.real and f.state is not None else unit.ahead(state)
        if not f.estimated:
            self.estimate(state, None)
            f.estimated = True
        command = actions.act(self.parts, m, state, f.hooks)
        if unit is not None:
            unit.push(command.u_pan, command.u_tilt)
        f.open = False
        f.hooks = None
        return EyeStep(f.tick, f.taken, tuple(f.transitions), command)
