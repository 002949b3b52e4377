"""One eye: guards, resets and the mode laws around the statechart (DESIGN section 6).

Per tick, in order: measurement (or none) -> IK -> estimator -> guards -> transitions -> the new
mode's law. The caller steps the plant with the returned inputs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from oculomotor.automaton.chart import Event, EyeChart, Mode, Transition
from oculomotor.automaton.config import Behavior
from oculomotor.control.law import Law, LawInfo, LawStatus
from oculomotor.errors import SimulationError
from oculomotor.models import kinematics as kin
from oculomotor.models.estimator import KalmanConfig, KalmanState, kf_init, kf_step
from oculomotor.models.plant import AxisKind, AxisPlant, TrackingModel, zoh

MAX_MICROSTEPS = 4
AXES = ("pan", "tilt")


@dataclass(frozen=True)
class AxisLaws:
    """The laws of one axis. ``pursuit(x)``, ``saccade([x, v_bar])``."""

    model: TrackingModel
    pursuit: Law
    saccade: Law

    @property
    def axis(self) -> AxisPlant:
        return self.model.axis


@dataclass(frozen=True)
class Measurement:
    """Image errors of the target seen by this eye (radians); ``None`` when not detected."""

    d_psi: float
    d_theta: float


@dataclass
class AxisOutput:
    u: float
    info: LawInfo


@dataclass
class TickOutput:
    mode: Mode
    u: tuple[float, float]
    horizon: tuple[int, int]  # saccade horizon per axis (-1: not a saccade / fallback)


class _TargetPredictor:
    """Exact discrete target model ``[angle, rate]`` with input ``v`` (leak 1/tau_t)."""

    def __init__(self, model: TrackingModel):
        leak = (
            0.0 if math.isinf(model.target_time_constant_s) else 1.0 / model.target_time_constant_s
        )
        self.A, B = zoh(
            np.array([[0.0, 1.0], [0.0, -leak]]), np.array([[0.0], [1.0]]), model.period_s
        )
        self.E = B[:, 0]
        self.leak = leak

    def step(self, angle: float, rate: float, v: float) -> tuple[float, float]:
        a = self.A[0, 0] * angle + self.A[0, 1] * rate + self.E[0] * v
        r = self.A[1, 0] * angle + self.A[1, 1] * rate + self.E[1] * v
        return float(a), float(r)


class EyeController:
    """Runs one eye's statechart and laws. Stateless laws may be shared between eyes."""

    def __init__(
        self,
        name: str,
        behavior: Behavior,
        laws: tuple[AxisLaws, AxisLaws],
        kalman: KalmanConfig,
        record: Callable[[Transition], None],
        start: Mode = Mode.SCAN,
    ):
        self.name = name
        self.behavior = behavior
        self.laws = laws
        self.kalman = kalman
        self.period_s = laws[0].model.period_s
        self._record = record
        self._predictors = tuple(_TargetPredictor(law.model) for law in laws)
        self._tick = 0
        self._time = 0.0
        self._cause_numbers: dict[str, object] = {}
        self._cause = ""
        self.chart = EyeChart(self._on_change, start=start)
        self.mode = self.chart.mode
        self._kf: list[KalmanState | None] = [None, None]
        # saccade / prediction state per axis: predicted target (angle, rate), v_bar
        self._pred: list[tuple[float, float]] = [(0.0, 0.0), (0.0, 0.0)]
        self._vbar = [0.0, 0.0]
        self._saccade_ticks = 0
        self._reacquire_ticks = 0
        self._fixations: list[tuple[float, float]] = list(behavior.scan.fixations)
        self._fix_index = 0
        self._dwell_ticks = 0
        self._scan_goal: tuple[float, float] = self._fixations[0]
        self._landed_goal = False
        self.saccade_count = 0
        self._reacquired: tuple[float, float] | None = None
        self._memo: dict[tuple[str, int, bytes], tuple[float, LawInfo]] = {}

    def _law(self, kind: str, i: int, p: np.ndarray) -> tuple[float, LawInfo]:
        """Evaluate a law once per tick and argument (guards and actions share results)."""
        key = (kind, i, p.tobytes())
        hit = self._memo.get(key)
        if hit is None:
            law = self.laws[i].pursuit if kind == "pursuit" else self.laws[i].saccade
            hit = law(p)
            self._memo[key] = hit
        return hit

    # ------------------------------------------------------------------ transitions
    def _on_change(self, event: str, source: str, target: str) -> None:
        self._record(
            Transition(
                tick=self._tick,
                time_s=self._time,
                eye=self.name,
                source=source,
                target=target,
                cause=self._cause,
                numbers=dict(self._cause_numbers),
            )
        )

    def _send(self, event: Event, **numbers: object) -> None:
        self._cause_numbers = numbers
        self._cause = event.value
        self.chart.send(event.value)
        self.mode = self.chart.mode
        self._enter(self.mode)

    def _enter(self, mode: Mode) -> None:
        if mode is Mode.SACCADE:
            self.saccade_count += 1
            self._saccade_ticks = 0
        elif mode is Mode.REACQUIRE:
            self._reacquire_ticks = 0
        elif mode is Mode.SMOOTH_PURSUIT and self._reacquired is not None:
            # Found after a ballistic saccade: restart the filter at the measured angle with
            # the predicted rate and input (the ballistic prediction is the best prior).
            for i in range(2):
                angle = self._reacquired[i]
                rate = self._pred[i][1]
                accel = self._vbar[i] - self._predictors[i].leak * rate
                self._kf[i] = kf_init(self.kalman, angle, rate, accel)
            self._reacquired = None
        elif mode is Mode.SCAN:
            self._kf = [None, None]  # the track is lost; a new detection starts afresh
            # start with the target's expected area, then the policy's fixations
            lim = [law.axis for law in self.laws]
            goal = tuple(
                min(max(self._pred[i][0], lim[i].angle_min_rad), lim[i].angle_max_rad)
                for i in range(2)
            )
            self._scan_goal = (goal[0], goal[1])
            self._landed_goal = False
            self._dwell_ticks = 0

    # ------------------------------------------------------------------ estimation
    def init_on_target(self, angles: tuple[float, float], rates: tuple[float, float]) -> None:
        # The first tick predicts before it updates: start one period earlier.
        Ts = self.period_s
        for i in range(2):
            self._kf[i] = kf_init(self.kalman, angles[i] - Ts * rates[i], rates[i], 0.0)
            self._pred[i] = (angles[i], rates[i])

    def _estimate(self, pose: tuple[float, float], meas: Measurement | None) -> None:
        if meas is None:
            for i in range(2):
                kf = self._kf[i]
                if kf is not None:
                    self._kf[i] = kf_step(self.kalman, kf, None)
            return
        tgt = kin.target_angles(meas.d_psi, meas.d_theta, pose[0], pose[1])
        for i in range(2):
            kf = self._kf[i]
            z = float(tgt[i])
            if kf is None:
                self._kf[i] = kf_init(self.kalman, z)
            else:
                if i == 0:  # keep the pan estimate continuous across +-pi
                    z = kf.angle + kin.wrap_angle(z - kf.angle)
                self._kf[i] = kf_step(self.kalman, kf, z)

    def _x_est(self, i: int, cam: tuple[float, float]) -> np.ndarray:
        kf = self._kf[i]
        assert kf is not None
        e = kf.angle - cam[0]
        return np.array([cam[0], cam[1], e, kf.rate - cam[1]])

    def _x_pred(self, i: int, cam: tuple[float, float]) -> np.ndarray:
        angle, rate = self._pred[i]
        return np.array([cam[0], cam[1], angle - cam[0], rate - cam[1]])

    def _model_input(self, i: int) -> float:
        """Target input ``v`` of the model from the estimate: accel + leak * rate."""
        kf = self._kf[i]
        assert kf is not None
        return kf.accel + self._predictors[i].leak * kf.rate

    # ------------------------------------------------------------------ one tick
    def tick(
        self,
        k: int,
        time_s: float,
        cams: tuple[tuple[float, float], tuple[float, float]],
        meas: Measurement | None,
    ) -> TickOutput:
        """cams: ((pan, pan_rate), (tilt, tilt_rate)) in rad, rad/s."""
        self._tick, self._time = k, time_s
        self._memo.clear()
        pose = (cams[0][0], cams[1][0])
        ballistic = self.mode is Mode.SACCADE
        if self.mode is Mode.SCAN and not self._landed_goal:
            meas = None  # scanning saccades are ballistic too
        self._estimate(pose, None if ballistic else meas)
        for _ in range(MAX_MICROSTEPS):
            if not self._guards(cams, meas):
                break
        else:
            raise SimulationError(
                f"eye '{self.name}': more than {MAX_MICROSTEPS} transitions at tick {k} (Zeno loop)"
            )
        return self._act(cams)

    def _pursuit(self, cams: tuple[tuple[float, float], ...]) -> list[AxisOutput]:
        out = []
        for i in range(2):
            u, info = self._law("pursuit", i, self._x_est(i, cams[i]))
            out.append(AxisOutput(u, info))
        return out

    def _guards(self, cams: tuple[tuple[float, float], ...], meas: Measurement | None) -> bool:
        """Evaluate the current mode's guards; send at most one event. True if one fired."""
        mode = self.mode
        if mode is Mode.SCAN:
            if meas is None or self._kf[0] is None:
                return False
            outs = self._pursuit(cams)
            numbers = self._numbers(cams)
            if all(o.info.feasible for o in outs):
                self._send(Event.DETECTED_TRACK, **numbers)
            else:
                self._start_saccade()
                self._send(Event.DETECTED_FAR, **numbers, **self._vbar_numbers())
            return True
        if mode is Mode.SMOOTH_PURSUIT:
            outs = self._pursuit(cams) if meas is not None else []
            if meas is None or not all(o.info.feasible for o in outs):
                numbers = self._numbers(cams)
                self._start_saccade()
                self._send(
                    Event.PURSUIT_FAILED,
                    visible=meas is not None,
                    **numbers,
                    **self._vbar_numbers(),
                )
                return True
            return False
        if mode is Mode.SACCADE:
            if all(self._landed(i, cams) for i in range(2)):
                self._send(Event.LANDED, ticks=self._saccade_ticks)
                return True
            if self._saccade_ticks * self.period_s >= self.behavior.saccade_timeout_s:
                self._send(Event.SACCADE_TIMEOUT, ticks=self._saccade_ticks)
                return True
            return False
        # REACQUIRE
        r = self.behavior.reacquire_radius_rad
        if meas is not None and abs(meas.d_psi) <= r and abs(meas.d_theta) <= r:
            pose = (cams[0][0], cams[1][0])
            self._reacquired = kin.target_angles(meas.d_psi, meas.d_theta, pose[0], pose[1])
            self._send(Event.FOUND, ticks=self._reacquire_ticks, **self._numbers(cams))
            return True
        if self._reacquire_ticks >= self.behavior.reacquire_frames:
            self._send(Event.NOT_FOUND, ticks=self._reacquire_ticks)
            return True
        return False

    def _landed(self, i: int, cams: tuple[tuple[float, float], ...]) -> bool:
        _, info = self._law("saccade", i, np.r_[self._x_pred(i, cams[i]), self._vbar[i]])
        return info.status is LawStatus.LANDED

    def _start_saccade(self) -> None:
        for i in range(2):
            kf = self._kf[i]
            assert kf is not None
            self._pred[i] = (kf.angle, kf.rate)
            self._vbar[i] = self._model_input(i)

    def _numbers(self, cams: tuple[tuple[float, float], ...]) -> dict[str, object]:
        out: dict[str, object] = {}
        for i, ax in enumerate(AXES):
            x = self._x_est(i, cams[i])
            out[f"{ax}_error_deg"] = round(math.degrees(x[2]), 4)
            out[f"{ax}_error_rate_deg_s"] = round(math.degrees(x[3]), 4)
        return out

    def _vbar_numbers(self) -> dict[str, object]:
        return {
            f"{ax}_v_bar_deg_s2": round(math.degrees(self._vbar[i]), 4) for i, ax in enumerate(AXES)
        }

    def _act(self, cams: tuple[tuple[float, float], ...]) -> TickOutput:
        mode = self.mode
        us = [0.0, 0.0]
        hz = [-1, -1]
        if mode is Mode.SMOOTH_PURSUIT:
            outs = self._pursuit(cams)
            us = [o.u if o.info.feasible else self._hold(i, cams) for i, o in enumerate(outs)]
        elif mode in (Mode.SACCADE, Mode.REACQUIRE):
            for i in range(2):
                x = self._x_pred(i, cams[i])
                u, info = self._law("saccade", i, np.r_[x, self._vbar[i]])
                if info.status is LawStatus.LANDED:
                    u, pinfo = self._law("pursuit", i, x)
                    if not pinfo.feasible:
                        u = self._hold(i, cams)
                    hz[i] = 0
                elif info.feasible:
                    hz[i] = info.horizon if info.horizon is not None else -1
                else:
                    u = self._hold(i, cams)
                us[i] = u
                self._pred[i] = self._predictors[i].step(*self._pred[i], self._vbar[i])
            if mode is Mode.SACCADE:
                self._saccade_ticks += 1
            else:
                self._reacquire_ticks += 1
        else:  # SCAN: min-time moves between fixations with v_bar = 0, then dwell
            goal = self._scan_goal
            landed_all = True
            for i in range(2):
                x = np.array([cams[i][0], cams[i][1], goal[i] - cams[i][0], -cams[i][1]])
                u, info = self._law("saccade", i, np.r_[x, 0.0])
                if info.status is LawStatus.LANDED:
                    u = self._hold_still(i, cams, goal[i])
                else:
                    landed_all = False
                    if not info.feasible:
                        u = self._hold(i, cams)
                us[i] = u
            if landed_all:
                self._landed_goal = True
            if self._landed_goal:
                self._dwell_ticks += 1
                if self._dwell_ticks * self.period_s >= self.behavior.scan.dwell_s:
                    self._fix_index = (self._fix_index + 1) % len(self._fixations)
                    self._scan_goal = self._fixations[self._fix_index]
                    self._landed_goal = False
                    self._dwell_ticks = 0
        return TickOutput(mode=mode, u=(us[0], us[1]), horizon=(hz[0], hz[1]))

    def _hold(self, i: int, cams: tuple[tuple[float, float], ...]) -> float:
        """Safe default input: keep the current rate (servo) / no acceleration (integrator)."""
        return cams[i][1] if self.laws[i].axis.kind is AxisKind.VELOCITY_SERVO else 0.0

    def _hold_still(self, i: int, cams: tuple[tuple[float, float], ...], goal: float) -> float:
        x = np.array([cams[i][0], cams[i][1], goal - cams[i][0], -cams[i][1]])
        u, info = self._law("pursuit", i, x)
        return u if info.feasible else self._hold(i, cams)
