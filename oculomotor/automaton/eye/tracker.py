"""The eye's tracker: the target track from the camera's observations (a constant-acceleration
Kalman filter per axis, :mod:`oculomotor.models.estimator`), and the exact target model the
ballistic prediction steps.

A :class:`Tracker` is the eye's fixed part; the track itself is the eye's
:class:`~oculomotor.automaton.eye.memory.TrackMemory`, passed in and updated in place.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from oculomotor.automaton.config import Behavior
from oculomotor.automaton.eye.memory import TrackMemory
from oculomotor.automaton.eye.records import EyeState, Observation, SensorModel, TargetEstimate
from oculomotor.models import kinematics as kin
from oculomotor.models.estimator import (
    KalmanConfig,
    KalmanState,
    _state,
    kf_init,
    kf_predict,
    kf_step,
    kf_update,
)
from oculomotor.models.plant import TrackingModel, zoh

# A measurement more innovation standard deviations than this from the prediction is refused
# (with false detections declared): 4 sigma refuses 1 in 16,000 true ones per axis.
GATE_SIGMA = 4.0
# Pursuit ends on a noisy camera only when no target state within this many of the track's
# standard deviations (in the error and its rate, per axis) is one it can hold: a target it
# can hold is then given up only when the estimate strays more than 2 sigma from it, not on
# every frame the estimate strays past the edge of pursuit's set (at 0.05 deg of noise the
# error rate's sigma is ~1.5 deg/s, against a band of about +-8 deg/s).
DOUBT_SIGMA = 2.0


def _shrunk_accel(k: KalmanState) -> KalmanState:
    """``k`` with its acceleration shrunk by its own uncertainty (positive-part James-Stein:
    ``a (1 - var / a^2)``, zero when the estimate is within one sigma of zero), covariance
    kept: the mean-square best single guess to extrapolate across a latency when the
    estimate is noisy. Differencing a camera's noise gives an acceleration uncertain by
    ~30 deg/s^2 at 0.05 deg, which two frames of prediction turn into ~2 deg/s of rate."""
    f = k._flat
    a, var = f[2], f[11]
    if a * a <= var:
        a = 0.0
    else:
        a -= var / a
    if a == f[2]:
        return k
    return _state((f[0], f[1], a, *f[3:]))


class TargetPredictor:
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
    """The behaviour's estimator tuning at the camera period."""
    e = behavior.estimator
    return KalmanConfig(
        period_s=period_s,
        jerk_psd=e.jerk_psd,
        meas_var_rad2=e.meas_var_rad2,
        init_rate_var=e.init_rate_var,
        init_accel_var=e.init_accel_var,
    )


