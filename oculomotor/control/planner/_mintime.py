"""Minimum-time saccades over the whole range: one LP plan at onset, executed ballistically.

The explicit laws hold the minimum-time selection exactly on ``K_1 .. K_nmax``, the few frames
next to the target (their region counts grow steeply with ``N``). Beyond them a saccade is
planned once: the smallest ``N`` for which paper eq. 3 (the saccade LP with ``v_bar`` fixed,
every plant limit at every step, ``x_N in T_set``) is feasible, and that LP's optimal inputs.
With no model mismatch the planned inputs *are* the feedback law along the plan (the paper's
remark on ballistic saccades), and the plan enters ``K_nmax`` exactly ``n_max`` frames before
it lands, where the explicit laws take over.

The LP here is the one :func:`oculomotor.control.problems._saccade._saccade_lp` states (same limits,
same terminal box, same weighted norms), written per step with the camera state as variables
instead of eliminated: its rows stay short however long the horizon, which is what lets HiGHS
answer a 100-frame saccade in a fraction of a millisecond. ``tests/test_mintime.py`` checks
the two statements agree wherever both exist (``N <= n_max``).

Which ``N`` is the smallest: ``N`` enters the problem only through the terminal constraint, so
each horizon is its own LP (kept in its own HiGHS instance and warm-started). The search
starts from a lower bound that no LP can beat (the farthest the axis can move in ``k`` frames
at full acceleration, rate limits included, range limits ignored), steps up a frame at a time
while the LP is infeasible and close to the bound, then doubles, then bisects between the last
infeasible and the first feasible horizon. Feasibility is monotone in ``N`` wherever the
target stays in the range (a landed state can be held one more frame); where a moving target
leaves the range the search stops at the last frame the target is inside it, so a short window
of reachability before the target leaves is not jumped over.

A state from which no horizon up to :attr:`MinTimePlanner.n_cap` lands is *unreachable*: the
target outruns the unit, or leaves its range before the unit can get there.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import highspy
import numba
import numpy as np
import scipy.sparse

from oculomotor.control.law import LawInfo, LawStatus, StatefulLaw
from oculomotor.control.planner._feasible import CondensedHorizon
from oculomotor.control.problems._daqp import daqp_available
from oculomotor.control.tuning import SaccadeTuning
from oculomotor.models.plant import AxisKind, TrackingModel
from oculomotor.progress import announce_compiles

announce_compiles()  # one line on stderr when a kernel below is compiled, not loaded

INF = math.inf
# A planned state matches the state the law is asked about when every component agrees to this
# (radians, rad/s, rad/s^2): float round-off of the same arithmetic, not a model mismatch.
MATCH_TOL = 1e-7
# Plans kept per law (the eyes and axes that share a law each hold one).
KEPT_PLANS = 6


def horizon_cap(model: TrackingModel) -> int:
    """The longest saccade (frames) the planner looks for: crossing the whole range from rest
    to rest at the unit's limits, half as long again for a moving target, plus 10 frames."""
    ax = model.axis
    span = ax.angle_max_rad - ax.angle_min_rad
    lag = 3.0 * ax.time_constant_s if ax.kind is AxisKind.VELOCITY_SERVO else 0.0
    t = span / ax.max_rate_rad_s + ax.max_rate_rad_s / ax.max_accel_rad_s2 + lag
    return math.ceil(1.5 * t / model.period_s) + 10


