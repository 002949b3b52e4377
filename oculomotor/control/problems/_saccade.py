"""Minimum-time saccades (paper eq. 3) and the fallback law, built with CasADi.

For each horizon ``N = 1..n_max`` one LP with the target input fixed to the estimate ``v_bar``
(a parameter), the plant limits (angle range, rate, input, acceleration) at every step and the
terminal constraint ``x_N in T_set``. At run time the law applies the feasible LP with the
smallest ``N``; with no model mismatch the state then lies in ``T_set`` after exactly ``N`` steps.
If no horizon is feasible, a fallback LP without terminal set and with a heavy weight on the
position error is applied (its angle range is softened, so it is always feasible).
Parameter ``p = [psi, psi_dot, e, e_dot, v_bar]``, clipped to :func:`saccade_domain` first.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import casadi as ca
import numpy as np

from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.polytope import Polytope
from oculomotor.control.problems._builder import LPBuilder
from oculomotor.control.problems._lp import (
    LPSolverFactory,
    OnlineLP,
    ParametricLP,
    SolveStatus,
    reset_solvers,
)
from oculomotor.control.problems._pursuit import OnlinePursuitLaw, PursuitProblem
from oculomotor.control.tuning import SaccadeTuning
from oculomotor.errors import ControllerBuildError
from oculomotor.models.plant import AxisKind, AxisPlant, TrackingModel

log = logging.getLogger(__name__)

SOFT_RANGE_WEIGHT = 1e4

# The saccade laws' domain (both backends clip their parameter to it): errors up to
# DOMAIN_ERROR_RAD, error rates up to the unit's rate, target accelerations up to the unit's
# acceleration. Beyond these the target outruns the unit, and no saccade lands on it anyway.
DOMAIN_ERROR_RAD = 0.5


def saccade_domain(axis: AxisPlant) -> tuple[np.ndarray, np.ndarray]:
    """The box ``(lower, upper)`` of ``p = [psi, psi_dot, e, e_dot, v_bar]`` the saccade laws
    are defined on; a parameter outside is clipped to it first."""
    r, a = axis.max_rate_rad_s, axis.max_accel_rad_s2
    lo = np.array([axis.angle_min_rad, -r, -DOMAIN_ERROR_RAD, -r, -a])
    hi = np.array([axis.angle_max_rad, r, DOMAIN_ERROR_RAD, r, a])
    return lo, hi


def landing_set(tuning: SaccadeTuning) -> Polytope:
    """``T_set`` over the full state (camera angle free). 6 facets."""
    inf = np.inf
    return Polytope.box(
        np.array(
            [
                -inf,
                -tuning.landing_rate_rad_s,
                -tuning.landing_window_rad,
                -tuning.landing_error_rate_rad_s,
            ]
        ),
        np.array(
            [
                inf,
                tuning.landing_rate_rad_s,
                tuning.landing_window_rad,
                tuning.landing_error_rate_rad_s,
            ]
        ),
    )


@dataclass(frozen=True)
class SaccadeProblems:
    model: TrackingModel
    tuning: SaccadeTuning
    t_set: Polytope
    horizons: tuple[ParametricLP, ...]  # index N-1
    fallback: ParametricLP

    def u_index(self, lp: ParametricLP) -> int:
        return lp.labels["u"].start


def _saccade_lp(
    model: TrackingModel,
    name: str,
    N: int,
    q: tuple[float, ...],
    r: float,
    tuning: SaccadeTuning,
    terminal: Polytope | None,
) -> ParametricLP:
    ax = model.axis
    A, B, E = ca.DM(model.A), ca.DM(model.B), ca.DM(model.E)
    b = LPBuilder(name, 5)
    u = b.var("u", N, lb=-ax.input_bound, ub=ax.input_bound)
    soft = terminal is None
    slack = b.var("range_slack", N, lb=0.0) if soft else None
    x = b.p[:4]
    vbar = b.p[4]
    cost = ca.SX(0)
    for j in range(N):
        if ax.kind is AxisKind.VELOCITY_SERVO:
            b.abs_le(u[j] - x[1], ax.servo_input_step(model.period_s))
        cost = cost + b.norm_epigraph([u[j]], [r], tuning.norm)
        x = ca.mtimes(A, x) + B * u[j] + E * vbar
        b.abs_le(x[1], ax.max_rate_rad_s)
        if slack is not None:
            b.row(x[0] + slack[j], ax.angle_min_rad, np.inf)
            b.row(x[0] - slack[j], -np.inf, ax.angle_max_rad)
            cost = cost + SOFT_RANGE_WEIGHT * slack[j]
        else:
            b.row(x[0], ax.angle_min_rad, ax.angle_max_rad)
        cost = cost + b.norm_epigraph([x[i] for i in range(4)], list(q), tuning.norm)
    if terminal is not None:
        for i in range(terminal.H.shape[0]):
            b.le(ca.mtimes(ca.DM(terminal.H[i : i + 1]), x), terminal.h[i])
    return b.build(cost)


def build_saccades(
    model: TrackingModel, tuning: SaccadeTuning, pursuit: PursuitProblem | None
) -> SaccadeProblems:
    """All horizon LPs and the fallback; checks ``T_set`` lies in the pursuit feasible set."""
    t_set = landing_set(tuning)
    if pursuit is not None:
        check_landing_inside_pursuit(t_set, pursuit)
    horizons = tuple(
        _saccade_lp(model, f"saccade_N{N}", N, tuning.q, tuning.r, tuning, t_set)
        for N in range(1, tuning.n_max + 1)
    )
    fallback = _saccade_lp(
        model,
        "saccade_fallback",
        tuning.fallback_n,
        tuning.fallback_q,
        tuning.fallback_r,
        tuning,
        None,
    )
    return SaccadeProblems(model, tuning, t_set, horizons, fallback)


def check_landing_inside_pursuit(t_set: Polytope, pursuit: PursuitProblem) -> None:
    """Every vertex of ``T_set`` (a box, camera angle fixed at 0: it plays no part) must be
    feasible for the pursuit LP; the feasible set is convex, so then all of ``T_set`` is."""
    sub = Polytope(
        t_set.H[:, 1:][np.any(t_set.H[:, 1:] != 0, axis=1)],
        t_set.h[np.any(t_set.H[:, 1:] != 0, axis=1)],
    )
    law = OnlinePursuitLaw(pursuit)
    for vert in sub.box_vertices():
        x = np.concatenate([[0.0], vert])
        _, info = law(x)
        if not info.feasible:
            raise ControllerBuildError(
                "saccade landing set T_set is not inside the smooth-pursuit feasible set: "
                f"vertex [psi_dot, e, e_dot] = {np.degrees(vert).round(4).tolist()} deg(/s) is "
                f"{info.status.value} for pursuit; shrink landing_window_deg / "
                "landing_error_rate_deg_s / landing_rate_deg_s or widen the pursuit window"
            )


class OnlineMinTimeSaccadeLaw:
    """Smallest feasible horizon, solved online. ``p = [x (4), v_bar]`` : (5,).

    With ``fallback=False`` (what the eye uses) a state outside ``K_nmax`` answers
    ``INFEASIBLE``, for :class:`~oculomotor.control.planner.PlannedSaccadeLaw` to plan.
    Each LP is solved by a ``solver`` (HiGHS by default, see :class:`OnlinePursuitLaw`).
    """

    n_params = 5

    def __init__(
        self,
        problems: SaccadeProblems,
        *,
        fallback: bool = True,
        solver: LPSolverFactory = OnlineLP,
    ):
        self.problems = problems
        self.use_fallback = fallback
        self._solvers = [solver(lp) for lp in problems.horizons]
        self._fallback = solver(problems.fallback)
        self._iu = [lp.labels["u"].start for lp in problems.horizons]
        self._iu_fb = problems.fallback.labels["u"].start
        self.domain = saccade_domain(problems.model.axis)
        # T_set's rows as Polytope.contains tests them (its default tolerance added once)
        self._t_H = problems.t_set.H
        self._t_h = problems.t_set.h + 1e-9

    def reset(self) -> None:
        """Forget the solvers' warm starts, if they keep one (a run starts afresh)."""
        reset_solvers([*self._solvers, self._fallback])

    @property
    def solvers(self) -> tuple[object, ...]:
        """The LP solvers this law calls (the bench times their share of a call)."""
        return (*self._solvers, self._fallback)

    def feasible_horizons(self, p: np.ndarray) -> list[bool]:
        """Feasibility of every horizon's LP at ``p`` (for tests and diagnostics)."""
        q = np.clip(np.asarray(p, dtype=float), *self.domain)
        return [s.solve(q).status is SolveStatus.OPTIMAL for s in self._solvers]

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        p = np.asarray(p, dtype=float)
        if (self._t_H.dot(p[:4]) <= self._t_h).all():  # landed: p in T_set
            return 0.0, LawInfo(LawStatus.LANDED, 0, 0.0)
        lo, hi = self.domain
        p = np.minimum(np.maximum(p, lo), hi)  # np.clip's answer, for less of its overhead
        failed = False
        for N, (solver, iu) in enumerate(zip(self._solvers, self._iu, strict=True), start=1):
            sol = solver.solve(p)
            if sol.status is SolveStatus.OPTIMAL:
                return float(sol.z[iu]), LawInfo(LawStatus.OPTIMAL, N, sol.cost)
            failed |= sol.status is SolveStatus.FAILED
        if not self.use_fallback:
            status = LawStatus.FAILED if failed else LawStatus.INFEASIBLE
            return 0.0, LawInfo(status, None, np.inf)
        sol = self._fallback.solve(p)
        if sol.status is SolveStatus.OPTIMAL:
            return float(sol.z[self._iu_fb]), LawInfo(LawStatus.FALLBACK, None, sol.cost)
        log.debug("saccade fallback failed: %s", sol.raw_status)
        return 0.0, LawInfo(LawStatus.FAILED, None, np.inf)
