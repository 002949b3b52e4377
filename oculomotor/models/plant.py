"""Per-axis plant and tracking-error models, discretised exactly (zero-order hold).

Per axis the tracking state is ``x = [psi, psi_dot, e, e_dot]``: camera angle, camera rate,
tracking error (target angle minus camera angle) and its rate (paper, eq. 1).

Camera axis kinds (continuous time, input ``u`` held over one period):

* ``double_integrator``: ``psi_ddot = u`` (``u`` is the angular acceleration).
* ``velocity_servo``: ``psi_ddot = (u - psi_dot) / tau`` (``u`` is the commanded rate, the
  unit's local speed loop is a first-order lag of time constant ``tau``).

Target model (the controller's assumption about the target, per axis): its angle is driven by an
unknown bounded input ``v`` through ``s_dot = v - s / tau_t`` where ``s`` is the target's angular
rate. ``tau_t = inf`` is the paper's double integrator; a finite ``tau_t`` bounds the target rate
by ``v_max * tau_t`` for every admissible ``v``, which is what lets a rate-limited camera keep a
target in its window for ever (see ``oculomotor.control.problems._invariant``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from oculomotor import values
from oculomotor.errors import ConfigError
from oculomotor.values import AxisKind


def _finite(name: str, value: float, *, positive: bool = False) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"expected a finite number, got {value!r}", key=name)
    if positive and value <= 0:
        raise ConfigError(f"expected a positive number, got {value!r}", key=name)


@dataclass(frozen=True)
class AxisPlant:
    """Limits and dynamics of one pan or tilt axis (SI units, radians).

    ``resolution_rad`` is the size of one motor step (0 for a continuous axis).
    """

    kind: AxisKind
    angle_min_rad: float
    angle_max_rad: float
    max_rate_rad_s: float
    max_accel_rad_s2: float
    time_constant_s: float = 0.0
    resolution_rad: float = 0.0

    def __post_init__(self) -> None:
        # a file gives the range and the limits in degrees or in steps: the keys reported
        # are the aliases the file schema maps to whichever of the two the file gave
        values.AXIS_KIND.check(self.kind)
        values.AXIS_RANGE.check((self.angle_min_rad, self.angle_max_rad), key="range")
        values.AXIS_MAX_SPEED.check(self.max_rate_rad_s, key="max_rate_rad_s")
        values.AXIS_MAX_ACCEL.check(self.max_accel_rad_s2, key="max_accel_rad_s2")
        values.AXIS_RESOLUTION.check(self.resolution_rad, key="resolution")
        if self.kind is AxisKind.VELOCITY_SERVO:
            values.AXIS_TIME_CONSTANT.check(self.time_constant_s)

    @property
    def input_bound(self) -> float:
        """Bound on ``|u|``: acceleration (double integrator) or commanded rate (servo)."""
        if self.kind is AxisKind.DOUBLE_INTEGRATOR:
            return self.max_accel_rad_s2
        return self.max_rate_rad_s

    def servo_input_step(self, period_s: float, accel_rad_s2: float | None = None) -> float:
        """Bound on ``|u - psi_dot|`` for a servo: the rate may change by at most
        ``max_accel * Ts`` over one period (the unit's configured acceleration, averaged over the
        period; the lag's peak acceleration at the start of a period is higher)."""
        alpha = math.exp(-period_s / self.time_constant_s)
        accel = self.max_accel_rad_s2 if accel_rad_s2 is None else accel_rad_s2
        return accel * period_s / (1.0 - alpha)

    def continuous_camera(self) -> tuple[float, float]:
        """``(a, b)`` with ``psi_ddot = a * psi_dot + b * u``."""
        if self.kind is AxisKind.DOUBLE_INTEGRATOR:
            return 0.0, 1.0
        return -1.0 / self.time_constant_s, 1.0 / self.time_constant_s


def zoh(Ac: np.ndarray, Bc: np.ndarray, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation through one matrix exponential.

    Ac : (n, n), Bc : (n, m) -> A : (n, n), B : (n, m) with
    ``expm([[Ac, Bc], [0, 0]] * Ts) = [[A, B], [0, I]]``. Results are remembered by value:
    ``scipy.linalg.expm`` costs milliseconds here, and every eye and simulated axis of every
    run asks for the same few models.
    """
    Ac = np.asarray(Ac, dtype=float)
    Bc = np.asarray(Bc, dtype=float)
    key = (Ac.shape, Bc.shape, Ac.tobytes(), Bc.tobytes(), float(period_s))
    hit = _ZOH.get(key)
    if hit is None:
        n, m = Bc.shape
        M = np.zeros((n + m, n + m))
        M[:n, :n] = Ac
        M[:n, n:] = Bc
        Md = scipy.linalg.expm(M * period_s)
        hit = (Md[:n, :n], Md[:n, n:])
        for a in hit:
            a.flags.writeable = False
        if len(_ZOH) > 256:
            _ZOH.clear()
        _ZOH[key] = hit
    return hit[0].copy(), hit[1].copy()


_ZOH: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


@dataclass(frozen=True)
class TrackingModel:
    """Discrete per-axis model ``x+ = A x + B u + E v`` (paper eq. 1).

    A : (4, 4), B : (4,), E : (4,); state ``[psi, psi_dot, e, e_dot]``.
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    period_s: float
    axis: AxisPlant
    target_time_constant_s: float
    Ac: np.ndarray = field(repr=False)
    Bc: np.ndarray = field(repr=False)
    Ec: np.ndarray = field(repr=False)

    def step(self, x: np.ndarray, u: float, v: float) -> np.ndarray:
        """One period of the model. x : (4,) -> (4,)."""
        return self.A @ x + self.B * u + self.E * v

    def target_rate(self, x: np.ndarray) -> float:
        return float(x[1] + x[3])


def tracking_model(
    axis: AxisPlant, period_s: float, target_time_constant_s: float = math.inf
) -> TrackingModel:
    """Continuous camera + target model of one axis, discretised exactly at ``period_s``."""
    _finite("period_s", period_s, positive=True)
    if not (target_time_constant_s > 0):
        raise ConfigError(
            f"expected a positive time constant (or inf), got {target_time_constant_s}",
            key="target_speed_time_constant_s",
        )
    a, b = axis.continuous_camera()
    leak = 0.0 if math.isinf(target_time_constant_s) else 1.0 / target_time_constant_s
    Ac = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [0.0, a, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, -leak - a, 0.0, -leak],
        ]
    )
    Bc = np.array([[0.0], [b], [0.0], [-b]])
    Ec = np.array([[0.0], [0.0], [0.0], [1.0]])
    Ad, BEd = zoh(Ac, np.hstack([Bc, Ec]), period_s)
    return TrackingModel(
        A=Ad,
        B=BEd[:, 0].copy(),
        E=BEd[:, 1].copy(),
        period_s=period_s,
        axis=axis,
        target_time_constant_s=target_time_constant_s,
        Ac=Ac,
        Bc=Bc,
        Ec=Ec,
    )


