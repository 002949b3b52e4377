"""A simulated unit unlike its model: the scenario's ``[actuator]`` over the plant file's unit.

The laws are built from the plant file; a real unit is never quite that. :class:`TrueUnit` is
the unit as simulated when the scenario says how it differs
(:class:`~oculomotor.scenario.model.ActuatorSpec`):

* its acceleration and rate bounds are the plant's times ``accel_scale`` and ``rate_scale``
  (its own limits, which the laws do not know, clip what they ask);
* its velocity servo's time constant is the plant's times ``lag_scale``;
* it moves in whole steps of ``resolution_rad``: the camera points, and the unit reports, the
  angle rounded to the nearest step (kept inside the range); the rate it reports is its own;
* a command takes effect ``command_delay_frames`` frames after it is given; until the first
  one does, the unit holds what it was doing (a servo its rate, a double integrator no
  acceleration).

A spec at its defaults is the plant exactly: :func:`simulated_unit` then builds the plain
:class:`~oculomotor.sim.parts.SimulatedUnit`, so such runs are today's, bit for bit.
"""

from __future__ import annotations

import dataclasses
from collections import deque

from oculomotor.automaton.eye import AxisState, Command, EyeState
from oculomotor.models.head import EyePlant
from oculomotor.models.plant import AxisPlant, AxisSim
from oculomotor.scenario.model import ActuatorSpec
from oculomotor.sim.parts import Actuator, SimulatedUnit
from oculomotor.values import AxisKind


def true_axis(axis: AxisPlant, spec: ActuatorSpec) -> AxisPlant:
    """The axis as it really is: its bounds and lag scaled."""
    lag = axis.time_constant_s * spec.lag_scale if axis.kind is AxisKind.VELOCITY_SERVO else 0.0
    return dataclasses.replace(
        axis,
        max_rate_rad_s=axis.max_rate_rad_s * spec.rate_scale,
        max_accel_rad_s2=axis.max_accel_rad_s2 * spec.accel_scale,
        time_constant_s=lag if axis.kind is AxisKind.VELOCITY_SERVO else axis.time_constant_s,
    )


def true_plant(plant: EyePlant, spec: ActuatorSpec) -> EyePlant:
    """The plant as the simulated unit really is (the camera unchanged)."""
    return dataclasses.replace(
        plant, pan=true_axis(plant.pan, spec), tilt=true_axis(plant.tilt, spec)
    )


def _quantise(angle: float, step: float, lo: float, hi: float) -> float:
    """``angle`` at the nearest whole step, moved back a step if that leaves ``[lo, hi]``."""
    q = round(angle / step) * step
    if q > hi:
        q -= step
    elif q < lo:
        q += step
    return q


def _hold(axis: AxisPlant, rate: float) -> float:
    """The input that keeps an axis doing what it does: a servo its rate, else no acceleration."""
    return rate if axis.kind is AxisKind.VELOCITY_SERVO else 0.0


class TrueUnit:
    """A pan-tilt unit unlike its model (see the module); an
    :class:`~oculomotor.sim.parts.Actuator`. ``plant`` is the modelled one; ``true`` holds the
    plant it really is."""

    def __init__(self, plant: EyePlant, spec: ActuatorSpec, period_s: float, start: EyeState):
        self.spec = spec
        self.true = true_plant(plant, spec)
        self._pan = AxisSim(self.true.pan, period_s)
        self._tilt = AxisSim(self.true.tilt, period_s)
        self._state = start
        (_, pr), (_, tr) = start
        hold = (_hold(self.true.pan, pr), _hold(self.true.tilt, tr))
        self._queue: deque[tuple[float, float]] = deque([hold] * spec.command_delay_frames)
        self._step = spec.resolution_rad

    def state(self) -> EyeState:
        """The state the unit reports: its angles at whole steps, its own rates."""
        if self._step <= 0:
            return self._state
        (pa, pr), (ta, tr) = self._state
        p, t = self.true.pan, self.true.tilt
        return EyeState(
            AxisState(_quantise(pa, self._step, p.angle_min_rad, p.angle_max_rad), pr),
            AxisState(_quantise(ta, self._step, t.angle_min_rad, t.angle_max_rad), tr),
        )

    def apply(self, command: Command) -> tuple[float, float]:
        """The command given ``command_delay_frames`` frames ago, for one period."""
        self._queue.append((command.u_pan, command.u_tilt))
        u_pan, u_tilt = self._queue.popleft()
        (pa, pr), (ta, tr) = self._state
        pa, pr, pu = self._pan.step(pa, pr, u_pan)
        ta, tr, tu = self._tilt.step(ta, tr, u_tilt)
        self._state = EyeState(AxisState(pa, pr), AxisState(ta, tr))
        return pu, tu


def simulated_unit(
    plant: EyePlant, spec: ActuatorSpec, period_s: float, start: EyeState
) -> Actuator:
    """The simulated unit of a scenario: the plain one when ``spec`` is the plant exactly."""
    if spec.exact:
        return SimulatedUnit(plant, period_s, start)
    return TrueUnit(plant, spec, period_s, start)
