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

The filter runs every tick on every axis, so a state keeps its mean and covariance as twelve
Python floats and the step is written out on them: no array is built per tick.  The
``mean`` and ``cov`` arrays of a state made by the filter are built on first access only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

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

# A state's numbers, flat: mean (x, v, a), then the covariance row by row (9 entries).
_Flat = tuple[float, ...]


def _readonly(a: FloatArray) -> FloatArray:
    a.flags.writeable = False
    return a


def _frozen(a: FloatArray, shape: tuple[int, ...]) -> FloatArray:
    """A read-only view of the fresh array ``a``, reshaped: the buffer's owner is read-only
    too, so the flag cannot be turned back on (a state's arrays and floats stay in step)."""
    a.flags.writeable = False
    return a.reshape(shape) if a.shape != shape else a.view()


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
    # (T, T^2/2, Q00, Q01, Q02, Q11, Q12, Q22, R): the constants of one step, as floats.
    _step: tuple[float, ...] = field(init=False, repr=False, compare=False)
    # The initial covariance diag(R, rate var, accel var), flat row by row.
    _cov0: tuple[float, ...] = field(init=False, repr=False, compare=False)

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
        # Q is symmetric entry for entry (the same expressions), so six entries describe it.
        q_ = Q.tolist()
        step = (T, 0.5 * T * T, q_[0][0], q_[0][1], q_[0][2], q_[1][1], q_[1][2], q_[2][2])
        object.__setattr__(self, "_step", (*step, self.meas_var_rad2))
        R, vr, va = self.meas_var_rad2, self.init_rate_var, self.init_accel_var
        object.__setattr__(self, "_cov0", (R, 0.0, 0.0, 0.0, vr, 0.0, 0.0, 0.0, va))


@dataclass(frozen=True)
class KalmanState:
    """Gaussian belief over ``[angle, rate, accel]``.

    Parameters
    ----------
    mean : (3,)
    cov : (3, 3) symmetric positive semi-definite.

    The arrays are copied and made read-only for good (the flag cannot be turned back on).
    The state also keeps its twelve numbers as floats, which ``angle``, ``rate``, ``accel``
    and the filter read; states made by the filter build ``mean`` and ``cov`` on first
    access only.
    """

    mean: FloatArray
    cov: FloatArray
    _flat: _Flat = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        m = np.array(self.mean, dtype=np.float64)
        P = np.array(self.cov, dtype=np.float64)
        if m.shape != (3,):
            raise ValueError(f"expected mean of shape (3,), got {m.shape}")
        if P.shape != (3, 3):
            raise ValueError(f"expected cov of shape (3, 3), got {P.shape}")
        object.__setattr__(self, "mean", _frozen(m, (3,)))
        object.__setattr__(self, "cov", _frozen(P, (3, 3)))
        object.__setattr__(self, "_flat", (*m.tolist(), *P.ravel().tolist()))

    if not TYPE_CHECKING:  # hidden from type checkers: they would accept any attribute

        def __getattr__(self, name: str) -> FloatArray:
            # Only reached when the attribute is missing: the arrays of a state made by
            # the filter, built here once from the floats (the state is immutable).
            if name == "mean":
                a = _frozen(np.array(self._flat[:3], dtype=np.float64), (3,))
            elif name == "cov":
                a = _frozen(np.array(self._flat[3:], dtype=np.float64), (3, 3))
            else:
                raise AttributeError(
                    f"{type(self).__name__!r} object has no attribute {name!r}", name=name, obj=self
                )
            self.__dict__[name] = a
            return a

    @property
    def angle(self) -> float:
        return self._flat[0]

    @property
    def rate(self) -> float:
        return self._flat[1]

    @property
    def accel(self) -> float:
        return self._flat[2]

    @property
    def angle_var(self) -> float:
        """The variance of the angle (rad^2)."""
        return self._flat[3]


def kf_init(cfg: KalmanConfig, angle: float, rate: float = 0.0, accel: float = 0.0) -> KalmanState:
    """Initial belief: mean ``[angle, rate, accel]``, diagonal covariance
    ``diag(meas_var_rad2, init_rate_var, init_accel_var)``."""
    if type(angle) is not float or type(rate) is not float or type(accel) is not float:
        # NumPy scalars, ints and the like: convert exactly as an array would.
        angle, rate, accel = np.array([angle, rate, accel], dtype=np.float64).tolist()
    return _state((angle, rate, accel, *cfg._cov0))


