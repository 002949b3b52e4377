"""Controller tunings (SI units, radians), frozen and checked when built.

Weights multiply radian quantities: ``q`` weighs ``[psi, psi_dot, e, e_dot]``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from oculomotor.errors import ConfigError


class Norm(enum.Enum):
    ONE = "1"
    INF = "inf"


def _check_weights(name: str, q: tuple[float, ...], n: int) -> None:
    if len(q) != n or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in q):
        raise ConfigError(f"expected {n} finite weights, got {q!r}", key=name)
    if any(v < 0 for v in q):
        raise ConfigError(f"expected non-negative weights, got {q!r}", key=name)


def _check_pos(name: str, value: float, *, allow_inf: bool = False) -> None:
    ok = isinstance(value, (int, float)) and value > 0 and (allow_inf or math.isfinite(value))
    if not ok:
        raise ConfigError(f"expected a positive number, got {value!r}", key=name)


@dataclass(frozen=True)
class PursuitTuning:
    """Robust min-max smooth pursuit (paper eq. 2) with a robust invariant terminal set."""

    horizon: int
    window_rad: float
    v_max_rad_s2: float
    target_speed_time_constant_s: float
    q: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.05)
    r: float = 0.001
    norm: Norm = Norm.ONE
    lqr_q: tuple[float, float, float] = (0.1, 30.0, 0.1)
    lqr_r: float = 1.0
    # Smooth pursuit may use less acceleration than the unit has (None: all of it); saccades
    # always use the unit's full authority.
    max_accel_rad_s2: float | None = None

    def __post_init__(self) -> None:
        if self.max_accel_rad_s2 is not None:
            _check_pos("max_accel_deg_s2", self.max_accel_rad_s2)
        if not isinstance(self.horizon, int) or not 1 <= self.horizon <= 8:
            raise ConfigError(
                f"expected an integer horizon in 1..8 (2^N scenario leaves), got {self.horizon!r}",
                key="horizon",
            )
        _check_pos("window_deg", self.window_rad)
        _check_pos("v_max_deg_s2", self.v_max_rad_s2)
        _check_pos(
            "target_speed_time_constant_s", self.target_speed_time_constant_s, allow_inf=True
        )
        _check_weights("q", self.q, 4)
        _check_weights("lqr_q", self.lqr_q, 3)
        if not (isinstance(self.r, (int, float)) and self.r >= 0):
            raise ConfigError(f"expected r >= 0, got {self.r!r}", key="r")
        _check_pos("lqr_r", self.lqr_r)
        if not isinstance(self.norm, Norm):
            raise ConfigError(f"expected '1' or 'inf', got {self.norm!r}", key="norm")


@dataclass(frozen=True)
class SaccadeTuning:
    """Minimum-time saccade (paper eq. 3): horizons 1..n_max, terminal box ``T_set``.

    ``T_set = {|e| <= landing_window, |e_dot| <= landing_error_rate, |psi_dot| <= landing_rate}``
    (camera angle free) and must lie inside the pursuit law's feasible set.
    """

    n_max: int
    landing_window_rad: float
    landing_error_rate_rad_s: float
    landing_rate_rad_s: float
    q: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.05)
    r: float = 0.001
    fallback_q: tuple[float, float, float, float] = (0.0, 0.0, 100.0, 1.0)
    fallback_r: float = 0.001
    fallback_horizon: int = 0  # 0: use n_max
    norm: Norm = Norm.ONE

    def __post_init__(self) -> None:
        if not isinstance(self.n_max, int) or not 1 <= self.n_max <= 60:
            raise ConfigError(f"expected an integer in 1..60, got {self.n_max!r}", key="n_max")
        _check_pos("landing_window_deg", self.landing_window_rad)
        _check_pos("landing_error_rate_deg_s", self.landing_error_rate_rad_s)
        _check_pos("landing_rate_deg_s", self.landing_rate_rad_s)
        _check_weights("q", self.q, 4)
        _check_weights("fallback_q", self.fallback_q, 4)
        for key, val in (("r", self.r), ("fallback_r", self.fallback_r)):
            if not (isinstance(val, (int, float)) and val >= 0):
                raise ConfigError(f"expected >= 0, got {val!r}", key=key)
        if not isinstance(self.fallback_horizon, int) or self.fallback_horizon < 0:
            raise ConfigError(
                f"expected an integer >= 0, got {self.fallback_horizon!r}", key="fallback_horizon"
            )
        if not isinstance(self.norm, Norm):
            raise ConfigError(f"expected '1' or 'inf', got {self.norm!r}", key="norm")

    @property
    def fallback_n(self) -> int:
        return self.fallback_horizon or self.n_max
