"""One-dimensional angle profiles with exact analytic angle, rate and acceleration.

Every profile is a frozen dataclass with a ``kind`` class attribute and a vectorised
``sample(t)`` returning ``(angle [rad], rate [rad/s], accel [rad/s^2])``, each with the shape
of ``t``.  At a switch time the acceleration takes the value of the phase that *starts* there
(right-continuous); angle and rate are continuous everywhere.  For ``t < 0`` the initial
phase (or constant initial speed) is extrapolated.

A :class:`Target` pairs an azimuth and an elevation profile with a range to give
head-centred points (world frame of :mod:`oculomotor.models.kinematics`).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from oculomotor import values
from oculomotor.errors import ConfigError
from oculomotor.values import Value

from .geometry import spherical_point, spherical_point_array

FloatArray = NDArray[np.float64]
Sample = tuple[FloatArray, FloatArray, FloatArray]

__all__ = [
    "Accelerate",
    "Piecewise",
    "Profile",
    "Sinusoid",
    "Step",
    "StepRamp",
    "Still",
    "Target",
]


@runtime_checkable
class Profile(Protocol):
    """A 1-D angle profile.

    ``sample(t)`` with ``t : (n,)`` seconds returns ``(angle, rate, accel)``, each ``(n,)``.
    """

    kind: ClassVar[str]

    def sample(self, t: ArrayLike) -> Sample: ...

    def angle_at(self, t: float) -> float:
        """The angle at one time ``t`` (s), on floats: the loop asks once per tick."""
        ...


def _number(obj: object, attr: str, value: Value) -> float:
    """Attribute ``attr`` checked against its declared ``value``, stored back as a float."""
    out = float(value.check(getattr(obj, attr)))
    object.__setattr__(obj, attr, out)
    return out


def _times(t: ArrayLike) -> FloatArray:
    return np.asarray(t, dtype=np.float64)


@dataclass(frozen=True)
class Still:
    """Constant angle ``value_rad``."""

    kind: ClassVar[str] = "still"
    value_rad: float

    def __post_init__(self) -> None:
        _number(self, "value_rad", values.PROFILE_VALUE)

    def sample(self, t: ArrayLike) -> Sample:
        """Angle, rate, accel at times ``t : (n,)``; each ``(n,)``."""
        tt = _times(t)
        zero = np.zeros_like(tt)
        return np.full_like(tt, self.value_rad), zero, zero.copy()

    def angle_at(self, t: float) -> float:
        return self.value_rad


@dataclass(frozen=True)
class Sinusoid:
    """``angle = center + A sin(2 pi f t + phase)``.

    Parameters
    ----------
    center_rad, amplitude_rad : finite (amplitude may be negative or zero).
    frequency_hz : > 0.
    phase_rad : finite.
    """

    kind: ClassVar[str] = "sinusoid"
    center_rad: float
    amplitude_rad: float
    frequency_hz: float
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        _number(self, "center_rad", values.PROFILE_CENTER)
        _number(self, "amplitude_rad", values.PROFILE_AMPLITUDE)
        _number(self, "frequency_hz", values.PROFILE_FREQUENCY)
        _number(self, "phase_rad", values.PROFILE_PHASE)

    @property
    def omega_rad_s(self) -> float:
        """Angular frequency ``2 pi f``."""
        return 2.0 * math.pi * self.frequency_hz

    def sample(self, t: ArrayLike) -> Sample:
        """Angle, rate, accel at times ``t : (n,)``; each ``(n,)``."""
        tt = _times(t)
        w = self.omega_rad_s
        arg = w * tt + self.phase_rad
        s, c = np.sin(arg), np.cos(arg)
        a = self.amplitude_rad
        return self.center_rad + a * s, a * w * c, -a * w * w * s

    def angle_at(self, t: float) -> float:
        w = 2.0 * math.pi * self.frequency_hz
        return self.center_rad + self.amplitude_rad * math.sin(w * t + self.phase_rad)


@dataclass(frozen=True)
class Accelerate:
    """Constant speed for ``t < base_duration_s``, then constant acceleration.

    ``angle(t) = start + v t`` before the switch and
    ``start + v t + a (t - T0)^2 / 2`` after it (continuous angle and rate).

    Parameters
    ----------
    start_rad : angle at ``t = 0``.
    base_speed_rad_s : speed of the base phase.
    base_duration_s : ``T0 >= 0``, length of the base phase.
    acceleration_rad_s2 : acceleration from ``T0`` on.
    """

    kind: ClassVar[str] = "accelerate"
    start_rad: float
    base_speed_rad_s: float
    base_duration_s: float
    acceleration_rad_s2: float

    def __post_init__(self) -> None:
        _number(self, "start_rad", values.PROFILE_START)
        _number(self, "base_speed_rad_s", values.PROFILE_BASE_SPEED)
        _number(self, "base_duration_s", values.PROFILE_BASE_DURATION)
        _number(self, "acceleration_rad_s2", values.PROFILE_ACCELERATION)

    def sample(self, t: ArrayLike) -> Sample:
        """Angle, rate, accel at times ``t : (n,)``; each ``(n,)``."""
        tt = _times(t)
        v, a = self.base_speed_rad_s, self.acceleration_rad_s2
        tau = np.maximum(tt - self.base_duration_s, 0.0)
        accel = np.where(tt >= self.base_duration_s, a, 0.0)
        angle = self.start_rad + v * tt + 0.5 * a * tau * tau
        rate = v + a * tau
        return angle, rate, accel

    def angle_at(self, t: float) -> float:
        tau = max(t - self.base_duration_s, 0.0)
        return self.start_rad + self.base_speed_rad_s * t + 0.5 * self.acceleration_rad_s2 * tau**2


@dataclass(frozen=True)
class Piecewise:
    """Consecutive constant-acceleration segments, then constant speed.

    Parameters
    ----------
    start_rad, start_speed_rad_s : angle and rate at ``t = 0``.
    segments : ``((duration_s, acceleration_rad_s2), ...)``, durations ``>= 0``; segment ``k``
        starts when segment ``k - 1`` ends.  After the last segment the rate stays constant.
        Before ``t = 0`` the start speed is extrapolated.
    """

    kind: ClassVar[str] = "piecewise"
    start_rad: float
    start_speed_rad_s: float
    segments: tuple[tuple[float, float], ...]
    # Knot tables (n + 2 entries: extrapolation before 0, the n segments, the constant tail).
    _t0: FloatArray = field(init=False, repr=False, compare=False)
    _angle0: FloatArray = field(init=False, repr=False, compare=False)
    _rate0: FloatArray = field(init=False, repr=False, compare=False)
    _accel: FloatArray = field(init=False, repr=False, compare=False)
    _bounds: FloatArray = field(init=False, repr=False, compare=False)
    _t0_list: list[float] = field(init=False, repr=False, compare=False)
    _angle0_list: list[float] = field(init=False, repr=False, compare=False)
    _rate0_list: list[float] = field(init=False, repr=False, compare=False)
    _accel_list: list[float] = field(init=False, repr=False, compare=False)
    _bounds_list: list[float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        theta0 = _number(self, "start_rad", values.PROFILE_START)
        v0 = _number(self, "start_speed_rad_s", values.PROFILE_START_SPEED)
        segs = self._checked_segments()
        object.__setattr__(self, "segments", segs)
        n = len(segs)
        d = np.array([s[0] for s in segs], dtype=np.float64).reshape(n)
        a = np.array([s[1] for s in segs], dtype=np.float64).reshape(n)
        bounds = np.concatenate([[0.0], np.cumsum(d)])  # (n+1,) segment boundaries
        rates = v0 + np.concatenate([[0.0], np.cumsum(a * d)])  # rate at each boundary
        angles = theta0 + np.concatenate([[0.0], np.cumsum(rates[:-1] * d + 0.5 * a * d * d)])
        tables = {
            "_t0": np.concatenate([[0.0], bounds]),
            "_angle0": np.concatenate([[theta0], angles]),
            "_rate0": np.concatenate([[v0], rates]),
            "_accel": np.concatenate([[0.0], a, [0.0]]),
            "_bounds": bounds,
        }
        for key, arr in tables.items():
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)
            object.__setattr__(self, f"{key}_list", arr.tolist())  # for angle_at on floats

    def _checked_segments(self) -> tuple[tuple[float, float], ...]:
        raw = self.segments
        if isinstance(raw, str | bytes) or not hasattr(raw, "__iter__"):
            raise ConfigError(
                f"expected segments to be a sequence of (duration_s, acceleration_rad_s2), "
                f"got {raw!r}",
                key="segments",
            )
        out: list[tuple[float, float]] = []
        for i, seg in enumerate(raw):
            key = f"segments[{i}]"
            try:
                dur, acc = seg
            except (TypeError, ValueError):
                raise ConfigError(
                    f"expected a pair (duration_s, acceleration_rad_s2), got {seg!r}", key=key
                ) from None
            vals = []
            for name, val in (("duration_s", dur), ("acceleration_rad_s2", acc)):
                ok = isinstance(val, int | float | np.integer | np.floating) and not isinstance(
                    val, bool
                )
                if not ok or not math.isfinite(float(val)):
                    raise ConfigError(
                        f"expected {name} to be a finite number, got {val!r}", key=key
                    )
                vals.append(float(val))
            if vals[0] < 0.0:
                raise ConfigError(f"expected duration_s >= 0, got {vals[0]}", key=key)
            out.append((vals[0], vals[1]))
        return tuple(out)

    @property
    def duration_s(self) -> float:
        """Total length of the accelerating segments."""
        return float(self._bounds[-1])

    def sample(self, t: ArrayLike) -> Sample:
        """Angle, rate, accel at times ``t : (n,)``; each ``(n,)``."""
        tt = _times(t)
        # 0: t < 0 (extrapolated start speed); k+1: segment k; n+1: constant tail.
        # side="right" skips zero-length segments and makes accel right-continuous.
        idx = np.searchsorted(self._bounds, tt, side="right")
        tau = tt - self._t0[idx]
        acc = self._accel[idx]
        rate = self._rate0[idx] + acc * tau
        angle = self._angle0[idx] + self._rate0[idx] * tau + 0.5 * acc * tau * tau
        return angle, rate, acc

    def angle_at(self, t: float) -> float:
        i = bisect.bisect_right(self._bounds_list, t)
        tau = t - self._t0_list[i]
        return self._angle0_list[i] + self._rate0_list[i] * tau + 0.5 * self._accel_list[i] * tau**2


@dataclass(frozen=True)
class StepRamp:
    """Rashbass's step-ramp: ``start`` until ``at_s``, then a jump of ``step`` and from there a
    ramp at ``speed`` (``speed = 0``: a plain step). Right-continuous: at ``at_s`` the angle
    is already ``start + step``; the rate there is ``speed`` (the jump itself has no finite
    rate, and the sampled rate and acceleration ignore it).

    Parameters
    ----------
    start_rad, step_rad, speed_rad_s : finite.  at_s : finite, >= 0.
    """

    kind: ClassVar[str] = "step_ramp"
    start_rad: float
    at_s: float
    step_rad: float
    speed_rad_s: float = 0.0

    def __post_init__(self) -> None:
        _number(self, "start_rad", values.PROFILE_START)
        _number(self, "at_s", values.PROFILE_AT)
        _number(self, "step_rad", values.PROFILE_STEP)
        _number(self, "speed_rad_s", values.PROFILE_SPEED)

    def sample(self, t: ArrayLike) -> Sample:
        """Angle, rate, accel at times ``t : (n,)``; each ``(n,)``."""
        tt = _times(t)
        after = tt >= self.at_s
        tau = np.where(after, tt - self.at_s, 0.0)
        angle = self.start_rad + np.where(after, self.step_rad + self.speed_rad_s * tau, 0.0)
        rate = np.where(after, self.speed_rad_s, 0.0)
        return angle, rate, np.zeros_like(tt)

    def angle_at(self, t: float) -> float:
        if t < self.at_s:
            return self.start_rad
        return self.start_rad + self.step_rad + self.speed_rad_s * (t - self.at_s)


@dataclass(frozen=True)
class Step(StepRamp):
    """A step: ``start`` until ``at_s``, then ``start + step`` (a step-ramp of speed 0)."""

    kind: ClassVar[str] = "step"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.speed_rad_s != 0.0:
            raise ConfigError(
                f"expected no speed for a step (use step_ramp), got {self.speed_rad_s}",
                key="speed_rad_s",
            )


@dataclass(frozen=True)
class Staircase:
    """Steps at given times: ``start`` until the first ``at_s``, then each step added at its
    time (a main-sequence experiment: saccades of several amplitudes in one run).
    Right-continuous; the rate and acceleration are zero between steps.

    Parameters
    ----------
    start_rad : finite.  steps : ((at_s, step_rad), ...), at least one, times >= 0 and
    strictly increasing, every number finite.
    """

    kind: ClassVar[str] = "staircase"
    start_rad: float
    steps: tuple[tuple[float, float], ...]
    _times: list[float] = field(init=False, repr=False, compare=False)
    _levels: list[float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _number(self, "start_rad", values.PROFILE_START)
        rows = tuple(tuple(float(v) for v in row) for row in self.steps)
        if not rows:
            raise ConfigError("expected at least one [at_s, step_deg] row", key="steps")
        last = -math.inf
        for i, row in enumerate(rows):
            if len(row) != 2 or not all(math.isfinite(v) for v in row):
                raise ConfigError(
                    f"expected a pair of finite numbers [at_s, step], got {row!r}",
                    key=f"steps[{i}]",
                )
            if row[0] < 0 or row[0] <= last:
                raise ConfigError(
                    f"expected times >= 0 and increasing, got {row[0]} after {last}",
                    key=f"steps[{i}]",
                )
            last = row[0]
        object.__setattr__(self, "steps", rows)
        object.__setattr__(self, "_times", [r[0] for r in rows])
        levels = [self.start_rad]
        for _, step in rows:
            levels.append(levels[-1] + step)
        object.__setattr__(self, "_levels", levels)

    def sample(self, t: ArrayLike) -> Sample:
        tt = _times(t)
        idx = np.searchsorted(np.asarray(self._times, dtype=float), tt, side="right")
        angle = np.asarray(self._levels, dtype=float)[idx]
        return angle, np.zeros_like(tt), np.zeros_like(tt)

    def angle_at(self, t: float) -> float:
        return self._levels[bisect.bisect_right(self._times, t)]


@dataclass(frozen=True)
class Target:
    """A target moving on a sphere of radius ``range_m`` around the head.

    Parameters
    ----------
    azimuth, elevation : angle profiles (azimuth positive left, elevation positive up).
    range_m : distance from the head centre, > 0.
    radius_m : the target's radius (a disc facing the viewer, as rendered frames draw it).
    """

    azimuth: Profile
    elevation: Profile
    range_m: float
    radius_m: float = 0.05

    def __post_init__(self) -> None:
        for key in ("azimuth", "elevation"):
            prof = getattr(self, key)
            if not isinstance(prof, Profile):
                raise ConfigError(f"expected {key} to be a Profile, got {prof!r}", key=key)
        _number(self, "range_m", values.TARGET_RANGE)
        _number(self, "radius_m", values.TARGET_RADIUS)

    def angles(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Azimuth and elevation at times ``t : (n,)``; each ``(n,)``."""
        return self.azimuth.sample(t)[0], self.elevation.sample(t)[0]

    def point_at(self, t: float) -> tuple[float, float, float]:
        """The head-centred point at one time ``t`` (s), on floats."""
        return spherical_point(self.azimuth.angle_at(t), self.elevation.angle_at(t), self.range_m)

    def point(self, t: ArrayLike) -> FloatArray:
        """Head-centred Cartesian points at times ``t : (n,)``; ``(n, 3)``."""
        az, el = self.angles(t)
        return spherical_point_array(az, el, self.range_m)
