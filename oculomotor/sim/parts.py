"""The parts one loop is made of (docs/design.md, section 7): scene, sources, actuators,
clock, sinks.

One frame: the :class:`Clock` ticks -> each eye's :class:`MeasurementSource` turns the
:class:`Scene` and the eye's :class:`EyePose` into an observation -> the eye steps
(observation in, command out) -> each unit's :class:`Actuator` applies the command and reports
the state the controller may use -> every :class:`Sink` sees the tick and the transitions.
``simulate`` is this loop with simulated parts; a real-time runner swaps in a wall clock,
real cameras and serial units. The simulated parts are here; the protocols are what a new
part implements.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from oculomotor.automaton.chart import Transition
from oculomotor.automaton.eye import AxisState, Command, EyeState, Observation
from oculomotor.models import kinematics as kin
from oculomotor.models.head import EyePlant, Head, Mount
from oculomotor.models.plant import AxisSim
from oculomotor.models.trajectory import Target


# ---------------------------------------------------------------- scene
class SceneAt(NamedTuple):
    """The scene at one time: every target's head-frame point (m)."""

    time_s: float
    points: list[tuple[float, float, float]]


class Scene:
    """What there is to see: the targets, as head-frame points at a time (no precomputation;
    each tick asks for its own time, once, and every eye's source shares the answer)."""

    def __init__(self, targets: Sequence[Target]):
        self.targets = tuple(targets)

    def at(self, t: float) -> SceneAt:
        return SceneAt(t, [target.point_at(t) for target in self.targets])


class EyePose(NamedTuple):
    """Where an eye is and where its camera points: the mount and the unit's angles."""

    mount: Mount
    pan_rad: float
    tilt_rad: float


# ---------------------------------------------------------------- measurement sources
class MeasurementSource(Protocol):
    """Turns what a camera would see (the scene now and the eye's pose) into an observation
    of the target, or None when it finds none."""

    def observe(self, scene: SceneAt, pose: EyePose) -> Observation | None: ...


@dataclass
class IdealSource:
    """Exact image errors (``K_im``) of the visible target nearest the image centre, plus
    Gaussian noise of ``noise_rad`` per axis drawn from ``rng`` (shared between eyes, so a
    scenario's seed decides every draw)."""

    pinhole: kin.Pinhole
    noise_rad: float
    rng: np.random.Generator

    def observe(self, scene: SceneAt, pose: EyePose) -> Observation | None:
        best: tuple[float, float] | None = None
        best_r2 = 0.0
        pan, tilt = pose.pan_rad, pose.tilt_rad
        k_im, in_view = kin.k_im_xyz, self.pinhole.in_view
        sight = pose.mount.sight
        for point in scene.points:
            d = sight(point)
            if d is None:
                continue
            dpsi, dth = k_im(pan, tilt, d[0], d[1], d[2])
            if not in_view(dpsi, dth):
                continue
            r2 = dpsi * dpsi + dth * dth
            if best is None or r2 < best_r2:
                best, best_r2 = (dpsi, dth), r2
        if best is None:
            return None
        if self.noise_rad > 0:
            n = self.rng.normal(0.0, self.noise_rad, 2)
            return Observation(best[0] + float(n[0]), best[1] + float(n[1]))
        return Observation(best[0], best[1])


# ---------------------------------------------------------------- actuators
class Actuator(Protocol):
    """One pan-tilt unit: takes pan and tilt together, reports the state the controller may
    use (measured or predicted)."""

    def state(self) -> EyeState: ...

    def apply(self, command: Command) -> tuple[float, float]:
        """Apply ``command`` for one period; return the inputs actually applied (after the
        unit's own limits)."""
        ...


class SimulatedUnit:
    """A simulated pan-tilt unit: two :class:`AxisSim` (exact dynamics, input limits, hard
    stops at the range ends)."""

    def __init__(self, plant: EyePlant, period_s: float, start: EyeState):
        self.plant = plant
        self._pan = AxisSim(plant.pan, period_s)
        self._tilt = AxisSim(plant.tilt, period_s)
        self._state = start

    def state(self) -> EyeState:
        return self._state

    def apply(self, command: Command) -> tuple[float, float]:
        (pa, pr), (ta, tr) = self._state
        pa, pr, pu = self._pan.step(pa, pr, command.u_pan)
        ta, tr, tu = self._tilt.step(ta, tr, command.u_tilt)
        self._state = EyeState(AxisState(pa, pr), AxisState(ta, tr))
        return pu, tu