class Tracker:
    """Keeps an eye's target track from its observations (both axes, unit frame).

    The measurement model follows the camera (:class:`SensorModel`): the filter's measurement
    variance is at least the camera's noise; with a latency of ``L`` frames an observation is
    taken from the unit's pose at its capture, the filter runs at the capture time and the
    track now is its prediction ``L`` frames on; with false detections declared, a measurement
    outside the innovation gate is refused (a second one near it is a jump: the track restarts
    there). ``predictors``: the target model per axis (pan, tilt), for the ballistic prediction.
    """

    def __init__(
        self,
        behavior: Behavior,
        models: tuple[TrackingModel, TrackingModel],
        sensor: SensorModel | None = None,
    ):
        sensor = SensorModel() if sensor is None else sensor
        self.period_s = T = models[0].period_s
        self.sensor = sensor
        cfg = kalman_config(behavior, T)
        if sensor.noise_rad**2 > cfg.meas_var_rad2:
            cfg = replace(cfg, meas_var_rad2=sensor.noise_rad**2)
        self.kalman = cfg
        self.jump_rad = behavior.estimator.jump_rad
        self.latency = sensor.latency_frames
        # frames from now to when the eye's next command acts (the unit's measured command
        # delay, :class:`~oculomotor.automaton.eye.unit.UnitPredictor`): the track now is
        # predicted that much further
        self.lead = 0
        self.gated = sensor.outlier_probability > 0.0
        # with a noisy camera, pursuit holds while a target state this many of the track's
        # standard deviations from its estimate is one it can hold (noise alone must not
        # end it); an ideal camera's estimate is the state
        self.doubt_sigma = DOUBT_SIGMA if sensor.noise_rad > 0.0 else 0.0
        self.gate_sigma = GATE_SIGMA
        # one frame's surprise of a target accelerating at twice the unit's bound
        self.maneuver_rad = tuple(m.axis.max_accel_rad_s2 * T * T for m in models)
        self.predictors = (TargetPredictor(models[0]), TargetPredictor(models[1]))

    # ------------------------------------------------------------------ starting a track
    def start(
        self, track: TrackMemory, angles: tuple[float, float], rates: tuple[float, float]
    ) -> None:
        """A new track of a target at ``angles`` moving at ``rates`` (now)."""
        self.restart(track, angles, rates, (0.0, 0.0), captured=False)

    def restart(
        self, track: TrackMemory, angles: tuple[float, float], rates: tuple[float, float],
        accels: tuple[float, float], captured: bool = False,
    ) -> None:  # fmt: skip
        """A new track with a known acceleration per axis; ``captured``: ``angles`` are where
        the last image saw the target (the camera's latency ago), else where it is now."""
        L, T = self.latency, self.period_s
        for i in range(2):
            a = angles[i] if captured or L == 0 else angles[i] - L * T * rates[i]
            track.lagged[i] = kf_init(self.kalman, a, rates[i], accels[i])
        self._now(track)
        track.candidate, track.refused = None, 0

    def clear(self, track: TrackMemory) -> None:
        """No track any more: a detection starts afresh."""
        track.kf = [None, None]
        track.lagged = [None, None]
        track.candidate, track.refused = None, 0

    # ------------------------------------------------------------------ a frame
    def update(self, track: TrackMemory, capture: EyeState, obs: Observation | None) -> None:
        """One frame: predict, and correct with ``obs`` (image errors taken at the unit's
        ``capture`` state) when there is one the gate lets through."""
        if self.latency + self.lead == 0:
            track.lagged = track.kf
        lagged = track.lagged
        if obs is None:
            for i in range(2):
                k = lagged[i]
                if k is not None:
                    lagged[i] = kf_step(self.kalman, k, None)
            self._now(track)
            return
        tgt = kin.target_angles(obs.d_psi_rad, obs.d_theta_rad, capture[0][0], capture[1][0])
        zs = [float(tgt[0]), float(tgt[1])]
        kf0 = lagged[0]
        if kf0 is not None:  # keep the pan estimate continuous across +-pi
            zs[0] = kf0.angle + kin.wrap_angle(zs[0] - kf0.angle)
        if self.gated:
            self._gated_update(track, zs)
        elif self.jumped(lagged, zs):
            # the target jumped: the old track's rate and acceleration say nothing about where
            # it went, and differencing the jump would invent a speed that sends a saccade past
            track.lagged = self.fresh(zs)
        else:
            for i in range(2):
                k = lagged[i]
                lagged[i] = (
                    kf_init(self.kalman, zs[i]) if k is None else kf_step(self.kalman, k, zs[i])
                )
        self._now(track)

    def _gated_update(self, track: TrackMemory, zs: list[float]) -> None:
        """The update of a camera with false detections: a measurement outside the gate is
        refused and kept as the candidate; a second one near the candidate (as far as the
        track's rate takes it in a frame, within the gate) is a jump, and so is a third refusal
        in a row (the track itself has gone wrong)."""
        lagged = track.lagged
        if lagged[0] is None or lagged[1] is None:
            track.lagged = self.fresh(zs)
            track.candidate, track.refused = None, 0
            return
        predicted = [kf_predict(self.kalman, k) for k in lagged]  # type: ignore[arg-type]
        widths = [self.gate(predicted[i], i) for i in range(2)]
        if all(abs(zs[i] - predicted[i].angle) <= widths[i] for i in range(2)):
            for i in range(2):
                lagged[i] = kf_update(self.kalman, predicted[i], zs[i])
            track.candidate, track.refused = None, 0
            return
        c = track.candidate
        T = self.period_s
        near = c is not None and all(
            abs(zs[i] - c[i] - T * predicted[i].rate) <= widths[i] for i in range(2)
        )
        if near or track.refused >= 2:
            track.lagged = self.fresh(zs)
            track.candidate, track.refused = None, 0
            return
        track.lagged = predicted  # type: ignore[assignment]
        track.candidate = (zs[0], zs[1])
        track.refused += 1

    def fresh(self, zs: list[float]) -> list[KalmanState | None]:
        """A new track at the measurement ``zs``, at rest."""
        return [kf_init(self.kalman, zs[0]), kf_init(self.kalman, zs[1])]

    def gate(self, predicted: KalmanState, i: int) -> float:
        """How far a measurement of axis ``i`` may lie from the prediction and still be the
        target: ``gate_sigma`` innovation standard deviations, widened by a frame's surprise
        of a target at twice the unit's acceleration, at most the jump threshold."""
        s = math.sqrt(predicted.angle_var + self.kalman.meas_var_rad2)
        return min(self.jump_rad, max(self.gate_sigma * s, self.maneuver_rad[i]))

    def _now(self, track: TrackMemory) -> None:
        """The track now: the filter at the last capture, predicted over the latency (and
        on to when the next command acts)."""
        ahead = self.latency + self.lead
        if ahead == 0:
            track.kf = track.lagged
            return
        now: list[KalmanState | None] = []
        shrink = self.doubt_sigma > 0.0
        for k in track.lagged:
            if k is not None:
                if shrink:
                    k = _shrunk_accel(k)
                for _ in range(ahead):
                    k = kf_predict(self.kalman, k)
            now.append(k)
        track.kf = now

    def jumped(self, kf: list[KalmanState | None], zs: list[float]) -> bool:
        """Whether a measurement lies farther than the behaviour's jump threshold from where
        the track predicts the target (per axis, one period ahead)."""
        jump = self.jump_rad
        T = self.period_s
        for i in (0, 1):
            k = kf[i]
            if k is not None:
                predicted = k.angle + T * k.rate + 0.5 * T * T * k.accel
                if abs(zs[i] - predicted) > jump:
                    return True
        return False

    @staticmethod
    def knows_where(track: TrackMemory, sigma: tuple[float, float]) -> bool:
        """Whether the track's angle standard deviation is within ``sigma`` on both axes."""
        for i in range(2):
            kf = track.kf[i]
            if kf is None or kf.angle_var > sigma[i] * sigma[i]:
                return False
        return True

    @staticmethod
    def estimate(track: TrackMemory) -> tuple[TargetEstimate, TargetEstimate] | None:
        """The estimated target per axis (pan, tilt), or None without a track."""
        a, b = track.kf
        if a is None or b is None:
            return None
        return (
            TargetEstimate(a.angle, a.rate, a.accel),
            TargetEstimate(b.angle, b.rate, b.accel),
        )