@dataclass(frozen=True)
class AxisSim:
    """The physical axis as simulated: exact camera dynamics plus the unit's hard limits.

    The input is clipped to the unit's bounds (and, for a servo, to its acceleration bound);
    the angle stops at the range ends (rate set to zero there), as a real hard stop does.
    """

    axis: AxisPlant
    period_s: float
    Ap: np.ndarray = field(init=False, repr=False)
    Bp: np.ndarray = field(init=False, repr=False)
    _c: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a, b = self.axis.continuous_camera()
        Ap, Bp = zoh(np.array([[0.0, 1.0], [0.0, a]]), np.array([[0.0], [b]]), self.period_s)
        object.__setattr__(self, "Ap", Ap)
        object.__setattr__(self, "Bp", Bp[:, 0].copy())
        # the per-tick arithmetic runs on Python floats (numpy scalars are several times slower)
        ax = self.axis
        du = ax.servo_input_step(self.period_s) if ax.kind is AxisKind.VELOCITY_SERVO else math.inf
        consts = (
            float(Ap[0, 0]),
            float(Ap[0, 1]),
            float(Ap[1, 0]),
            float(Ap[1, 1]),
            float(Bp[0, 0]),
            float(Bp[1, 0]),
            float(ax.input_bound),
            float(du),
            float(ax.max_rate_rad_s),
            float(ax.angle_min_rad),
            float(ax.angle_max_rad),
        )
        object.__setattr__(self, "_c", consts)

    def clip_input(self, u: float, rate: float) -> float:
        _, _, _, _, _, _, bound, du, _, _, _ = self._c
        u = min(max(u, -bound), bound)
        return min(max(u, rate - du), rate + du)

    def step(self, angle: float, rate: float, u: float) -> tuple[float, float, float]:
        """Advance one period. Returns ``(angle, rate, applied_u)``."""
        a00, a01, a10, a11, b0, b1, bound, du, rmax, lo, hi = self._c
        # min(max(x, a), b) written out (it runs four times per eye and frame, and each
        # builtin call costs more than its comparison): max(x, a) is a only when a > x, min(x,
        # b) is b only when b < x, so NaN and signed zeros come out as the builtins give them
        if -bound > u:
            u = -bound
        if bound < u:
            u = bound
        if rate - du > u:
            u = rate - du
        if rate + du < u:
            u = rate + du
        angle_n = a00 * angle + a01 * rate + b0 * u
        rate_n = a10 * angle + a11 * rate + b1 * u
        if -rmax > rate_n:
            rate_n = -rmax
        if rmax < rate_n:
            rate_n = rmax
        if angle_n > hi:
            angle_n, rate_n = hi, 0.0
        elif angle_n < lo:
            angle_n, rate_n = lo, 0.0
        return angle_n, rate_n, u