# ---------------------------------------------------------------- clocks
class Clock(Protocol):
    """The frames of a run: ``(tick, time_s)`` pairs; ``n_ticks`` (None: open-ended)."""

    @property
    def period_s(self) -> float: ...

    @property
    def n_ticks(self) -> int | None: ...

    def __iter__(self) -> Iterator[tuple[int, float]]: ...


@dataclass(frozen=True)
class SimClock:
    """Simulated time: tick ``k`` at ``k * period_s``, as fast as the loop runs."""

    period_s: float
    n_ticks: int

    def __iter__(self) -> Iterator[tuple[int, float]]:
        Ts = self.period_s
        for k in range(self.n_ticks):
            yield k, k * Ts


class WallClock:
    """Real time for real units: tick ``k`` at ``t0 + k * period_s`` on the monotonic clock
    (``n_ticks`` None: until the loop stops). ``t0`` is when the loop starts, or, with
    ``lead_in``, the monotonic time it returns: it runs once the loop and its sinks have
    started (a run-up that brings the units onto their start line by t0 then has nothing
    between its end and the first frame). ``due`` is the monotonic time of the frame being
    run: a loop late to its frame can still see each unit where it was at the frame's time
    (the target is where it is at ``k * period_s``).

    A frame that is already past when the loop gets to it is dropped, not run late: ticks run
    back to back would tell the laws a period went by while the units moved for a few
    milliseconds. ``dropped`` counts them, and the tick numbers (and times ``k * period_s``)
    skip with the frames, so every tick's time is the wall time it ran at. ``late`` counts
    the frames that ran, but more than a quarter period after their time; frame 0 runs
    however late (the run starts from it), the frames after it are dropped to catch up."""

    def __init__(
        self,
        period_s: float,
        n_ticks: int | None = None,
        lead_in: Callable[[], float] | None = None,
    ):
        self.period_s = period_s
        self.n_ticks = n_ticks
        self.lead_in = lead_in
        self.t0: float | None = None  # the monotonic time of t = 0, once the loop started
        self.due: float | None = None
        self.dropped = 0
        self.late = 0

    def __iter__(self) -> Iterator[tuple[int, float]]:
        t0 = self.t0 = time.monotonic() if self.lead_in is None else self.lead_in()
        k = 0
        while self.n_ticks is None or k < self.n_ticks:
            now = time.monotonic()
            due = t0 + k * self.period_s
            if k > 0 and now > due + self.period_s:
                skip = int((now - due) // self.period_s)
                self.dropped += skip
                k += skip
                continue
            if now < due:
                time.sleep(due - now)
            elif now > due + 0.25 * self.period_s:
                self.late += 1
            self.due = due
            yield k, k * self.period_s
            k += 1


# ---------------------------------------------------------------- sinks
class EyeTick(NamedTuple):
    """What one eye did in one tick. ``state`` is the unit's state when the frame was taken
    (before the command); ``applied`` the inputs the unit applied; ``truth`` the primary
    target's unit-frame (pan, tilt), unwrapped in pan, for recording only (no eye sees it)."""

    name: str
    state: EyeState
    observation: Observation | None
    command: Command
    applied: tuple[float, float]
    truth: tuple[float, float]


class Tick(NamedTuple):
    """One frame of a run: every eye's tick, and the scene they saw (for recorders)."""

    tick: int
    time_s: float
    eyes: tuple[EyeTick, ...]
    scene: SceneAt
    coordination: int = -1  # the head coordinator's Region value (-1: no coordinator)


@dataclass(frozen=True)
class RunInfo:
    """What a sink learns when a run starts (``head``: the rig, when the loop knows it)."""

    name: str
    period_s: float
    n_ticks: int | None
    eyes: tuple[str, ...]
    head: Head | None = None


class Sink(Protocol):
    """Sees every tick and every transition of a run, in order."""

    def on_start(self, info: RunInfo) -> None: ...

    def on_tick(self, tick: Tick) -> None: ...

    def on_transition(self, transition: Transition) -> None: ...

    def on_end(self) -> None: ...


class BaseSink:
    """A sink that ignores everything: subclass it and override what you need."""

    def on_start(self, info: RunInfo) -> None:
        pass

    def on_tick(self, tick: Tick) -> None:
        pass

    def on_transition(self, transition: Transition) -> None:
        pass

    def on_end(self) -> None:
        pass
