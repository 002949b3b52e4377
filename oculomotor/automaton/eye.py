"""One eye as an API: an observation in, a command out, per camera frame (DESIGN section 6).

:meth:`Eye.step` runs, in order: measurement (or none) -> IK -> estimator -> guards ->
transitions (run to completion, at most :data:`MAX_MICROSTEPS`) -> the new mode's law. The
caller (the loop, a coordinator, a test) owns time and the unit: it passes the unit's
:class:`EyeState` and what the camera saw (:class:`Observation`, or None), and applies the
returned :class:`Command`.

The topology is the chart's (:meth:`~oculomotor.automaton.chart.EyeChart.guard_table`); the
eye supplies one guard predicate per event, named ``_guard_<event>``, and refuses to be built
if the two disagree. Guards are tried in the chart's order and the first that holds fires.
A coordinator drives an eye through :meth:`Eye.send` (public events), :meth:`Eye.cue` (a
saccade now, event ``cued``) and :meth:`Eye.look_at` (a scanning eye's next fixation), steps it
in two halves (:meth:`Eye.update`, then :meth:`Eye.act`, with :meth:`Eye.resume` after its own
sends in between), may hold its saccade exits (``exit_hold``) and its scan dwell
(``scan_gate``), and observes it through :attr:`Eye.mode`, :meth:`Eye.subscribe` and
:meth:`Eye.target_estimate` (see :mod:`oculomotor.automaton.head`).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from oculomotor.automaton.chart import Event, EyeChart, Mode, Transition
from oculomotor.automaton.config import Behavior
from oculomotor.automaton.scan import ScanPolicy, bind_policy
from oculomotor.control.law import AxisLaws, Law, LawInfo, LawStatus, UnitLaws
from oculomotor.errors import SimulationError
from oculomotor.models import kinematics as kin
from oculomotor.models.estimator import KalmanConfig, KalmanState, kf_init, kf_step
from oculomotor.models.plant import AxisKind, TrackingModel, zoh

MAX_MICROSTEPS = 4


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


AXES = ("pan", "tilt")
_PURSUIT, _SACCADE = 0, 1
_STARTS_SACCADE = frozenset((Event.DETECTED_FAR, Event.PURSUIT_FAILED, Event.SEEN_FAR, Event.CUED))
_ENDS_SACCADE = frozenset((Event.LANDED, Event.SACCADE_TIMEOUT))


class AxisState(NamedTuple):
    """One axis of a unit as the controller may use it."""

    angle_rad: float
    rate_rad_s: float


class EyeState(NamedTuple):
    """Both axes of an eye's unit (angles in the unit's own frame)."""

    pan: AxisState
    tilt: AxisState


class Observation(NamedTuple):
    """Image errors of the target the camera found (radians): azimuth and elevation of its
    direction in the camera frame (:func:`oculomotor.models.kinematics.k_im`)."""

    d_psi_rad: float
    d_theta_rad: float


class Command(NamedTuple):
    """What an eye asks of its unit for one period, and why.

    ``u_*``: the axis input (commanded rate for a velocity servo, acceleration for a double
    integrator); ``horizon_*``: the saccade's frames left to landing per axis (0 landed, -1
    outside saccades or when no landing exists).
    """

    mode: Mode
    u_pan: float
    u_tilt: float
    horizon_pan: int
    horizon_tilt: int


class TargetEstimate(NamedTuple):
    """The eye's belief about the target on one axis (unit frame): angle, rate, and the
    model input ``v_bar`` a saccade would use."""

    angle_rad: float
    rate_rad_s: float
    accel_rad_s2: float


class _TargetPredictor:
    """Exact discrete target model ``[angle, rate]`` with input ``v`` (leak 1/tau_t)."""

    def __init__(self, model: TrackingModel):
        tau = model.target_time_constant_s
        leak = 0.0 if math.isinf(tau) else 1.0 / tau
        A, B = zoh(np.array([[0.0, 1.0], [0.0, -leak]]), np.array([[0.0], [1.0]]), model.period_s)
        self.a00, self.a01 = float(A[0, 0]), float(A[0, 1])
        self.a10, self.a11 = float(A[1, 0]), float(A[1, 1])
        self.e0, self.e1 = float(B[0, 0]), float(B[1, 0])
        self.leak = leak

    def step(self, angle: float, rate: float, v: float) -> tuple[float, float]:
        return (
            self.a00 * angle + self.a01 * rate + self.e0 * v,
            self.a10 * angle + self.a11 * rate + self.e1 * v,
        )


def kalman_config(behavior: Behavior, period_s: float) -> KalmanConfig:
    e = behavior.estimator
    return KalmanConfig(
        period_s=period_s,
        jerk_psd=e.jerk_psd,
        meas_var_rad2=e.meas_var_rad2,
        init_rate_var=e.init_rate_var,
        init_accel_var=e.init_accel_var,
    )


class Eye:
    """One eye: its statechart, estimator and laws. Laws are stateless and may be shared.

    ``scan`` is the scan policy (default: the behaviour's fixations); ``start`` the initial
    mode (:data:`Mode.SMOOTH_PURSUIT` wants :meth:`start_on_target` before the first step).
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
    ):
        self.name = name
        self.behavior = behavior
        self.laws = laws
        axes: tuple[AxisLaws, AxisLaws] = laws.axes
        self.field_of_view_rad = field_of_view_rad
        policy = behavior.scan if scan is None else scan
        self.scan: ScanPolicy = bind_policy(policy, axes, field_of_view_rad, name)
        self.period_s = axes[0].model.period_s
        self.kalman = kalman_config(behavior, self.period_s)
        self._pursuit_laws: tuple[Law, Law] = (axes[0].pursuit, axes[1].pursuit)
        self._saccade_laws: tuple[Law, Law] = (axes[0].saccade, axes[1].saccade)
        self._servo = tuple(a.axis.kind is AxisKind.VELOCITY_SERVO for a in axes)
        self._limits = tuple((a.axis.angle_min_rad, a.axis.angle_max_rad) for a in axes)
        self._predictors = (_TargetPredictor(axes[0].model), _TargetPredictor(axes[1].model))
        self._listeners: list[Callable[[Transition], None]] = []
        self._tick = 0
        self._time = 0.0
        self._cause = ""
        self._cause_numbers: dict[str, object] = {}
        self._mode = start
        self.engine = ChartEngine(engine)
        self.chart = EyeChart(self._on_change, start=start)
        table = EyeChart.guard_table()
        self._guards = self._bind_guards(table)
        self._targets = {(mode, ev): target for mode, row in table.items() for ev, target in row}
        self._kf: list[KalmanState | None] = [None, None]
        # saccade / prediction state per axis: predicted target (angle, rate), v_bar
        self._pred: list[tuple[float, float]] = [(0.0, 0.0), (0.0, 0.0)]
        self._vbar = [0.0, 0.0]
        self._accel_ticks = 0  # frames the saccade still holds the acceleration estimate
        self._saccade_ticks = 0
        self._saccade_planned = 0  # frames to landing planned at the saccade's onset
        self._reacquire_ticks = 0
        self._coasted = 0  # frames of pursuit on the prediction alone (no image)
        self._reacq_seen = 0  # frames of this reacquire that showed the target
        self._reacq_seen_tick = -1
        self._fix_index = 0
        self._dwell_ticks = 0
        self._scan_goal: tuple[float, float] = self.scan.fixation(name, 0)
        self._landed_goal = False
        self._reacquired: tuple[float, float] | None = None
        self.saccade_count = 0
        self.handovers: list[tuple[int, tuple[float, float], dict]] = []
        self.frames_processed: dict[str, int] = {m.label: 0 for m in Mode}
        self.frame: Observation | None = None
        self._tick_frame: Callable[[], Observation | None] | None = None
        # A coordinator's hooks: ``exit_hold(eye, event, numbers)`` is asked before a saccade
        # ends (landed, timeout) and True keeps the eye in it (the coordinator lands eyes
        # together); ``scan_gate(eye)`` is asked when a fixation's dwell ends and False keeps
        # the eye on it (yoked scanning).
        self.exit_hold: Callable[[Eye, Event, dict], bool] | None = None
        self.scan_gate: Callable[[Eye], bool] | None = None
        self._estimated = False
        self._microsteps = 0
        self._tick_state: EyeState | None = None
        self._tick_obs: Observation | None = None
        self._memo: list[tuple[tuple[float, ...], tuple[float, LawInfo]] | None] = [None] * 4

    def _bind_guards(
        self, table: dict[Mode, tuple[tuple[Event, Mode], ...]]
    ) -> dict[Mode, tuple[tuple[Event, Callable[..., dict | None]], ...]]:
        events = {ev for row in table.values() for ev, _ in row}
        have = {n[len("_guard_") :] for n in dir(self) if n.startswith("_guard_")}
        missing = sorted(e.value for e in events if e.value not in have)
        extra = sorted(have - {e.value for e in events})
        if missing or extra:
            raise TypeError(
                f"{type(self).__name__}: guards must match the chart's events; missing "
                f"{missing}, not in the chart {extra}"
            )
        return {
            mode: tuple((ev, getattr(self, f"_guard_{ev.value}")) for ev, _ in row)
            for mode, row in table.items()
        }

    # ------------------------------------------------------------------ public API
    @property
    def mode(self) -> Mode:
        """The chart's current mode (kept by the chart's transition callback)."""
        return self._mode

    def subscribe(self, listener: Callable[[Transition], None]) -> None:
        """Call ``listener`` with every transition of this eye, as it happens."""
        self._listeners.append(listener)

    def send(self, event: Event, **numbers: object) -> None:
        """Fire ``event`` now (a coordinator's command, or a guard's): the transition is
        recorded with ``numbers`` as its cause. An event the current mode does not take is
        a :class:`SimulationError`."""
        allowed = [ev for ev, _ in self._guards[self._mode]]
        if event not in allowed:
            raise SimulationError(
                f"eye '{self.name}': event '{event.value}' is not allowed in mode "
                f"'{self._mode.label}'; expected one of {[e.value for e in allowed]}"
            )
        if event in _STARTS_SACCADE:
            # the acceleration comes from a pursuit's long track only (see _start_saccade)
            self._start_saccade(with_accel=self._mode is Mode.SMOOTH_PURSUIT)
            numbers.update(self._vbar_numbers())
        self._cause_numbers = numbers
        self._cause = event.value
        if self.engine is ChartEngine.TABLE:
            source, target = self._mode, self._targets[(self._mode, event)]
            self.chart.current_state_value = target.label
            self._on_change(event.value, source.label, target.label)
        else:
            self.chart.send(event.value)
        self._enter(self._mode)

    def start_on_target(self, angles: tuple[float, float], rates: tuple[float, float]) -> None:
        """Start tracking a target known at ``angles`` (unit frame) moving at ``rates``."""
        # The first step predicts before it updates: start one period earlier.
        Ts = self.period_s
        for i in range(2):
            self._kf[i] = kf_init(self.kalman, angles[i] - Ts * rates[i], rates[i], 0.0)
            self._pred[i] = (angles[i], rates[i])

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
            for i in range(2):
                self._kf[i] = kf_init(self.kalman, angles[i], rates[i], 0.0)
        self.send(Event.CUED, **numbers)

    def can_look_at(self, angles: tuple[float, float]) -> bool:
        """Whether ``angles`` (unit frame) are within the unit's ranges."""
        return all(lo <= a <= hi for a, (lo, hi) in zip(angles, self._limits, strict=True))

    def view_pose(self, angles: tuple[float, float]) -> tuple[float, float] | None:
        """The pose nearest ``angles`` (unit frame) within the unit's ranges from which the
        camera still sees them, inside the middle half of its view (so a detection is
        likely); None when the unit cannot get them that near the image centre."""
        lim = self._limits
        pose = (
            min(max(angles[0], lim[0][0]), lim[0][1]),
            min(max(angles[1], lim[1][0]), lim[1][1]),
        )
        fov = self.field_of_view_rad
        margin = (fov[0] / 4.0, fov[1] / 4.0) if fov is not None else (0.0, 0.0)
        if abs(pose[0] - angles[0]) > margin[0] or abs(pose[1] - angles[1]) > margin[1]:
            return None
        return pose

    def look_at(self, angles: tuple[float, float], **numbers: object) -> None:
        """A coordinator sends a scanning eye to look at ``angles`` (unit frame) next: a scan
        move there, then a dwell, in which the eye detects what it sees as on any fixation.
        An eye already dwelling within the reacquire radius of ``angles`` stays. ``numbers``
        are kept with the hand-over (:attr:`handovers`)."""
        if self._mode is not Mode.SCAN:
            raise SimulationError(
                f"eye '{self.name}': look_at needs mode 'scan', not '{self._mode.label}'"
            )
        if not self.can_look_at(angles):
            raise SimulationError(f"eye '{self.name}': {angles} is outside the unit's range")
        g = self._scan_goal
        r = self.behavior.reacquire_radius_rad
        if self._landed_goal and abs(g[0] - angles[0]) <= r and abs(g[1] - angles[1]) <= r:
            return
        self._scan_goal = (float(angles[0]), float(angles[1]))
        self._landed_goal = False
        self._dwell_ticks = 0
        self.handovers.append((self._tick, self._scan_goal, dict(numbers)))

    def target_estimate(self) -> tuple[TargetEstimate, TargetEstimate] | None:
        """The estimated target per axis (pan, tilt), or None when the eye has no track."""
        a, b = self._kf
        if a is None or b is None:
            return None
        return (
            TargetEstimate(a.angle, a.rate, a.accel),
            TargetEstimate(b.angle, b.rate, b.accel),
        )

    def step(self, tick: int, time_s: float, state: EyeState, obs: Observation | None) -> Command:
        """One camera frame: ``state`` of the unit now, ``obs`` what the camera found (None:
        nothing). Returns the command for the next period. The same as :meth:`update` then
        :meth:`act`, between which a coordinator may :meth:`send` or :meth:`cue`."""
        self.update(tick, time_s, state, obs)
        return self.act(state)

    def update(
        self,
        tick: int,
        time_s: float,
        state: EyeState,
        obs: Observation | Callable[[], Observation | None] | None,
    ) -> None:
        """The first half of a frame: measurement, estimate, guards and transitions.

        ``obs`` may be a function giving the frame's observation: it is called only if the
        eye takes the frame in (not in a saccade, not during a scan move), once, so a source
        that processes images processes none while the eye is ballistic.
        :attr:`frames_processed` counts the frames taken in, per mode."""
        self._tick, self._time = tick, time_s
        self._memo[0] = self._memo[1] = self._memo[2] = self._memo[3] = None
        if self._mode is Mode.SMOOTH_PURSUIT:
            self._coasted = self._coasted + 1 if obs is None else 0
        # The frame goes into the estimate once, by the first mode of this tick that uses
        # images: not a saccade or a scan move (ballistic), but the reacquire a saccade lands
        # in this tick does take it.
        self._estimated = False
        self._microsteps = 0
        self.frame = None  # the frame's observation, if taken in
        if self._mode is Mode.SCAN and not self._landed_goal:
            obs = None
        if callable(obs):
            self._tick_frame = obs
            obs = None
        else:
            self._tick_frame = None
        self._tick_state, self._tick_obs = state, obs
        self._run()

    def resume(self) -> None:
        """Run this frame's guards again after a coordinator's :meth:`send` (the new mode
        may take more transitions on the same frame, e.g. a landing found at once)."""
        self._run()

    def _run(self) -> None:
        state, obs = self._tick_state, self._tick_obs
        if state is None:
            raise SimulationError(f"eye '{self.name}': resume() before update()")
        hold = self.exit_hold
        while True:
            m = self._mode
            blind = m is Mode.SACCADE or (m is Mode.SCAN and not self._landed_goal)
            if not blind and not self._estimated:
                if self._tick_frame is not None:  # the frame is processed now, and only now
                    obs = self._tick_obs = self._tick_frame()
                    self._tick_frame = None
                self.frames_processed[m.label] += 1
                self.frame = obs
                self._estimate(state, obs)
                self._estimated = True
            seen = None if blind else obs
            for event, guard in self._guards[m]:
                numbers = guard(state, seen)
                if numbers is not None:
                    if hold is not None and event in _ENDS_SACCADE and hold(self, event, numbers):
                        return  # a coordinator lands the eyes together
                    self._microsteps += 1
                    if self._microsteps > MAX_MICROSTEPS:
                        raise SimulationError(
                            f"eye '{self.name}': more than {MAX_MICROSTEPS} transitions at tick "
                            f"{self._tick} (Zeno loop)"
                        )
                    self.send(event, **numbers)
                    break
            else:
                return

    def act(self, state: EyeState) -> Command:
        """The second half of a frame: the current mode's law, the command it gives."""
        if not self._estimated:
            self._estimate(state, None)
            self._estimated = True
        return self._act(state)

    # ------------------------------------------------------------------ transitions
    def _on_change(self, event: str, source: str, target: str) -> None:
        self._mode = Mode[target.upper()]
        record = Transition(
            tick=self._tick,
            time_s=self._time,
            eye=self.name,
            source=source,
            target=target,
            cause=self._cause,
            numbers=dict(self._cause_numbers),
        )
        for listener in self._listeners:
            listener(record)

    def _enter(self, mode: Mode) -> None:
        if mode is Mode.SACCADE:
            self.saccade_count += 1
            self._saccade_ticks = 0
            self._saccade_planned = -1
        elif mode is Mode.REACQUIRE:
            self._reacquire_ticks = 0
            self._reacq_seen = 0
            self._reacq_seen_tick = -1
        elif mode is Mode.SMOOTH_PURSUIT and self._reacquired is not None:
            # Found after a ballistic saccade: restart the filter at the measured angle with
            # the predicted rate and input (the ballistic prediction is the best prior).
            for i in range(2):
                rate = self._pred[i][1]
                accel = self._vbar[i] - self._predictors[i].leak * rate
                self._kf[i] = kf_init(self.kalman, self._reacquired[i], rate, accel)
            self._reacquired = None
        elif mode is Mode.SCAN:
            # Start with the target's expected area: the track keeps predicting (no image
            # during scan moves) and is searched while it still says where the target is
            # (see _next_scan_goal); then the policy's fixations.
            self._scan_goal = self._next_scan_goal()
            self._landed_goal = False
            self._dwell_ticks = 0
        elif mode is Mode.SMOOTH_PURSUIT:
            self._coasted = 0

    # ------------------------------------------------------------------ guards
    # One per chart event, tried in the chart's order; a guard returns the numbers to record
    # with the transition when it holds, else None.
    def _guard_detected_track(self, state: EyeState, obs: Observation | None) -> dict | None:
        if obs is None or self._kf[0] is None or not self._pursuit_feasible(state):
            return None
        return self._numbers(state)

    def _guard_detected_far(self, state: EyeState, obs: Observation | None) -> dict | None:
        if obs is None or self._kf[0] is None or not self._landable(state):
            return None
        return self._numbers(state)

    def _landable(self, state: EyeState) -> bool:
        """Whether a saccade to the track (as one started now would predict it) can land:
        a target seen where the unit cannot go (beyond its range, or outrunning it) is
        watched, not chased with a saccade refused every frame."""
        for i in range(2):
            kf = self._kf[i]
            if kf is None:
                return False
            cam = state[i]
            vbar = self._predictors[i].leak * kf.rate
            p = (cam[0], cam[1], kf.angle - cam[0], kf.rate - cam[1], vbar)
            if self._call(_SACCADE, i, p)[1].status is LawStatus.INFEASIBLE:
                return False
        return True

    def _guard_pursuit_failed(self, state: EyeState, obs: Observation | None) -> dict | None:
        if obs is None and self._coasted <= self.behavior.estimator.coast_frames:
            # A frame without the target: pursue the prediction while it is still good
            # (a dropped frame or a blink is not a lost target).
            if self._pursuit_feasible(state) and self._knows_where(self._coast_sigma()):
                return None
        elif obs is not None and self._pursuit_feasible(state):
            return None
        return {"visible": obs is not None, **self._numbers(state)}

    def _guard_landed(self, state: EyeState, obs: Observation | None) -> dict | None:
        for i in range(2):
            if self._saccade_law(i, state[i])[1].status is not LawStatus.LANDED:
                return None
        return {"ticks": self._saccade_ticks}

    def _guard_unreachable(self, state: EyeState, obs: Observation | None) -> dict | None:
        # only at onset: a plan made then stays reachable under the model it was made with
        if self._saccade_ticks > 0:
            return None
        for i, ax in enumerate(AXES):
            if self._saccade_law(i, state[i])[1].status is LawStatus.INFEASIBLE:
                return {"axis": ax, **self._numbers(state)}
        return None

    def _guard_saccade_timeout(self, state: EyeState, obs: Observation | None) -> dict | None:
        limit = self._saccade_planned + self.behavior.saccade_timeout_s / self.period_s
        if self._saccade_planned >= 0 and self._saccade_ticks >= limit:
            return {"ticks": self._saccade_ticks, "planned_ticks": self._saccade_planned}
        return None

    def _guard_found(self, state: EyeState, obs: Observation | None) -> dict | None:
        if obs is not None and self._reacq_seen_tick != self._tick:
            self._reacq_seen += 1
            self._reacq_seen_tick = self._tick
        r = self.behavior.reacquire_radius_rad
        if obs is None or abs(obs.d_psi_rad) > r or abs(obs.d_theta_rad) > r:
            return None
        pan, tilt = state[0][0], state[1][0]
        seen = kin.target_angles(obs.d_psi_rad, obs.d_theta_rad, pan, tilt)
        for i in range(2):  # pursuit must hold the target where it was found
            cam = state[i]
            angle, rate = float(seen[i]), self._pred[i][1]
            if not self._call(_PURSUIT, i, (cam[0], cam[1], angle - cam[0], rate - cam[1]))[
                1
            ].feasible:
                return None
        self._reacquired = seen
        return {"ticks": self._reacquire_ticks, **self._numbers(state)}

    def _guard_seen_far(self, state: EyeState, obs: Observation | None) -> dict | None:
        # Seen away from where the saccade put it: a new saccade to it, once two frames have
        # shown it (the filter, which takes every reacquire frame, then knows how it moves;
        # from one frame a moving target would be chased to where it was).
        if obs is None or self._reacq_seen < 2:
            return None
        return {
            "ticks": self._reacquire_ticks,
            "d_psi_deg": round(math.degrees(obs.d_psi_rad), 4),
            "d_theta_deg": round(math.degrees(obs.d_theta_rad), 4),
        }

    def _guard_cued(self, state: EyeState, obs: Observation | None) -> dict | None:
        return None  # a coordinator's event (see cue), never the eye's own

    def _guard_not_found(self, state: EyeState, obs: Observation | None) -> dict | None:
        if self._reacquire_ticks >= self.behavior.reacquire_frames:
            return {"ticks": self._reacquire_ticks}
        return None

    # ------------------------------------------------------------------ search
    def _knows_where(self, sigma: tuple[float, float]) -> bool:
        """Whether the track's angle standard deviation is within ``sigma`` on both axes."""
        for i in range(2):
            kf = self._kf[i]
            if kf is None or kf.angle_var > sigma[i] * sigma[i]:
                return False
        return True

    def _coast_sigma(self) -> tuple[float, float]:
        w = self.behavior.pursuit.window_rad / 3.0
        return w, w

    def _search_sigma(self) -> tuple[float, float]:
        """How uncertain the expected area may be and still be searched: a quarter of the
        field of view (so +-2 sigma fits in one view), else the pursuit window."""
        fov = self.field_of_view_rad
        if fov is None:
            w = self.behavior.pursuit.window_rad
            return w, w
        return fov[0] / 4.0, fov[1] / 4.0

    def _next_scan_goal(self) -> tuple[float, float]:
        """The expected area while the track still says where the target is (its angle's
        standard deviation within :meth:`_search_sigma`), else the policy's next fixation."""
        kf0, kf1 = self._kf
        if kf0 is not None and kf1 is not None and self._knows_where(self._search_sigma()):
            lim = self._limits
            return (
                min(max(kf0.angle, lim[0][0]), lim[0][1]),
                min(max(kf1.angle, lim[1][0]), lim[1][1]),
            )
        self._kf = [None, None]  # the track no longer says anything: a new detection starts afresh
        return self.scan.fixation(self.name, self._fix_index)

    # ------------------------------------------------------------------ estimation
    def _estimate(self, state: EyeState, obs: Observation | None) -> None:
        if obs is None:
            for i in range(2):
                kf = self._kf[i]
                if kf is not None:
                    self._kf[i] = kf_step(self.kalman, kf, None)
            return
        tgt = kin.target_angles(obs.d_psi_rad, obs.d_theta_rad, state[0][0], state[1][0])
        zs = [float(tgt[0]), float(tgt[1])]
        kf0 = self._kf[0]
        if kf0 is not None:  # keep the pan estimate continuous across +-pi
            zs[0] = kf0.angle + kin.wrap_angle(zs[0] - kf0.angle)
        if self._jumped(zs):
            # the target jumped: the old track's rate and acceleration say nothing about where
            # it went, and differencing the jump would invent a speed that sends a saccade past
            self._kf = [kf_init(self.kalman, zs[0]), kf_init(self.kalman, zs[1])]
            return
        for i in range(2):
            kf = self._kf[i]
            self._kf[i] = (
                kf_init(self.kalman, zs[i]) if kf is None else kf_step(self.kalman, kf, zs[i])
            )

    def _jumped(self, zs: list[float]) -> bool:
        """Whether a measurement lies farther than the behaviour's jump threshold from where
        the track predicts the target (per axis, one period ahead)."""
        jump = self.behavior.estimator.jump_rad
        T = self.period_s
        for i in (0, 1):
            kf = self._kf[i]
            if kf is not None:
                predicted = kf.angle + T * kf.rate + 0.5 * T * T * kf.accel
                if abs(zs[i] - predicted) > jump:
                    return True
        return False

    def _x_est(self, i: int, cam: tuple[float, float]) -> tuple[float, float, float, float]:
        kf = self._kf[i]
        if kf is None:
            raise SimulationError(f"eye '{self.name}': no target estimate in {self._mode.label}")
        return (cam[0], cam[1], kf.angle - cam[0], kf.rate - cam[1])

    def _start_saccade(self, with_accel: bool) -> None:
        """Set the ballistic prediction from the track: ``v_bar`` is the estimated input of
        the target model, held for ``accel_horizon_s`` (then the target coasts, see
        :meth:`_act`). The acceleration comes from a pursuit's long track only
        (``with_accel``): a track of a frame or two, after a detection or a reacquire, knows a
        position and roughly a rate, and an acceleration differenced from it would send a long
        saccade far past the target."""
        for i in range(2):
            kf = self._kf[i]
            if kf is None:
                raise SimulationError(f"eye '{self.name}': a saccade needs a target estimate")
            self._pred[i] = (kf.angle, kf.rate)
            accel = kf.accel if with_accel else 0.0
            self._vbar[i] = accel + self._predictors[i].leak * kf.rate
        horizon = self.behavior.estimator.accel_horizon_s
        self._accel_ticks = max(1, math.ceil(horizon / self.period_s - 1e-9)) if with_accel else 0

    # ------------------------------------------------------------------ laws
    def _call(self, kind: int, i: int, p: tuple[float, ...]) -> tuple[float, LawInfo]:
        """Evaluate a law once per tick and argument (guards and actions share results)."""
        slot = 2 * kind + i
        hit = self._memo[slot]
        if hit is not None and hit[0] == p:
            return hit[1]
        law = self._pursuit_laws[i] if kind == _PURSUIT else self._saccade_laws[i]
        out = law(np.array(p))
        self._memo[slot] = (p, out)
        return out

    def _pursuit_feasible(self, state: EyeState) -> bool:
        # the per-tick path of smooth pursuit, written out (each call frame costs ~0.1 us)
        memo = self._memo
        for i in (0, 1):
            kf = self._kf[i]
            if kf is None:
                raise SimulationError(f"eye '{self.name}': no target estimate")
            cam = state[i]
            p = (cam[0], cam[1], kf.angle - cam[0], kf.rate - cam[1])
            hit = memo[i]
            if hit is None or hit[0] != p:
                hit = (p, self._pursuit_laws[i](np.array(p)))
                memo[i] = hit
            if not hit[1][1].feasible:
                return False
        return True

    def _saccade_law(self, i: int, cam: tuple[float, float]) -> tuple[float, LawInfo]:
        angle, rate = self._pred[i]
        return self._call(
            _SACCADE, i, (cam[0], cam[1], angle - cam[0], rate - cam[1], self._vbar[i])
        )

    def _numbers(self, state: EyeState) -> dict[str, object]:
        out: dict[str, object] = {}
        for i, ax in enumerate(AXES):
            x = self._x_est(i, state[i])
            out[f"{ax}_error_deg"] = round(math.degrees(x[2]), 4)
            out[f"{ax}_error_rate_deg_s"] = round(math.degrees(x[3]), 4)
        return out

    def _vbar_numbers(self) -> dict[str, object]:
        return {
            f"{ax}_v_bar_deg_s2": round(math.degrees(self._vbar[i]), 4) for i, ax in enumerate(AXES)
        }

    # ------------------------------------------------------------------ the mode's law
    def _act(self, state: EyeState) -> Command:
        mode = self._mode
        us = [0.0, 0.0]
        hz = [-1, -1]
        if mode is Mode.SMOOTH_PURSUIT:
            # the guard evaluated both axes at this estimate: read its results
            if not self._pursuit_feasible(state):
                for i in range(2):
                    u, info = self._call(_PURSUIT, i, self._x_est(i, state[i]))
                    us[i] = u if info.feasible else self._hold(i, state[i])
            else:
                memo = self._memo
                us[0] = memo[0][1][0]  # type: ignore[index]
                us[1] = memo[1][1][0]  # type: ignore[index]
        elif mode is Mode.SACCADE or mode is Mode.REACQUIRE:
            for i in range(2):
                cam = state[i]
                u, info = self._saccade_law(i, cam)
                if info.status is LawStatus.LANDED:
                    angle, rate = self._pred[i]
                    u, pinfo = self._call(
                        _PURSUIT, i, (cam[0], cam[1], angle - cam[0], rate - cam[1])
                    )
                    if not pinfo.feasible:
                        u = self._hold(i, cam)
                    hz[i] = 0
                elif info.feasible:
                    hz[i] = info.horizon if info.horizon is not None else -1
                else:
                    u = self._hold(i, cam)
                us[i] = u
                self._pred[i] = self._predictors[i].step(*self._pred[i], self._vbar[i])
            if mode is Mode.SACCADE and self._accel_ticks > 0:
                # the acceleration estimate is held for accel_horizon_s; after it the target is
                # predicted to coast at the rate reached (the saccade law plans again from
                # there): a constant acceleration extrapolated over a long saccade turns a
                # braking target into one that reverses and runs away
                self._accel_ticks -= 1
                if self._accel_ticks == 0:
                    for i in range(2):
                        self._vbar[i] = self._predictors[i].leak * self._pred[i][1]
            if mode is Mode.SACCADE:
                if self._saccade_ticks == 0:
                    self._saccade_planned = max(hz)
                self._saccade_ticks += 1
            else:
                self._reacquire_ticks += 1
        else:  # SCAN: min-time moves between fixations with v_bar = 0, then dwell
            goal = self._scan_goal
            landed_all = True
            for i in range(2):
                cam = state[i]
                x = (cam[0], cam[1], goal[i] - cam[0], -cam[1])
                u, info = self._call(_SACCADE, i, (*x, 0.0))
                if info.status is LawStatus.LANDED:
                    u, pinfo = self._call(_PURSUIT, i, x)
                    if not pinfo.feasible:
                        u = self._hold(i, cam)
                else:
                    landed_all = False
                    if not info.feasible:
                        u = self._hold(i, cam)
                us[i] = u
            if landed_all:
                self._landed_goal = True
            if self._landed_goal:
                self._dwell_ticks += 1
                gate = self.scan_gate
                if self._dwell_ticks * self.period_s >= self.scan.dwell_s and (
                    gate is None or gate(self)
                ):
                    if self._kf[0] is None:
                        self._fix_index += 1
                    self._scan_goal = self._next_scan_goal()
                    self._landed_goal = False
                    self._dwell_ticks = 0
        return Command(mode, us[0], us[1], hz[0], hz[1])

    def _hold(self, i: int, cam: tuple[float, float]) -> float:
        """Safe default input: keep the current rate (servo) / no acceleration (integrator)."""
        return cam[1] if self._servo[i] else 0.0
