"""Controller tunings (SI units, radians), frozen and checked when built.

Weights multiply radian quantities: ``q`` weighs ``[psi, psi_dot, e, e_dot]``.
"""

from __future__ import annotations

from dataclasses import dataclass

from oculomotor import values as v
from oculomotor.values import Norm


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
            v.PURSUIT_MAX_ACCEL.check(self.max_accel_rad_s2)
        v.PURSUIT_HORIZON.check(self.horizon)
        v.PURSUIT_WINDOW.check(self.window_rad)
        v.PURSUIT_V_MAX.check(self.v_max_rad_s2)
        v.PURSUIT_TAU.check(self.target_speed_time_constant_s)
        v.PURSUIT_Q.check(self.q)
        v.PURSUIT_LQR_Q.check(self.lqr_q)
        v.PURSUIT_R.check(self.r)
        v.PURSUIT_LQR_R.check(self.lqr_r)
        v.PURSUIT_NORM.check(self.norm)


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
        v.SACCADE_N_MAX.check(self.n_max)
        v.SACCADE_LANDING_WINDOW.check(self.landing_window_rad)
        v.SACCADE_LANDING_ERROR_RATE.check(self.landing_error_rate_rad_s)
        v.SACCADE_LANDING_RATE.check(self.landing_rate_rad_s)
        v.SACCADE_Q.check(self.q)
        v.SACCADE_FALLBACK_Q.check(self.fallback_q)
        v.SACCADE_R.check(self.r)
        v.SACCADE_FALLBACK_R.check(self.fallback_r)
        v.SACCADE_FALLBACK_HORIZON.check(self.fallback_horizon)
        v.SACCADE_NORM.check(self.norm)

    @property
    def fallback_n(self) -> int:
        return self.fallback_horizon or self.n_max