@dataclass(frozen=True)
class SaccadePlan:
    """A minimum-time saccade from ``x[0]``: inputs ``u`` : (N,), predicted parameters ``x`` :
    (N + 1, 5) as ``[psi, psi_dot, e, e_dot, v_bar]`` (``x[N]`` lies in ``T_set``)."""

    horizon: int
    u: np.ndarray
    x: np.ndarray
    lp_solves: int
    plan_time_s: float
    catch_up: bool = False  # lands on the target at the unit's rate, not in T_set
    next_index: list[int] = field(default_factory=lambda: [0], compare=False, repr=False)
    # the states as tuples of floats: matched every frame, where numpy's per-call overhead
    # would be most of the cost
    rows: list[tuple[float, ...]] = field(default_factory=list, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not self.rows:
            self.rows.extend(tuple(r) for r in self.x.tolist())

    def index_of(self, p: Sequence[float]) -> int | None:
        """The step ``k`` (0..N) whose predicted state is ``p`` (the next expected first)."""
        k0 = self.next_index[0]
        rows = self.rows
        for k in (k0, k0 - 1):
            if 0 <= k <= self.horizon and _close(rows[k], p):
                return k
        return None


def _close(a: Sequence[float], b: Sequence[float]) -> bool:
    # a loop, not all() over a generator: a saccade's every frame asks it of each kept plan
    if len(a) != len(b):
        raise ValueError(f"expected states of one length, got {len(a)} and {len(b)}")
    for x, y in zip(a, b):  # noqa: B905, SIM110  (lengths checked above)
        if not abs(x - y) <= MATCH_TOL * (1.0 + abs(y)):
            return False
    return True


class _HorizonLP:
    """The saccade LP of one horizon ``N`` in one HiGHS instance; only bounds (and, for the
    plan, costs) change per call, so each solve starts from the last one's basis.

    Columns per step ``j``: ``u_j``, ``psi_{j+1}``, ``r_{j+1}``. Rows per step: the two
    dynamics equalities and, for a servo, the input step ``|u_j - r_j| <= du``. Limits on the
    input, rate and angle are column bounds, and so is the terminal box.
    """

    def __init__(self, planner: MinTimePlanner, N: int):
        self.N = N
        a00, a01, a10, a11, b0, b1 = planner.cam
        ax = planner.axis
        servo = ax.kind is AxisKind.VELOCITY_SERVO
        j = np.arange(N)
        iu, ip, ir = 3 * j, 3 * j + 1, 3 * j + 2
        rps = 3 if servo else 2
        r1, r2, r3 = rps * j, rps * j + 1, rps * j + 2
        later = j[1:]
        ri = [r1, r1, r2, r2, r1[1:], r1[1:], r2[1:], r2[1:]]
        ci = [ip, iu, ir, iu, ip[:-1], ir[:-1], ip[:-1], ir[:-1]]
        vals = [
            np.ones(N), np.full(N, -b0), np.ones(N), np.full(N, -b1),
            np.full(later.size, -a00), np.full(later.size, -a01),
            np.full(later.size, -a10), np.full(later.size, -a11),
        ]  # fmt: skip
        m = rps * N
        rlo = np.zeros(m)
        rhi = np.zeros(m)
        if servo:
            ri += [r3, r3[1:]]
            ci += [iu, ir[:-1]]
            vals += [np.ones(N), -np.ones(later.size)]
            rlo[r3], rhi[r3] = -planner.du, planner.du
        ncol = 3 * N
        lo = np.empty(ncol)
        hi = np.empty(ncol)
        lo[iu], hi[iu] = -ax.input_bound, ax.input_bound
        lo[ip], hi[ip] = ax.angle_min_rad, ax.angle_max_rad
        lo[ir], hi[ir] = -ax.max_rate_rad_s, ax.max_rate_rad_s
        c = np.zeros(ncol)
        mat = scipy.sparse.csr_matrix(
            (np.concatenate(vals), (np.concatenate(ri), np.concatenate(ci))), shape=(m, ncol)
        )
        self.servo = servo
        self.lo, self.hi = lo, hi
        h = highspy._core._Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")
        h.passModel(
            ncol, m, mat.nnz, 2, 1, 0.0, c, lo, hi, rlo, rhi,
            mat.indptr.astype(np.int32), mat.indices.astype(np.int32), mat.data,
            np.zeros(ncol, dtype=np.int32),
        )  # fmt: skip
        self.h = h
        self._cols = np.array([3 * N - 2, 3 * N - 1], dtype=np.int32)
        self._first = np.array([0, 1, 2] if servo else [0, 1], dtype=np.int32)
        self._psi = ip.astype(np.int32)
        self._lo_psi, self._hi_psi = lo[ip], hi[ip]  # the range's angle bounds (copies)
        # a plan's solve sets every angle's bounds and the last rate's in one call, from
        # these buffers (HiGHS copies what it is given); no bound of its own: +-inf
        self._bound_cols = np.append(ip, 3 * N - 1).astype(np.int32)
        self._bound_lo, self._bound_hi = np.empty(N + 1), np.empty(N + 1)
        self.unbounded = (np.full(N, -INF), np.full(N, INF))
        self._zeros = np.zeros(N)
        self._tight = False  # angle bounds other than the range's are set on the model

    def reset(self) -> None:
        """Forget the last solve (its basis and solution): the next solve is a fresh
        instance's (the per-call bounds and costs are set by every solve; tighter angle
        bounds left by the last one are put back)."""
        if self._tight:
            psi = self._psi
            self.h.changeColsBounds(self.N, psi, self.lo[psi], self.hi[psi])
            self._tight = False
        self.h.clearSolver()

    def solve(
        self,
        psi0: float,
        r0: float,
        terminal: tuple[float, float, float, float],
        planner: MinTimePlanner,
        *,
        psi_bounds: tuple[np.ndarray, np.ndarray] | None = None,
        cost: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """Solve from the camera state ``(psi0, r0)`` into the terminal box ``(psi_lo, psi_hi,
        r_lo, r_hi)``. ``psi_bounds``: tighter angle bounds for steps ``1..N`` ((N,) each);
        ``cost``: a cost on those angles ((N,)), else none (a feasibility problem). Returns the
        columns, or None when infeasible."""
        a00, a01, a10, a11, _, _ = planner.cam
        h = self.h
        d1, d2 = a00 * psi0 + a01 * r0, a10 * psi0 + a11 * r0
        if self.servo:
            lo1 = np.array([d1, d2, r0 - planner.du])
            hi1 = np.array([d1, d2, r0 + planner.du])
        else:
            lo1 = hi1 = np.array([d1, d2])
        h.changeRowsBounds(len(lo1), self._first, lo1, hi1)  # type: ignore[attr-defined]
        plo, phi, vlo, vhi = terminal
        if psi_bounds is not None or self._tight:
            pb = self.unbounded if psi_bounds is None else psi_bounds
            lo, hi = self._bound_lo, self._bound_hi
            if not _angle_bounds(self._lo_psi, self._hi_psi, pb[0], pb[1], terminal, lo, hi):
                self._tight = True
                return None
            h.changeColsBounds(self.N + 1, self._bound_cols, lo, hi)
            self._tight = psi_bounds is not None
        else:
            h.changeColsBounds(2, self._cols, np.array([plo, vlo]), np.array([phi, vhi]))
        if cost is not None:
            h.changeColsCost(self.N, self._psi, cost)
        h.run()
        ok = h.getModelStatus() == highspy.HighsModelStatus.kOptimal
        z = np.asarray(h.getSolution().col_value, dtype=float) if ok else None
        if cost is not None:
            h.changeColsCost(self.N, self._psi, self._zeros)
        return z


@numba.njit(cache=True, nogil=True)
def _angle_bounds(lo_psi, hi_psi, pb_lo, pb_hi, terminal, lo, hi):
    """A plan's column bounds into ``lo``/``hi`` (N + 1,): each step's angle within the range
    and ``pb_lo``/``pb_hi`` (``np.maximum``/``np.minimum``: the first argument on a tie), the
    last angle also within the terminal box ``(psi_lo, psi_hi, r_lo, r_hi)`` (as Python's
    ``max``/``min``), then the last rate's box. False when an angle's bounds are empty. One
    compiled pass for what were five NumPy calls and a second bound call into HiGHS."""
    N = lo_psi.shape[0]
    for j in range(N):
        a, b = lo_psi[j], pb_lo[j]
        lo[j] = a if a >= b else b
        c, d = hi_psi[j], pb_hi[j]
        hi[j] = c if c <= d else d
    plo, phi, vlo, vhi = terminal
    if plo > lo[N - 1]:
        lo[N - 1] = plo
    if phi < hi[N - 1]:
        hi[N - 1] = phi
    for j in range(N):
        if lo[j] > hi[j]:
            return False
    lo[N], hi[N] = vlo, vhi
    return True


@numba.njit(cache=True, nogil=True)
def _reach(psi0, r0, n, a00, a01, a10, a11, b0, b1, U, R, du, servo):
    out_lo = np.empty(n + 1)
    out_hi = np.empty(n + 1)
    for s in range(2):
        sign = -1.0 if s == 0 else 1.0
        psi, r = psi0, r0
        out = out_lo if s == 0 else out_hi
        out[0] = psi
        for k in range(1, n + 1):
            if servo:
                u = min(max(sign * U, r - du), r + du)
            elif sign > 0:  # the largest input that keeps the rate bound
                u = min(U, (R - r) / b1)
            else:
                u = max(-U, (-R - r) / b1)
            psi, r = a00 * psi + a01 * r + b0 * u, a10 * psi + a11 * r + b1 * u
            r = min(max(r, -R), R)
            out[k] = psi
    return out_lo, out_hi


@numba.njit(cache=True, nogil=True)
def _candidates(
    targets, psi0, r0, a00, a01, a10, a11, b0, b1, U, R, du, servo, amin, amax, w, ew, rb
):  # fmt: skip
    """``(boxes, stretches)``: the landing box ``(psi_lo, psi_hi, r_lo, r_hi)`` on each target
    row (as :meth:`MinTimePlanner.terminal_boxes` with the camera-rate bound ``rb``), and
    the runs ``(first, last)`` of frames ``k >= 1`` at which landing is not excluded: a
    non-empty box, and the target's angle within ``w`` of where the axis can get in ``k``
    frames (as :func:`_reach`). The same operations on the same floats as the NumPy calls
    they replace (``np.maximum``/``np.minimum`` keep their first argument on a tie); as those
    ~25 calls they were a third of a plan's search."""
    n = targets.shape[0]
    lo_reach, hi_reach = _reach(psi0, r0, n - 1, a00, a01, a10, a11, b0, b1, U, R, du, servo)
    boxes = np.empty((n, 4))
    runs = np.empty((n, 2), dtype=np.int64)
    m = 0
    open_run = False
    for k in range(n):
        t, s = targets[k, 0], targets[k, 1]
        v = t - w
        plo = amin if amin >= v else v
        v = t + w
        phi = amax if amax <= v else v
        v = s - ew
        vlo = -rb if -rb >= v else v
        v = s + ew
        vhi = rb if rb <= v else v
        boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3] = plo, phi, vlo, vhi
        ok = k > 0 and plo <= phi and vlo <= vhi and lo_reach[k] <= t + w and hi_reach[k] >= t - w
        if ok and not open_run:
            runs[m, 0] = k
            open_run = True
        elif not ok and open_run:
            runs[m, 1] = k - 1
            m += 1
            open_run = False
    if open_run:
        runs[m, 1] = n - 1
        m += 1
    return boxes, runs[:m]


class MinTimePlanner:
    """The smallest-``N`` saccade LP of one axis, for any ``N`` up to :attr:`n_cap`."""

    def __init__(self, model: TrackingModel, tuning: SaccadeTuning, n_cap: int | None = None):
        self.model = model
        self.axis = model.axis
        self.tuning = tuning
        self.n_cap = horizon_cap(model) if n_cap is None else int(n_cap)
        A, B, E = model.A, model.B, model.E
        self.cam = (
            float(A[0, 0]),
            float(A[0, 1]),
            float(A[1, 0]),
            float(A[1, 1]),
            float(B[0]),
            float(B[1]),
        )
        # the target (angle t = psi + e, rate s = psi_dot + e_dot) evolves on its own
        T = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]])
        self.Mt = (T @ A)[:, 2:4]
        self.et = T @ E
        ax = self.axis
        self.du = ax.servo_input_step(model.period_s) if ax.kind is AxisKind.VELOCITY_SERVO else INF
        # target powers: [t_k, s_k] = Tp[k] @ [t_0, s_0] + Te[k] * v_bar
        Tp = np.empty((self.n_cap + 1, 2, 2))
        Te = np.empty((self.n_cap + 1, 2))
        Tp[0], Te[0] = np.eye(2), 0.0
        for k in range(1, self.n_cap + 1):
            Tp[k] = self.Mt @ Tp[k - 1]
            Te[k] = self.Mt @ Te[k - 1] + self.et
        self._Tp, self._Te = Tp, Te
        self._lps: dict[int, _HorizonLP] = {}
        # the search's feasibility questions go to DAQP where installed (see _feasible)
        self._condensed: dict[int, CondensedHorizon] | None = {} if daqp_available() else None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_lps"] = {}  # HiGHS instances are rebuilt where used
        if state["_condensed"] is not None:
            state["_condensed"] = {}  # and DAQP's
        return state

    def reset(self) -> None:
        """Forget every solver's history (warm starts): the next answers are those of a
        fresh planner. The HiGHS instances are kept (a run does not build them again, which
        cost most of a plan's time in a run's first saccades), their solver state cleared."""
        for lp in self._lps.values():
            lp.reset()

    def prepare(self) -> None:
        """Build every horizon's solvers now (HiGHS, and DAQP's where installed): a run
        otherwise builds them at the first saccade of each length, 1-3 ms each, inside a
        frame. A fresh solver's answers are the same either way."""
        for N in range(1, self.n_cap + 1):
            self._lp(N)
            if self._condensed is not None:
                self._condensed_lp(N)

    # ------------------------------------------------------------------ pieces
    def targets(self, p: np.ndarray, n: int) -> np.ndarray:
        """Predicted target ``[angle, rate]`` for steps ``0..n`` : (n + 1, 2)."""
        ts = np.array([p[0] + p[2], p[1] + p[3]])
        return self._Tp[: n + 1] @ ts + self._Te[: n + 1] * p[4]

    def reach(self, psi0: float, r0: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The least and greatest camera angle after ``k = 0..n`` frames at full input (rate
        limits kept, range limits ignored): no input sequence gets outside. (n + 1,) each."""
        ax = self.axis
        return _reach(
            psi0, r0, n, *self.cam, ax.input_bound, ax.max_rate_rad_s, self.du,
            ax.kind is AxisKind.VELOCITY_SERVO,
        )  # fmt: skip

    def terminal_boxes(self, targets: np.ndarray, catch_up: bool = False) -> np.ndarray:
        """The camera's landing box ``(psi_lo, psi_hi, r_lo, r_hi)`` on each target row
        ``(angle, rate)`` : (n, 2) -> (n, 4), empty boxes kept (lower above upper): ``T_set``,
        or with ``catch_up`` the same box without ``T_set``'s bound on the camera rate (only
        the unit's own)."""
        ax, tu = self.axis, self.tuning
        rb = ax.max_rate_rad_s if catch_up else min(ax.max_rate_rad_s, tu.landing_rate_rad_s)
        out = np.empty((targets.shape[0], 4))
        out[:, 0] = np.maximum(ax.angle_min_rad, targets[:, 0] - tu.landing_window_rad)
        out[:, 1] = np.minimum(ax.angle_max_rad, targets[:, 0] + tu.landing_window_rad)
        out[:, 2] = np.maximum(-rb, targets[:, 1] - tu.landing_error_rate_rad_s)
        out[:, 3] = np.minimum(rb, targets[:, 1] + tu.landing_error_rate_rad_s)
        return out

    def _lp(self, N: int) -> _HorizonLP:
        lp = self._lps.get(N)
        if lp is None:
            lp = self._lps[N] = _HorizonLP(self, N)
        return lp

    def _condensed_lp(self, N: int) -> CondensedHorizon:
        assert self._condensed is not None
        lp = self._condensed.get(N)
        if lp is None:
            servo = self.axis.kind is AxisKind.VELOCITY_SERVO
            lp = self._condensed[N] = CondensedHorizon(self.cam, self.axis, self.du, servo, N)
        return lp

    def _state(self, p: np.ndarray) -> tuple[float, float]:
        ax = self.axis
        psi = min(max(float(p[0]), ax.angle_min_rad), ax.angle_max_rad)
        r = min(max(float(p[1]), -ax.max_rate_rad_s), ax.max_rate_rad_s)
        return psi, r

    @staticmethod
    def _box(row: np.ndarray) -> tuple[float, float, float, float]:
        return float(row[0]), float(row[1]), float(row[2]), float(row[3])

    def feasible(self, p: np.ndarray, N: int) -> bool:
        """Whether the saccade LP of horizon ``N`` (1..n_cap) is feasible at ``p`` (5,)."""
        p = np.asarray(p, dtype=float)
        if not 1 <= N <= self.n_cap:
            raise ValueError(f"expected a horizon in 1..{self.n_cap}, got {N}")
        row = self.terminal_boxes(self.targets(p, N)[N : N + 1])[0]
        if row[0] > row[1] or row[2] > row[3]:
            return False
        psi0, r0 = self._state(p)
        return self._lp(N).solve(psi0, r0, self._box(row), self) is not None

    # ------------------------------------------------------------------ the search
    def minimum_horizon(self, p: np.ndarray, catch_up: bool = False) -> tuple[int | None, int]:
        """``(N, lp_solves)``: the smallest horizon whose LP is feasible at ``p`` (5,) (None:
        none up to ``n_cap``), landing in ``T_set`` or, with ``catch_up``, in the box
        without ``T_set``'s camera-rate bound."""
        p = np.asarray(p, dtype=float)
        if p.shape != (5,) or not np.all(np.isfinite(p)):
            return None, 0
        n = self.n_cap
        targets = self.targets(p, n)
        psi0, r0 = self._state(p)
        ax, tu = self.axis, self.tuning
        rb = ax.max_rate_rad_s if catch_up else min(ax.max_rate_rad_s, tu.landing_rate_rad_s)
        # frames at which landing is not excluded by the terminal box or by how far the axis
        # can get: only these need an LP (terminal_boxes and reach, in one compiled pass)
        boxes, stretches = _candidates(
            targets, psi0, r0, *self.cam, ax.input_bound, ax.max_rate_rad_s, self.du,
            ax.kind is AxisKind.VELOCITY_SERVO, ax.angle_min_rad, ax.angle_max_rad,
            tu.landing_window_rad, tu.landing_error_rate_rad_s, rb,
        )  # fmt: skip
        solves = 0

        def feas(k: int) -> bool:
            nonlocal solves
            solves += 1
            if self._condensed is not None:
                return self._condensed_lp(k).feasible(psi0, r0, self._box(boxes[k]))
            return self._lp(k).solve(psi0, r0, self._box(boxes[k]), self) is not None

        # Search each stretch of possible frames in order: a frame at a time for the first
        # three, then doubling, then bisection between the last infeasible and the first
        # feasible frame (feasibility is monotone inside a stretch, see the module text).
        for first, last in stretches.tolist():
            bad, good = first - 1, None
            k, step = first, 1
            while True:
                if feas(k):
                    good = k
                    break
                bad = k
                if k == last:
                    break
                k = min(last, k + step)
                if k - first >= 3:
                    step *= 2
            if good is None:
                continue
            while good - bad > 1:
                mid = (good + bad) // 2
                if feas(mid):
                    good = mid
                else:
                    bad = mid
            return good, solves
        return None, solves

    def plan(self, p: np.ndarray) -> SaccadePlan | None:
        """The minimum-time plan from ``p`` (5,) into ``T_set``; where no horizon up to
        ``n_cap`` reaches ``T_set`` (the target moves faster than ``T_set``'s camera-rate
        bound allows), the minimum-time *catch-up*: the same landing on the target's angle and
        rate at any rate the unit has. None when neither lands (or ``p`` is not finite)."""
        t0 = time.perf_counter()
        p = np.asarray(p, dtype=float)
        catch_up = False
        N, solves = self.minimum_horizon(p)
        if N is None:
            catch_up = True
            N, more = self.minimum_horizon(p, catch_up=True)
            solves += more
        if N is None:
            return None
        targets = self.targets(p, N)
        box = self._box(self.terminal_boxes(targets[N : N + 1], catch_up)[0])
        psi0, r0 = self._state(p)
        lp = self._lp(N)
        # Among the minimum-time trajectories, the one that closes the error fastest without
        # ever passing the target; failing that, passing it by at most the landing window;
        # failing that (the target itself crosses the camera's path), any of them.
        side = 1.0 if targets[0, 0] - psi0 >= 0.0 else -1.0
        w = self.tuning.landing_window_rad
        t = targets[1:, 0]
        z = None
        free_lo, free_hi = lp.unbounded
        for margin in (0.0, w):
            bounds = (t - margin, free_hi) if side < 0 else (free_lo, t + margin)
            z = lp.solve(psi0, r0, box, self, psi_bounds=bounds, cost=np.full(N, -side))
            solves += 1
            if z is not None:
                break
        if z is None:
            z = lp.solve(psi0, r0, box, self)
            solves += 1
            if z is None:  # round-off at the edge of feasibility
                return None
        u, x = self._rollout(p, psi0, r0, z[0 : 3 * N : 3], targets)
        return SaccadePlan(N, u, x, solves, time.perf_counter() - t0, catch_up)

    def _rollout(
        self, p: np.ndarray, psi0: float, r0: float, u_lp: np.ndarray, targets: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The planned inputs, each clipped to the unit's exact limits, and the states they
        give under the model (so the plant, which clips the same way, follows the plan to
        round-off rather than to the LP's tolerance)."""
        a00, a01, a10, a11, b0, b1 = self.cam
        ax = self.axis
        U, R, du = ax.input_bound, ax.max_rate_rad_s, self.du
        N = u_lp.size
        integrator = ax.kind is AxisKind.DOUBLE_INTEGRATOR
        # on Python floats, then into the arrays at once (an array's item access costs more
        # than the arithmetic)
        us: list[float] = []
        psis, rs = [psi0], [r0]
        psi, r = psi0, r0
        for uk in u_lp.tolist():
            uk = min(max(uk, -U), U)
            uk = min(max(uk, r - du), r + du)
            if integrator:
                uk = min(max(uk, (-R - r) / b1), (R - r) / b1)
            us.append(uk)
            psi, r = a00 * psi + a01 * r + b0 * uk, a10 * psi + a11 * r + b1 * uk
            psis.append(psi)
            rs.append(r)
        u = np.array(us, dtype=float)
        x = np.empty((N + 1, 5))
        x[:, 0] = psis
        x[:, 1] = rs
        x[:, 2] = targets[: N + 1, 0] - x[:, 0]
        x[:, 3] = targets[: N + 1, 1] - x[:, 1]
        x[:, 4] = p[4]
        return u, x


class PlannedSaccadeLaw(StatefulLaw):
    """The minimum-time saccade over the whole range: ``law(p)`` with ``p = [x, v_bar]``.

    Inside the near laws' sets ``K_1..K_nmax`` (explicit or online; only asked inside their
    domain, where they are exact) and when landed, their answer; beyond them the input of a
    minimum-time plan through ``p``: the plan the state is on (kept from an earlier call),
    else a new one (:attr:`last_plan_time_s` says what that cost). ``info.horizon`` is the
    number of frames left to landing. A state from which no landing is possible answers
    :attr:`LawStatus.INFEASIBLE` (u = 0): the eye refuses such a saccade at its onset.
    """

    n_params = 5

    def __init__(self, near: Any, planner: MinTimePlanner):
        self.near = near
        self.planner = planner
        lo, hi = near.domain
        self._lo = np.asarray(lo, dtype=float)
        self._hi = np.asarray(hi, dtype=float)
        self._lo_t = tuple(self._lo.tolist())
        self._hi_t = tuple(self._hi.tolist())
        self._n_max = planner.tuning.n_max
        self._plans: list[SaccadePlan] = []
        self.plans_made = 0
        self.plan_times_s: list[float] = []
        self.unreachable = 0

    @property
    def domain(self) -> tuple[np.ndarray, np.ndarray]:
        return self._lo, self._hi

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_plans"] = []
        return state

    def reset(self) -> None:
        """Forget the kept plans, the planner's solver history and the near laws' (warm
        starts of an online law; a run starts afresh)."""
        self._plans.clear()
        self.planner.reset()
        near_reset = getattr(self.near, "reset", None)
        if near_reset is not None:
            near_reset()

    def warm(self) -> None:
        """Pay now what a run's first saccades would pay inside their frames: every
        horizon's solvers built, and the compiled kernels loaded from numba's cache by a
        strict plan, a catch-up plan, a horizon search and a near-law call. Then reset, the
        counters as they were: the next run is the same as without the warm-up."""
        counts = (self.plans_made, list(self.plan_times_s), self.unreachable)
        self.planner.prepare()
        ax, tu = self.planner.axis, self.planner.tuning
        far = 0.5 * min(ax.angle_max_rad, -ax.angle_min_rad)  # beyond K_nmax, within range
        fast = min(2.0 * tu.landing_rate_rad_s, 0.5 * ax.max_rate_rad_s)  # a catch-up's rate
        mid = 0.5 * (self._lo + self._hi)
        near = mid.copy()
        near[2] += 0.5 * tu.landing_window_rad + 0.25 * (self._hi[2] - mid[2])
        for p in ([0.0, 0.0, far, 0.0, 0.0], [0.0, 0.0, far, fast, 0.0], near):
            self(np.asarray(p, dtype=float))
            self.horizon_at(np.asarray(p, dtype=float))
        self.reset()
        self.plans_made, self.plan_times_s, self.unreachable = counts[0], counts[1], counts[2]

    @property
    def last_plan_time_s(self) -> float:
        return self.plan_times_s[-1] if self.plan_times_s else 0.0

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        q = p.tolist() if isinstance(p, np.ndarray) else [float(v) for v in p]
        # On a kept plan more than n_max frames from landing, the state is outside K_nmax
        # (its minimum time is the frames left): the plan answers, the near laws are not asked.
        matched = self._match(q)
        if matched is not None:
            plan, k = matched
            left = plan.horizon - k
            if left > self._n_max and (not plan.catch_up or k + self._n_max <= self.planner.n_cap):
                plan.next_index[0] = k + 1
                return float(plan.u[k]), LawInfo(LawStatus.OPTIMAL, left, 0.0)
        if self._in_domain(q):
            u, info = self.near(p)
            status = info.status
            if status is LawStatus.OPTIMAL or status is LawStatus.LANDED:
                return u, info
        elif self._landed(q):
            return 0.0, LawInfo(LawStatus.LANDED, 0, 0.0)
        if matched is not None:
            plan, k = matched
            if k == plan.horizon:  # the end of a catch-up (T_set's ends answer above)
                return 0.0, LawInfo(LawStatus.LANDED, 0, 0.0)
            plan.next_index[0] = k + 1
            return float(plan.u[k]), LawInfo(LawStatus.OPTIMAL, plan.horizon - k, 0.0)
        p = np.asarray(p, dtype=float)
        new = self.planner.plan(p)
        if new is None:
            self.unreachable += 1
            return 0.0, LawInfo(LawStatus.INFEASIBLE, None, INF)
        self.plans_made += 1
        if len(self.plan_times_s) < 100_000:
            self.plan_times_s.append(new.plan_time_s)
        new.next_index[0] = 1
        self._plans.insert(0, new)
        del self._plans[KEPT_PLANS:]
        return float(new.u[0]), LawInfo(LawStatus.OPTIMAL, new.horizon, 0.0)

    def _in_domain(self, q: Sequence[float]) -> bool:
        """Whether ``q`` is inside the near laws' domain (a loop: asked on every frame)."""
        for lo, v, hi in zip(self._lo_t, q, self._hi_t, strict=True):  # noqa: SIM110
            if not lo <= v <= hi:
                return False
        return True

    def _landed(self, q: Sequence[float]) -> bool:
        tu = self.planner.tuning
        return (
            abs(q[1]) <= tu.landing_rate_rad_s
            and abs(q[2]) <= tu.landing_window_rad
            and abs(q[3]) <= tu.landing_error_rate_rad_s
        )

    def _match(self, p: Sequence[float]) -> tuple[SaccadePlan, int] | None:
        """The kept plan and step whose predicted state is ``p`` (a strict plan's last state
        is in ``T_set``, which the near laws answer: not matched)."""
        for plan in self._plans:
            k = plan.index_of(p)
            if k is not None and (k < plan.horizon or plan.catch_up):
                return plan, k
        return None

    def horizon_at(self, p: np.ndarray) -> int | None:
        """The minimum number of frames to landing from ``p`` (0 landed, None unreachable)."""
        p = np.asarray(p, dtype=float)
        if self._landed(p.tolist()):
            return 0
        near = getattr(self.near, "horizon_at", None)
        if near is not None and bool(np.all(p >= self._lo)) and bool(np.all(p <= self._hi)):
            n = near(p)
            if n is not None:
                return int(n)
        return self.planner.minimum_horizon(p)[0]
