"""The eye as an API: :class:`Eye`, a thin facade over its parts, memory and engine.

A caller (the loop, a coordinator, a test) owns time and the unit: per camera frame it passes
the unit's :class:`~oculomotor.automaton.eye.records.EyeState` and what the camera saw
(:class:`~oculomotor.automaton.eye.records.Observation`, or None), and applies the command of
the returned :class:`~oculomotor.automaton.eye.records.EyeStep` (:meth:`Eye.advance`; or
:meth:`Eye.step` for the command alone). A coordinator steps an eye in two halves
(:meth:`Eye.update` with its :class:`~oculomotor.automaton.eye.records.EyeHooks`, then
:meth:`Eye.finish`); in between it may :meth:`Eye.send` or :meth:`Eye.cue` events (the eye runs
its guards again on the same frame), :meth:`Eye.release` a held landing, and :meth:`Eye.look_at`
a scanning eye's next fixation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from oculomotor.automaton.chart import Event, EyeChart, Mode, Transition
from oculomotor.automaton.config import Behavior
from oculomotor.automaton.eye.engine import ChartEngine, EyeEngine
from oculomotor.automaton.eye.guards import Guard
from oculomotor.automaton.eye.lawbank import LawBank
from oculomotor.automaton.eye.memory import EyeMemory
from oculomotor.automaton.eye.parts import EyeParts
from oculomotor.automaton.eye.records import (
    Command,
    EyeHooks,
    EyeState,
    EyeStep,
    Observation,
    SensorModel,
    TargetEstimate,
)
from oculomotor.automaton.eye.tracker import Tracker
from oculomotor.automaton.eye.unit import UnitPredictor
from oculomotor.automaton.scan import ScanPolicy, bind_policy
from oculomotor.control.law import UnitLaws
from oculomotor.errors import SimulationError
from oculomotor.models.estimator import KalmanConfig

FrameSource = Observation | Callable[[], Observation | None] | None


class Eye:
    """One eye: its statechart, tracker and laws.

    ``scan`` is the scan policy (default: the behaviour's fixations); ``start`` the initial
    mode (:data:`Mode.SMOOTH_PURSUIT` wants :meth:`start_on_target` before the first step);
    ``guards`` replaces guards of :data:`~oculomotor.automaton.eye.guards.GUARDS` by event;
    ``tracker`` replaces the Kalman tracker; ``sensor`` is what the eye knows of its camera
    (noise, latency, dropouts, false detections), which the tracker's measurement model
    follows. Laws may be shared between eyes (a stateful law
    is reset by the loop at the start of a run, :class:`~oculomotor.control.law.StatefulLaw`).
    """

    def __init__(
        self,
        name: str,
        behavior: Behavior,
        laws: UnitLaws,
        *,
        scan: ScanPolicy | None = None,
        start: Mode = Mode.SCAN,
        engine: ChartEngine = ChartEngine.TABLE,
        field_of_view_rad: tuple[float, float] | None = None,
        guards: Mapping[Event | str, Guard] | None = None,
        tracker: Tracker | None = None,
        sensor: SensorModel | None = None,
    ):
        self.name = name
        self.behavior = behavior
        self.laws = laws
        axes = laws.axes
        policy = behavior.scan if scan is None else scan
        self.parts = EyeParts(
            name=name,
            behavior=behavior,
            period_s=axes[0].model.period_s,
            laws=LawBank(name, axes),
            tracker=Tracker(behavior, (axes[0].model, axes[1].model), sensor)
            if tracker is None
            else tracker,
            scan=bind_policy(policy, axes, field_of_view_rad, name),
            limits=tuple((a.axis.angle_min_rad, a.axis.angle_max_rad) for a in axes),  # type: ignore[arg-type]
            field_of_view_rad=field_of_view_rad,
        )
        self.memory = EyeMemory(
            mode=start,
            unit=UnitPredictor((axes[0].axis, axes[1].axis), axes[0].model.period_s),
        )
        self.memory.scan.goal = self.parts.scan.fixation(name, 0)
        self._engine = EyeEngine(self.parts, self.memory, engine, guards)

    # ------------------------------------------------------------------ what it is
    @property
    def mode(self) -> Mode:
        """The current mode."""
        return self.memory.mode

    @property
    def engine(self) -> ChartEngine:
        return self._engine.kind

    @property
    def chart(self) -> EyeChart:
        return self._engine.chart

    @property
    def scan(self) -> ScanPolicy:
        return self.parts.scan

    @property
    def period_s(self) -> float:
        return self.parts.period_s

    @property
    def kalman(self) -> KalmanConfig:
        return self.parts.tracker.kalman

    @property
    def field_of_view_rad(self) -> tuple[float, float] | None:
        return self.parts.field_of_view_rad

    @property
    def saccade_count(self) -> int:
        return self.memory.saccade.count

    @property
    def handovers(self) -> list[tuple[int, tuple[float, float], dict]]:
        """The coordinator's look-ats: ``(tick, goal, numbers)``."""
        return self.memory.scan.handovers

    @property
    def frames_processed(self) -> dict[str, int]:
        """Frames taken in, per mode label."""
        return self.memory.frames_processed

    def subscribe(self, listener: Callable[[Transition], None]) -> None:
        """Call ``listener`` with every transition of this eye, as it happens."""
        self._engine.listeners.append(listener)

    def target_estimate(self) -> tuple[TargetEstimate, TargetEstimate] | None:
        """The estimated target per axis (pan, tilt), or None when the eye has no track."""
        return Tracker.estimate(self.memory.track)

    # ------------------------------------------------------------------ frames
    def advance(
        self, tick: int, time_s: float, state: EyeState, obs: FrameSource,
        hooks: EyeHooks | None = None,
    ) -> EyeStep:  # fmt: skip
        """One whole camera frame: ``state`` of the unit now, ``obs`` what the camera found
        (None: nothing; or a function giving it, called only if the eye takes the frame in).
        Returns the frame's record, whose command is for the next period."""
        self._engine.begin(tick, time_s, state, obs, hooks)
        return self._engine.finish(state)

    def step(self, tick: int, time_s: float, state: EyeState, obs: FrameSource) -> Command:
        """:meth:`advance`'s command alone."""
        return self.advance(tick, time_s, state, obs).command

    def update(
        self, tick: int, time_s: float, state: EyeState, obs: FrameSource,
        hooks: EyeHooks | None = None,
    ) -> None:  # fmt: skip
        """A frame's first half: measurement, estimate, guards and transitions, asking
        ``hooks`` (a coordinator's) where the eye would leave a saccade or a fixation."""
        self._engine.begin(tick, time_s, state, obs, hooks)

    def finish(self, state: EyeState) -> EyeStep:
        """A frame's second half: the current mode's law; the frame's record."""
        return self._engine.finish(state)

    def act(self, state: EyeState) -> Command:
        """:meth:`finish`'s command alone."""
        return self.finish(state).command

    # ------------------------------------------------------------------ a coordinator's
    def send(self, event: Event, **numbers: object) -> None:
        """Fire ``event`` now, recorded with ``numbers`` as its cause (a coordinator's
        command); within a frame the new mode's guards then run on it. An event the current
        mode does not take is a :class:`SimulationError`."""
        self._engine.fire(event, numbers)
        if self.memory.frame.open:
            self._engine.settle()

    def release(self, event: Event, **numbers: object) -> None:
        """End a saccade the coordinator held (``event``: ``landed`` or ``saccade_timeout``),
        then run the frame's guards without asking the coordinator again."""
        self._engine.fire(event, numbers)
        if self.memory.frame.open:
            self._engine.settle(hold=False)

    def start_on_target(self, angles: tuple[float, float], rates: tuple[float, float]) -> None:
        """Start tracking a target known at ``angles`` (unit frame) moving at ``rates``."""
        # The first step predicts before it updates: start one period earlier.
        Ts = self.period_s
        back = (angles[0] - Ts * rates[0], angles[1] - Ts * rates[1])
        self.parts.tracker.start(self.memory.track, back, rates)
        self.memory.saccade.pred[0] = (angles[0], rates[0])
        self.memory.saccade.pred[1] = (angles[1], rates[1])

    def cue(
        self,
        angles: tuple[float, float] | None = None,
        rates: tuple[float, float] = (0.0, 0.0),
        **numbers: object,
    ) -> None:
        """A coordinator sends the eye to a target now (event ``cued``: a saccade from scan,
        pursuit or reacquire). ``angles`` and ``rates`` (unit frame) start a new track where
        another eye says the target is (from scan they are needed); None keeps the eye's own
        track (joining a synchronous saccade)."""
        if angles is not None:
            self.parts.tracker.start(self.memory.track, angles, rates)
        self.send(Event.CUED, **numbers)

    def can_look_at(self, angles: tuple[float, float]) -> bool:
        """Whether ``angles`` (unit frame) are within the unit's ranges."""
        return all(lo <= a <= hi for a, (lo, hi) in zip(angles, self.parts.limits, strict=True))

    def view_pose(self, angles: tuple[float, float]) -> tuple[float, float] | None:
        """The pose nearest ``angles`` (unit frame) within the unit's ranges from which the
        camera still sees them, inside the middle half of its view (so a detection is
        likely); None when the unit cannot get them that near the image centre."""
        pose = self.parts.clip(angles)
        fov = self.parts.field_of_view_rad
        margin = (fov[0] / 4.0, fov[1] / 4.0) if fov is not None else (0.0, 0.0)
        if abs(pose[0] - angles[0]) > margin[0] or abs(pose[1] - angles[1]) > margin[1]:
            return None
        return pose

    def look_at(self, angles: tuple[float, float], **numbers: object) -> None:
        """A coordinator sends a scanning eye to look at ``angles`` (unit frame) next: a scan
        move there, then a dwell, in which the eye detects what it sees as on any fixation.
        An eye already dwelling within the reacquire radius of ``angles`` stays. ``numbers``
        are kept with the hand-over (:attr:`handovers`)."""
        m = self.memory
        if m.mode is not Mode.SCAN:
            raise SimulationError(
                f"eye '{self.name}': look_at needs mode 'scan', not '{m.mode.label}'"
            )
        if not self.can_look_at(angles):
            raise SimulationError(f"eye '{self.name}': {angles} is outside the unit's range")
        sc = m.scan
        g = sc.goal
        r = self.behavior.reacquire_radius_rad
        if sc.landed and abs(g[0] - angles[0]) <= r and abs(g[1] - angles[1]) <= r:
            return
        sc.goal = (float(angles[0]), float(angles[1]))
        sc.landed = False
        sc.dwell_ticks = 0
        sc.handovers.append((m.frame.tick, sc.goal, dict(numbers)))
