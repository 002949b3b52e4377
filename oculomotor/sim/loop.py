"""The loop: one camera frame at a time, over pluggable parts (:mod:`oculomotor.sim.parts`).

Per tick, for each eye in the head's order: the unit's state -> the source observes the scene
from the eye's pose -> the eye steps (observation in, command out; its transitions reach the
sinks as they happen) -> the unit applies the command. Then every sink sees the tick. Data
flows down this list once per tick and never back up: the loop knows the scene only to hand it
to sources and to record the truth, which no eye sees.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from oculomotor.automaton.chart import Transition
from oculomotor.automaton.eye import Eye, EyeState
from oculomotor.automaton.head import HeadCoordinator, report_frames
from oculomotor.control.law import reset_laws
from oculomotor.errors import ConfigError
from oculomotor.models.geometry import unit_angles
from oculomotor.models.head import Head, Mount
from oculomotor.sim.parts import (
    Actuator,
    Clock,
    EyePose,
    EyeTick,
    MeasurementSource,
    RunInfo,
    Scene,
    SceneAt,
    Sink,
    Tick,
)

_TWO_PI = 2.0 * math.pi


def _reader(source: MeasurementSource) -> Callable[[SceneAt, EyePose], Any]:
    """How the loop asks ``source`` for a frame: its observation now, or, for a source that
    processes images (``lazy``), a function the eye calls only if it takes the frame in. A
    source that must see every frame (``capture``: a camera with latency,
    :mod:`oculomotor.sim.camera`) is given it and answers either way."""
    capture = getattr(source, "capture", None)
    if capture is not None:
        return capture
    if getattr(source, "lazy", False):
        return functools.partial(functools.partial, source.observe)
    return source.observe


@dataclass
class EyeSlot:
    """One eye of the loop with its parts."""

    eye: Eye
    mount: Mount
    source: MeasurementSource
    actuator: Actuator

    @property
    def name(self) -> str:
        return self.eye.name


class HeadLoop:
    """The eyes of a head, stepped together frame by frame.

    :meth:`step` advances one frame (a real-time runner or a coordinator can call it
    directly); :meth:`run` drives it from a clock, with the sinks told of the start and end.
    """

    def __init__(
        self,
        slots: Sequence[EyeSlot],
        scene: Scene,
        sinks: Sequence[Sink] = (),
        head: Head | None = None,
        coordinator: HeadCoordinator | None = None,
    ):
        self.slots = tuple(slots)
        self.head = head
        self.scene = scene
        self.sinks = tuple(sinks)
        self.coordinator = coordinator
        self._truth: list[tuple[float, float] | None] = [None] * len(self.slots)
        # how each slot's source is asked, decided once (two attribute misses per eye and
        # frame, each an AttributeError raised and caught, were ~1 us of a tick)
        self._reads = tuple(_reader(slot.source) for slot in self.slots)
        self._taken: dict[str, int] = {}  # frames each eye took in (a policy that learns)
        for slot in self.slots:
            slot.eye.subscribe(self._forward)
        if coordinator is not None:
            if tuple(e.name for e in coordinator.eyes) != tuple(s.name for s in self.slots):
                raise ConfigError(
                    "expected the coordinator's eyes to be the loop's, in the same order; got "
                    f"{[e.name for e in coordinator.eyes]} for {[s.name for s in self.slots]}",
                    key="coordinator",
                )
            coordinator.subscribe(self._forward)

    def _forward(self, transition: Transition) -> None:
        for sink in self.sinks:
            sink.on_transition(transition)

    def _truth_of(
        self, j: int, slot: EyeSlot, points: list[tuple[float, float, float]]
    ) -> tuple[float, float]:
        """The primary target's unit-frame angles, pan unwrapped along the run."""
        if not points:
            return (math.nan, math.nan)
        ang = unit_angles(slot.mount, points[0])
        if ang is None:
            return (math.nan, math.nan)
        pan, tilt = ang
        last = self._truth[j]
        if last is not None and abs(pan - last[0]) > math.pi:
            pan -= _TWO_PI * round((pan - last[0]) / _TWO_PI)
        out = (pan, tilt)
        self._truth[j] = out
        return out

    def _observe(self, j: int, scene: SceneAt, state: EyeState) -> Any:
        """Slot ``j``'s observation now (see :func:`_reader`)."""
        return self._reads[j](scene, EyePose(self.slots[j].mount, state[0][0], state[1][0]))

    def step(self, tick: int, time_s: float) -> Tick:
        if self.coordinator is not None:
            return self._step_head(tick, time_s)
        scene = self.scene.at(time_s)
        eyes = []
        for j, slot in enumerate(self.slots):
            state = slot.actuator.state()
            obs = self._observe(j, scene, state)
            rec = slot.eye.advance(tick, time_s, state, obs)
            report_frames((slot.eye,), time_s, (state,), (rec,), self._taken)
            if callable(obs):  # a lazy source: the frame the eye took in, if any
                obs = rec.observation
            applied = slot.actuator.apply(rec.command)
            truth = self._truth_of(j, slot, scene.points)
            eyes.append(EyeTick(slot.eye.name, state, obs, rec.command, applied, truth))
        out = Tick(tick, time_s, tuple(eyes), scene)
        for sink in self.sinks:
            sink.on_tick(out)
        return out

    def _step_head(self, tick: int, time_s: float) -> Tick:
        """A coordinated frame: every eye observes, the coordinator steps them together (it
        may start or end their saccades on the same tick), then every unit moves."""
        coord = self.coordinator
        assert coord is not None
        scene = self.scene.at(time_s)
        states = [slot.actuator.state() for slot in self.slots]
        obs = [self._observe(j, scene, st) for j, st in enumerate(states)]
        records = coord.step(tick, time_s, states, obs)
        eyes = []
        for j, slot in enumerate(self.slots):
            rec = records[j]
            seen = rec.observation if callable(obs[j]) else obs[j]
            applied = slot.actuator.apply(rec.command)
            truth = self._truth_of(j, slot, scene.points)
            eyes.append(EyeTick(slot.eye.name, states[j], seen, rec.command, applied, truth))
        out = Tick(tick, time_s, tuple(eyes), scene, int(coord.region))
        for sink in self.sinks:
            sink.on_tick(out)
        return out

    def run(self, clock: Clock, name: str = "") -> None:
        """Every frame of ``clock``, between :meth:`begin` and :meth:`finish`."""
        self.begin(clock, name)
        step = self.step
        for k, t in clock:
            step(k, t)
        self.finish()

    def begin(self, clock: Clock, name: str = "") -> None:
        """Start a run: laws that keep state between calls start afresh and every sink is
        told of the run (a runner that steps frames itself calls this, :meth:`step` per
        frame, then :meth:`finish`)."""
        info = RunInfo(
            name=name,
            period_s=clock.period_s,
            n_ticks=clock.n_ticks,
            eyes=tuple(s.name for s in self.slots),
            head=self.head,
        )
        # laws that keep state between calls (the saccade plans) start every run afresh, so a
        # run is the same whatever ran before it in this process
        reset_laws(slot.eye.laws for slot in self.slots)
        for sink in self.sinks:
            sink.on_start(info)

    def finish(self) -> None:
        """End a run: every sink is told."""
        for sink in self.sinks:
            sink.on_end()
