"""Which saccade horizons are feasible, answered by DAQP on the LP condensed over the inputs.

The planner's search for the smallest feasible horizon (:meth:`MinTimePlanner.minimum_horizon`)
asks several horizons' LPs whether they are feasible before it plans on one. Each horizon is
its own HiGHS instance, so in a run most of those questions start HiGHS cold: ~30-90 simplex
iterations and ~0.15-0.5 ms each, 4-9 of them a plan, which was most of an onset's time.

Here the same question is asked of the same constraints written over the inputs alone:
the camera state ``x_k = [psi_k, r_k]`` after ``k`` frames is ``A^k x_0 + sum_j A^(k-1-j) B
u_j``, so the range, rate and servo-step limits and the terminal box are rows of a dense
``N``-column matrix set up once per horizon, and only their bounds depend on the start and the
box. DAQP answers it as a feasibility QP (``min eps/2 |u|^2``) from the empty active set at
every call, so an answer depends on its arguments alone. The plan itself is still solved by
the horizon's HiGHS LP (the inputs the eye executes are unchanged); only the yes/no answers
of the search come from here. ``tests/test_mintime.py`` checks both answer alike.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

# The QP's Hessian eps * I: any feasible point answers; a strictly convex QP keeps DAQP's
# active-set steps well defined.
EPS = 1e-6
# A row is violated when beyond its bound by more than this: HiGHS's default primal
# feasibility tolerance, so that both solvers draw the boundary of feasibility alike.
PRIMAL_TOL = 1e-7


@numba.njit(cache=True, nogil=True)
def _fill_bounds(
    free: np.ndarray, bl: np.ndarray, bu: np.ndarray, U: float, R: float, amin: float,
    amax: float, du: float, servo: bool, r0: float, plo: float, phi_hi: float, vlo: float,
    vhi: float,
) -> bool:  # fmt: skip
    """The rows' bounds ``bl``/``bu`` of a start with the input-free states ``free`` (N, 2)
    and the terminal box; False when no input can meet them (the first input's step is
    empty) or one is not finite. One compiled pass: as NumPy calls on slices these were
    ~15 calls and three quarters of an answer's time. The same operations on the same floats
    as those calls, element by element (a bound is a single subtraction or addition)."""
    N = free.shape[0]
    for j in range(N):
        bl[j] = -U
        bu[j] = U
    if servo:  # u_0 - r_0 within the step (a bound on u_0); max/min as Python's builtins
        lo0 = r0 - du
        hi0 = r0 + du
        bl[0] = lo0 if lo0 > -U else -U
        bu[0] = hi0 if hi0 < U else U
        if bl[0] > bu[0]:
            return False
    a, r = N, 2 * N
    for k in range(N):
        phi, rho = free[k, 0], free[k, 1]
        bl[a + k] = amin - phi
        bu[a + k] = amax - phi
        bl[r + k] = -R - rho
        bu[r + k] = R - rho
    bl[r - 1], bu[r - 1] = plo - free[N - 1, 0], phi_hi - free[N - 1, 0]
    bl[r + N - 1], bu[r + N - 1] = vlo - free[N - 1, 1], vhi - free[N - 1, 1]
    if servo and N > 1:
        for k in range(N - 1):
            bl[r + N + k] = -du + free[k, 1]
            bu[r + N + k] = du + free[k, 1]
    # a start or box that is not finite answers no (a compiled loop: no generators)
    for j in range(bl.shape[0]):  # noqa: SIM110
        if not (math.isfinite(bl[j]) and math.isfinite(bu[j])):
            return False
    return True


class CondensedHorizon:
    """The saccade LP of horizon ``N`` over its inputs ``u_0..u_{N-1}``, for feasibility.

    Rows (each ``lo <= row . u <= hi``): the camera angle after each frame (``N``), its rate
    after each frame (``N``), and for a velocity servo the input step ``|u_j - r_j| <= du``
    for ``j >= 1`` (``N - 1``; ``j = 0`` is a bound on ``u_0``). The last angle and rate rows
    take the terminal box instead of the range and rate limits, as the horizon's HiGHS LP
    does.
    """

    def __init__(self, cam: tuple[float, ...], axis: Any, du: float, servo: bool, N: int):
        import daqp

        a00, a01, a10, a11, b0, b1 = cam
        A = np.array([[a00, a01], [a10, a11]])
        g = np.empty((N, 2))  # g[m] = A^m B
        powers = np.empty((N + 1, 2, 2))  # A^k
        v = np.array([b0, b1])
        powers[0] = np.eye(2)
        for m in range(N):
            g[m] = v
            v = A @ v
            powers[m + 1] = A @ powers[m]
        lag = np.arange(N)[:, None] - np.arange(N)[None, :]
        lower = lag >= 0
        G_psi = np.where(lower, g[np.clip(lag, 0, N - 1), 0], 0.0)
        G_r = np.where(lower, g[np.clip(lag, 0, N - 1), 1], 0.0)
        blocks = [G_psi, G_r]
        if servo and N > 1:
            step = np.eye(N)[1:] - G_r[:-1]  # row j - 1: u_j - r_j, r_j the rate after j frames
            blocks.append(step)
        self.N = N
        self.servo = servo
        self.du = du
        self._powers = powers[1:]  # A^(k + 1) for the state after frame k + 1
        self._U = float(axis.input_bound)
        self._R = float(axis.max_rate_rad_s)
        self._amin = float(axis.angle_min_rad)
        self._amax = float(axis.angle_max_rad)
        M = np.ascontiguousarray(np.vstack(blocks))
        m = M.shape[0]
        self._bu = np.empty(N + m)
        self._bl = np.empty(N + m)
        self._sense = np.zeros(N + m, dtype=np.intc)
        self._model: Any = daqp.Model()
        self._bl[:N], self._bu[:N] = -self._U, self._U
        self._bl[N:], self._bu[N:] = -1.0, 1.0  # placeholders: set per call
        flag, _ = self._model.setup(
            EPS * np.eye(N), np.zeros(N), M, self._bu, self._bl, self._sense
        )
        if flag < 0:
            raise RuntimeError(f"saccade horizon {N}: DAQP set-up failed with exit flag {flag}")
        self._model.settings = {"primal_tol": PRIMAL_TOL}

    def feasible(self, psi0: float, r0: float, terminal: tuple[float, float, float, float]) -> bool:
        """Whether some inputs take the camera from ``(psi0, r0)`` into the terminal box
        ``(psi_lo, psi_hi, r_lo, r_hi)`` after ``N`` frames within every limit."""
        free = self._powers @ np.array([psi0, r0])  # (N, 2): the states with no input
        bl, bu = self._bl, self._bu
        plo, phi_hi, vlo, vhi = terminal
        if not _fill_bounds(
            free, bl, bu, self._U, self._R, self._amin, self._amax, self.du, self.servo,
            r0, plo, phi_hi, vlo, vhi,
        ):  # fmt: skip
            return False
        self._model.update(bupper=bu, blower=bl, sense=self._sense)
        _, _, flag, _ = self._model.solve()
        return bool(flag > 0)
