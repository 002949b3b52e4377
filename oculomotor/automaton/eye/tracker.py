"""The eye's tracker: the target track from the camera's observations (a constant-acceleration
Kalman filter per axis, :mod:`oculomotor.models.estimator`), and the exact target model the
ballistic prediction steps.

A :class:`Tracker` is the eye's fixed part; the track itself is the eye's
:class:`~oculomotor.automaton.eye.memory.TrackMemory`, passed in and updated in place.
"""

from __future__ import annotations

import math

import numpy as np

from oculomotor.automaton.config import Behavior
from oculomotor.automaton.eye.memory import TrackMemory
from oculomotor.automaton.eye.records import EyeState, Observation, TargetEstimate
from oculomotor.models import kinematics as kin
from oculomotor.models.estimator import KalmanConfig, kf_init, kf_step
from oculomotor.models.plant import TrackingModel, zoh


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

    ``predictors``: the target model per axis (pan, tilt), for the ballistic prediction.
    """

    def __init__(self, behavior: Behavior, models: tuple[TrackingModel, TrackingModel]):
        self.period_s = models[0].period_s
        self.kalman = kalman_config(behavior, self.period_s)
        self.jump_rad = behavior.estimator.jump_rad
        self.predictors = (TargetPredictor(models[0]), TargetPredictor(models[1]))

    def start(
        self, track: TrackMemory, angles: tuple[float, float], rates: tuple[float, float]
    ) -> None:
        """A new track of a target at ``angles`` moving at ``rates``."""
        for i in range(2):
            track.kf[i] = kf_init(self.kalman, angles[i], rates[i], 0.0)

    def restart(
        self, track: TrackMemory, angles: tuple[float, float], rates: tuple[float, float],
        accels: tuple[float, float],
    ) -> None:  # fmt: skip
        """A new track with a known acceleration per axis (from the ballistic prediction)."""
        for i in range(2):
            track.kf[i] = kf_init(self.kalman, angles[i], rates[i], accels[i])

    def update(self, track: TrackMemory, state: EyeState, obs: Observation | None) -> None:
        """One frame: predict, and correct with ``obs`` (image errors at the unit's ``state``)
        when there is one. A measurement farther than the jump threshold from where the
        track predicts restarts the track there."""
        kf = track.kf
        if obs is None:
            for i in range(2):
                k = kf[i]
                if k is not None:
                    kf[i] = kf_step(self.kalman, k, None)
            return
        tgt = kin.target_angles(obs.d_psi_rad, obs.d_theta_rad, state[0][0], state[1][0])
        zs = [float(tgt[0]), float(tgt[1])]
        kf0 = kf[0]
        if kf0 is not None:  # keep the pan estimate continuous across +-pi
            zs[0] = kf0.angle + kin.wrap_angle(zs[0] - kf0.angle)
        if self.jumped(track, zs):
            # the target jumped: the old track's rate and acceleration say nothing about where
            # it went, and differencing the jump would invent a speed that sends a saccade past
            track.kf = [kf_init(self.kalman, zs[0]), kf_init(self.kalman, zs[1])]
            return
        for i in range(2):
            k = kf[i]
            kf[i] = kf_init(self.kalman, zs[i]) if k is None else kf_step(self.kalman, k, zs[i])

    def jumped(self, track: TrackMemory, zs: list[float]) -> bool:
        """Whether a measurement lies farther than the behaviour's jump threshold from where
        the track predicts the target (per axis, one period ahead)."""
        jump = self.jump_rad
        T = self.period_s
        for i in (0, 1):
            kf = track.kf[i]
            if kf is not None:
                predicted = kf.angle + T * kf.rate + 0.5 * T * T * kf.accel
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
