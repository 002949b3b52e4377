"""Robust positively invariant terminal set for the smooth-pursuit min-max MPC.

A finite-horizon min-max feasible set is not robustly invariant in general, and with a
rate-limited camera against an unbounded-speed target no non-empty invariant set exists at all.
With the leaky target model of :mod:`oculomotor.models.plant` (target rate bounded by
``v_max * tau_t``) the error dynamics admit one. We compute the maximal robust positively
invariant set ``O_inf`` of the closed loop ``x+ = (A + B K) x + E v`` under an LQR gain ``K``,
for ``|v| <= v_max`` and all pursuit constraints (window, rate, input, acceleration), by
constraint tightening (Kolmanovsky & Gilbert): only LPs, no projection. Used as the terminal set
of the scenario tree, it makes the pursuit law's feasible set robustly invariant (recursive
feasibility: shift the tree, append ``K x`` at the leaves).

The camera angle ``psi`` feeds neither the dynamics of the other states nor any pursuit
constraint, so the set is computed on ``y = [psi_dot, e, e_dot]`` and lifted as a cylinder.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from oculomotor.control.polytope import Polytope
from oculomotor.errors import ControllerBuildError
from oculomotor.models.plant import AxisKind, TrackingModel

log = logging.getLogger(__name__)


def dlqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Gain ``K`` (m, n) with ``u = K x`` minimising the infinite-horizon quadratic cost."""
    try:
        P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ControllerBuildError(
            "no stabilising LQR gain for the pursuit error dynamics "
            f"({exc}); with a rate-limited camera the target model needs a finite "
            "target_speed_time_constant_s"
        ) from exc
    return np.asarray(-np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A))


@dataclass(frozen=True)
class PursuitConstraints:
    """Per-axis constraints of smooth pursuit, as ``C x + D u <= c`` rows.

    C : (m, 4), D : (m,), c : (m,).
    """

    C: np.ndarray
    D: np.ndarray
    c: np.ndarray


def pursuit_constraints(
    model: TrackingModel, window_rad: float, accel_limit_rad_s2: float | None = None
) -> PursuitConstraints:
    """Window, rate, input and acceleration rows. ``accel_limit_rad_s2`` caps the acceleration
    smooth pursuit may use below the unit's own (saccades keep the full authority)."""
    ax = model.axis
    accel = ax.max_accel_rad_s2
    if accel_limit_rad_s2 is not None:
        accel = min(accel, accel_limit_rad_s2)
    u_bound = accel if ax.kind is AxisKind.DOUBLE_INTEGRATOR else ax.input_bound
    rows: list[tuple[list[float], float, float]] = [
        ([0, 0, 1, 0], 0.0, window_rad),
        ([0, 0, -1, 0], 0.0, window_rad),
        ([0, 1, 0, 0], 0.0, ax.max_rate_rad_s),
        ([0, -1, 0, 0], 0.0, ax.max_rate_rad_s),
        ([0, 0, 0, 0], 1.0, u_bound),
        ([0, 0, 0, 0], -1.0, u_bound),
    ]
    if ax.kind is AxisKind.VELOCITY_SERVO:
        da = ax.servo_input_step(model.period_s, accel)
        rows += [([0, -1, 0, 0], 1.0, da), ([0, 1, 0, 0], -1.0, da)]
    return PursuitConstraints(
        C=np.array([r[0] for r in rows], dtype=float),
        D=np.array([r[1] for r in rows], dtype=float),
        c=np.array([r[2] for r in rows], dtype=float),
    )


@dataclass(frozen=True)
class TerminalSet:
    """The terminal set and the gain that keeps it invariant.

    K : (4,) with ``u = K @ x`` (``K[0] == 0``), polytope over the full state (4-D).
    """

    K: np.ndarray
    polytope: Polytope
    determinedness_index: int


def robust_invariant_set(
    model: TrackingModel,
    cons: PursuitConstraints,
    v_max: float,
    q_lqr: np.ndarray,
    r_lqr: float,
    max_iter: int = 400,
) -> TerminalSet:
    """Maximal robust positively invariant set of the LQR closed loop (see module doc)."""
    A, B, E = model.A, model.B, model.E
    if np.any(np.abs(A[1:, 0]) > 0):
        raise ControllerBuildError("camera angle must not feed the error dynamics")
    Ar, Br, Er = A[1:, 1:], B[1:].reshape(3, 1), E[1:]
    Kr = dlqr(Ar, Br, np.diag(q_lqr), np.array([[r_lqr]]))[0]
    AK = Ar + Br @ Kr[None, :]
    rho = max(abs(np.linalg.eigvals(AK)))
    if rho >= 1.0 - 1e-9:
        raise ControllerBuildError(
            f"pursuit terminal gain is not stabilising (spectral radius {rho:.6f}); "
            "the target model needs a finite target_speed_time_constant_s"
        )
    F = cons.C[:, 1:] + cons.D[:, None] * Kr[None, :]  # rows on y
    c = cons.c.copy()
    Hs = [F.copy()]
    hs = [c.copy()]
    Fk = F.copy()
    tight = np.zeros_like(c)
    for k in range(1, max_iter + 1):
        tight = tight + v_max * np.abs(Fk @ Er)
        Fk = Fk @ AK
        bound = c - tight
        if np.any(bound < 0):
            raise ControllerBuildError(
                "no robust invariant pursuit set: after tightening for the disturbance bound "
                f"v_max = {v_max:.4g} rad/s^2 over {k} steps a constraint bound is negative; "
                "lower v_max, widen the window, or raise the plant's rate/acceleration limits"
            )
        current = Polytope(np.vstack(Hs), np.concatenate(hs))
        redundant = all(current.support(Fk[i]) <= bound[i] + 1e-10 for i in range(len(bound)))
        if redundant:
            poly = current.remove_redundant()
            H4 = np.hstack([np.zeros((poly.H.shape[0], 1)), poly.H])
            log.debug("O_inf determined after %d steps, %d facets", k, H4.shape[0])
            return TerminalSet(
                K=np.concatenate([[0.0], Kr]),
                polytope=Polytope(H4, poly.h),
                determinedness_index=k,
            )
        Hs.append(Fk.copy())
        hs.append(bound.copy())
    raise ControllerBuildError(
        f"robust invariant set not finitely determined within {max_iter} steps "
        f"(closed-loop spectral radius {rho:.6f})"
    )
