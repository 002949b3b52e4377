"""Per-axis constant-acceleration Kalman filter on a target angle.

State ``x = [angle, rate, accel]`` (rad, rad/s, rad/s^2); only the angle is measured.  The
continuous model is a triple integrator driven by white jerk of power spectral density
``q = jerk_psd`` (rad^2/s^5).  Discretised exactly over the period ``T``::

    F = [[1, T, T^2/2],        Q = q [[T^5/20, T^4/8, T^3/6],
         [0, 1, T    ],               [T^4/8,  T^3/3, T^2/2],
         [0, 0, 1    ]]               [T^3/6,  T^2/2, T    ]]

    H = [[1, 0, 0]],  R = meas_var_rad2

The innovation is scalar, so the update needs no matrix inverse; the covariance update uses
the Joseph form and is symmetrised, keeping it symmetric positive semi-definite.  ``F``, ``Q``
and ``H`` are kept on the config for reference; the per-tick arithmetic exploits their
structure directly.

The functions are pure: they take a :class:`KalmanState` and return a new one.  Angles are
not wrapped; feed an unwrapped measurement sequence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from oculomotor.errors import ConfigError

FloatArray = NDArray[np.float64]

__all__ = [
    "KalmanConfig",
    "KalmanState",
    "kf_init",
    "kf_predict",
    "kf_step",
    "kf_update",
    "prediction",
]


def _readonly(a: FloatArray) -> FloatArray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class KalmanConfig:
    """Filter parameters and the prebuilt model matrices.

    Parameters
    ----------
    period_s : sampling period ``T > 0``.
    jerk_psd : white-jerk spectral density ``q >= 0`` [rad^2/s^5].
    meas_var_rad2 : angle measurement variance ``R > 0`` [rad^2].
    init_rate_var : initial rate variance ``>= 0`` [rad^2/s^2].
    init_accel_var : initial acceleration variance ``>= 0`` [rad^2/s^4].

    Attributes
    ----------
    F : (3, 3) transition.  Q : (3, 3) process noise.  H : (1, 3) measurement.
    """

    period_s: float
    jerk_psd: float
    meas_var_rad2: float
    init_rate_var: float
    init_accel_var: float
    F: FloatArray = field(init=False, repr=False, compare=False)
    Q: FloatArray = field(init=False, repr=False, compare=False)
    H: FloatArray = field(init=False, repr=False, compare=False)
    _q: tuple[tuple[float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        bounds = {
            "period_s": (False, "> 0"),
            "jerk_psd": (True, ">= 0"),
            "meas_var_rad2": (False, "> 0"),
            "init_rate_var": (True, ">= 0"),
            "init_accel_var": (True, ">= 0"),
        }
        for key, (zero_ok, text) in bounds.items():
            val = getattr(self, key)
            if isinstance(val, bool) or not isinstance(val, int | float | np.integer | np.floating):
                raise ConfigError(f"expected {key} to be a number, got {val!r}", key=key)
            x = float(val)
            if not math.isfinite(x) or x < 0.0 or (x == 0.0 and not zero_ok):
                raise ConfigError(f"expected {key} {text}, got {x!r}", key=key)
            object.__setattr__(self, key, x)
        T, q = self.period_s, self.jerk_psd
        F = np.array([[1.0, T, 0.5 * T * T], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
        T2, T3, T4, T5 = T**2, T**3, T**4, T**5
        Q = q * np.array(
            [
                [T5 / 20.0, T4 / 8.0, T3 / 6.0],
                [T4 / 8.0, T3 / 3.0, T2 / 2.0],
                [T3 / 6.0, T2 / 2.0, T],
            ]
        )
        H = np.array([[1.0, 0.0, 0.0]])
        object.__setattr__(self, "F", _readonly(F))
        object.__setattr__(self, "Q", _readonly(Q))
        object.__setattr__(self, "H", _readonly(H))
        object.__setattr__(self, "_q", tuple(tuple(float(x) for x in row) for row in Q))


@dataclass(frozen=True)
class KalmanState:
    """Gaussian belief over ``[angle, rate, accel]``.

    Parameters
    ----------
    mean : (3,)
    cov : (3, 3) symmetric positive semi-definite.

    The arrays are copied and made read-only.
    """

    mean: FloatArray
    cov: FloatArray

    def __post_init__(self) -> None:
        m = np.array(self.mean, dtype=np.float64)
        P = np.array(self.cov, dtype=np.float64)
        if m.shape != (3,):
            raise ValueError(f"expected mean of shape (3,), got {m.shape}")
        if P.shape != (3, 3):
            raise ValueError(f"expected cov of shape (3, 3), got {P.shape}")
        object.__setattr__(self, "mean", _readonly(m))
        object.__setattr__(self, "cov", _readonly(P))

    @property
    def angle(self) -> float:
        return float(self.mean[0])

    @property
    def rate(self) -> float:
        return float(self.mean[1])

    @property
    def accel(self) -> float:
        return float(self.mean[2])


def kf_init(cfg: KalmanConfig, angle: float, rate: float = 0.0, accel: float = 0.0) -> KalmanState:
    """Initial belief: mean ``[angle, rate, accel]``, diagonal covariance
    ``diag(meas_var_rad2, init_rate_var, init_accel_var)``."""
    return KalmanState(
        np.array([angle, rate, accel], dtype=np.float64),
        np.diag([cfg.meas_var_rad2, cfg.init_rate_var, cfg.init_accel_var]),
    )


def kf_predict(cfg: KalmanConfig, s: KalmanState) -> KalmanState:
    """One period of the constant-acceleration model: ``F m``, ``F P F^T + Q``."""
    m, P = _predict(cfg, s.mean.tolist(), s.cov.tolist())
    return _state(m, P)


def kf_update(cfg: KalmanConfig, s: KalmanState, z: float) -> KalmanState:
    """Measurement update with the angle measurement ``z`` [rad] (Joseph form)."""
    m, P = _update(cfg, s.mean.tolist(), s.cov.tolist(), float(z))
    return _state(m, P)


def kf_step(cfg: KalmanConfig, s: KalmanState, z: float | None) -> KalmanState:
    """Predict one period, then update with ``z`` unless it is ``None`` (no measurement,
    e.g. during a ballistic saccade)."""
    m, P = _predict(cfg, s.mean.tolist(), s.cov.tolist())
    if z is not None:
        m, P = _update(cfg, m, P, float(z))
    return _state(m, P)


# The 3x3 algebra below is written out on Python floats: for matrices this small it is
# several times faster than NumPy calls, and the filter runs every tick on every axis.

Vec = list[float]
Mat = list[list[float]]


def _predict(cfg: KalmanConfig, m: Vec, P: Mat) -> tuple[Vec, Mat]:
    T = cfg.period_s
    h = 0.5 * T * T
    x, v, a = m
    # F P: rows of F combine rows of P.
    p0, p1, p2 = P
    r0 = [p0[j] + T * p1[j] + h * p2[j] for j in range(3)]
    r1 = [p1[j] + T * p2[j] for j in range(3)]
    # (F P) F^T: the same combination applied to the columns, plus Q.
    q = cfg._q
    out: Mat = []
    for i, r in enumerate((r0, r1, p2)):
        qi = q[i]
        out.append([r[0] + T * r[1] + h * r[2] + qi[0], r[1] + T * r[2] + qi[1], r[2] + qi[2]])
    _symmetrise(out)
    return [x + T * v + h * a, v + T * a, a], out


def _update(cfg: KalmanConfig, m: Vec, P: Mat, z: float) -> tuple[Vec, Mat]:
    R = cfg.meas_var_rad2
    p = [P[0][0], P[1][0], P[2][0]]  # P H^T
    S = p[0] + R  # scalar innovation variance
    K = [p[0] / S, p[1] / S, p[2] / S]
    y = z - m[0]
    mean = [m[0] + K[0] * y, m[1] + K[1] * y, m[2] + K[2] * y]
    # Joseph form: A P A^T + R K K^T with A = I - K H, i.e. (A M)_ij = M_ij - K_i M_0j.
    AP = [[P[i][j] - K[i] * P[0][j] for j in range(3)] for i in range(3)]
    out = [[AP[i][j] - AP[i][0] * K[j] + R * K[i] * K[j] for j in range(3)] for i in range(3)]
    _symmetrise(out)
    return mean, out


def _symmetrise(P: Mat) -> None:
    for i in range(3):
        for j in range(i + 1, 3):
            P[i][j] = P[j][i] = 0.5 * (P[i][j] + P[j][i])


def _state(m: Vec, P: Mat) -> KalmanState:
    """Build a state from fresh lists, skipping the defensive copies of ``__post_init__``."""
    s = object.__new__(KalmanState)
    object.__setattr__(s, "mean", _readonly(np.array(m, dtype=np.float64)))
    object.__setattr__(s, "cov", _readonly(np.array(P, dtype=np.float64)))
    return s


def prediction(cfg: KalmanConfig, s: KalmanState, steps: int) -> FloatArray:
    """Mean after ``steps >= 0`` predictions without measurement, ``F^steps m``.

    Returns
    -------
    mean : (3,)
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
        raise ValueError(f"expected steps to be an integer >= 0, got {steps!r}")
    h = int(steps) * cfg.period_s
    x, v, a = (float(c) for c in s.mean)
    return np.array([x + v * h + 0.5 * a * h * h, v + a * h, a])