def kf_predict(cfg: KalmanConfig, s: KalmanState) -> KalmanState:
    """One period of the constant-acceleration model: ``F m``, ``F P F^T + Q``."""
    return _state(_predict(cfg._step, s._flat))


def kf_update(cfg: KalmanConfig, s: KalmanState, z: float) -> KalmanState:
    """Measurement update with the angle measurement ``z`` [rad] (Joseph form)."""
    return _state(_update(cfg._step, s._flat, float(z)))


def kf_step(cfg: KalmanConfig, s: KalmanState, z: float | None) -> KalmanState:
    """Predict one period, then update with ``z`` unless it is ``None`` (no measurement,
    e.g. during a ballistic saccade)."""
    c = cfg._step
    d = _predict(c, s._flat)
    if z is not None:
        d = _update(c, d, float(z))
    return _state(d)


# The 3x3 algebra below is written out on Python floats: for matrices this small it is
# many times faster than NumPy calls, and the filter runs every tick on every axis.  Every
# covariance entry is worked out, then the pairs are averaged, so a state given an
# unsymmetric covariance is treated exactly as the matrix formulas treat it.


def _predict(c: tuple[float, ...], d: _Flat) -> _Flat:
    T, h, q00, q01, q02, q11, q12, q22, _ = c
    x, v, a, p00, p01, p02, p10, p11, p12, p20, p21, p22 = d
    # F P: rows of F combine rows of P (the last row of F P is the last row of P).
    r00 = p00 + T * p10 + h * p20
    r01 = p01 + T * p11 + h * p21
    r02 = p02 + T * p12 + h * p22
    r10 = p10 + T * p20
    r11 = p11 + T * p21
    r12 = p12 + T * p22
    # (F P) F^T: the same combination applied to the columns, plus Q.
    o00 = r00 + T * r01 + h * r02 + q00
    o01 = r01 + T * r02 + q01
    o02 = r02 + q02
    o10 = r10 + T * r11 + h * r12 + q01
    o11 = r11 + T * r12 + q11
    o12 = r12 + q12
    o20 = p20 + T * p21 + h * p22 + q02
    o21 = p21 + T * p22 + q12
    o22 = p22 + q22
    s01 = 0.5 * (o01 + o10)
    s02 = 0.5 * (o02 + o20)
    s12 = 0.5 * (o12 + o21)
    return (x + T * v + h * a, v + T * a, a, o00, s01, s02, s01, o11, s12, s02, s12, o22)


def _update(c: tuple[float, ...], d: _Flat, z: float) -> _Flat:
    R = c[8]
    x, v, a, p00, p01, p02, p10, p11, p12, p20, p21, p22 = d
    S = p00 + R  # scalar innovation variance; P H^T is the first column of P
    k0, k1, k2 = p00 / S, p10 / S, p20 / S
    y = z - x
    # Joseph form: A P A^T + R K K^T with A = I - K H, i.e. (A M)_ij = M_ij - K_i M_0j.
    a00, a01, a02 = p00 - k0 * p00, p01 - k0 * p01, p02 - k0 * p02
    a10, a11, a12 = p10 - k1 * p00, p11 - k1 * p01, p12 - k1 * p02
    a20, a21, a22 = p20 - k2 * p00, p21 - k2 * p01, p22 - k2 * p02
    rk0, rk1, rk2 = R * k0, R * k1, R * k2
    o00 = a00 - a00 * k0 + rk0 * k0
    o01 = a01 - a00 * k1 + rk0 * k1
    o02 = a02 - a00 * k2 + rk0 * k2
    o10 = a10 - a10 * k0 + rk1 * k0
    o11 = a11 - a10 * k1 + rk1 * k1
    o12 = a12 - a10 * k2 + rk1 * k2
    o20 = a20 - a20 * k0 + rk2 * k0
    o21 = a21 - a20 * k1 + rk2 * k1
    o22 = a22 - a20 * k2 + rk2 * k2
    s01 = 0.5 * (o01 + o10)
    s02 = 0.5 * (o02 + o20)
    s12 = 0.5 * (o12 + o21)
    return (x + k0 * y, v + k1 * y, a + k2 * y, o00, s01, s02, s01, o11, s12, s02, s12, o22)


_new = object.__new__


def _state(d: _Flat) -> KalmanState:
    """A state from its twelve floats, without arrays (they are built on first access)."""
    s = _new(KalmanState)
    s.__dict__["_flat"] = d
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
    x, v, a = s._flat[:3]
    return np.array([x + v * h + 0.5 * a * h * h, v + a * h, a])
