"""Solvers side by side on one law's recorded inputs: are their answers the reference's, and
how long does a call take, warm and with cold caches.

A contender is anything with the law contract ``law(p) -> (u, info)``: the explicit law, the
online laws on DAQP or on HiGHS through CasADi, HiGHS called directly, do-mpc. Its answers are
checked, call by call, against the reference's (HiGHS direct) on the same inputs: the same
feasibility, status and horizon; the optimal cost within :data:`COST_TOL` (relative, at least
absolute); and the first input inside the optimal set (equal to the reference's, or, where the
LP's optimiser is not unique, the LP with its first input fixed to the contender's reaches
the reference's cost). A contender that disagrees once is reported as disagreeing: its times
are printed, never counted as a win.

Times: *warm* calls follow each other on one contender (its caches, and a warm-started
solver's last answer, are as good as they get); *cold* calls are interleaved between every
contender and input, with a write through a scratch buffer larger than the L2 cache between
calls, as a call inside a control tick meets them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.problems import LPMatrices, ParametricLP

COST_TOL = 1e-6
INPUT_TOL = 1e-6  # relative to the input bound: closer than this is the same input
# The scratch buffer written between cold calls (bytes): beyond L1 and L2 of common CPUs.
SCRATCH_BYTES = 4 << 20

LawFn = Callable[[np.ndarray], tuple[float, LawInfo]]


@dataclass(frozen=True)
class LawLPs:
    """What the answers of one law are checked with: its LPs (one, or one per saccade
    horizon, index ``N - 1``), the index of the first input in each, and the box its
    parameter is clipped to first (the saccade's domain; None: not clipped)."""

    lps: tuple[ParametricLP, ...]
    u_index: tuple[int, ...]
    domain: tuple[np.ndarray, np.ndarray] | None = None
    matrices: tuple[LPMatrices, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "matrices", tuple(lp.matrices() for lp in self.lps))

    def lp_of(self, info: LawInfo) -> int:
        """The LP that answered (the saccade's horizon ``N`` is LP ``N - 1``)."""
        return 0 if len(self.lps) == 1 else int(info.horizon or 1) - 1


@dataclass(frozen=True)
class Contender:
    backend: str  # e.g. "explicit", "online-daqp", "highs-direct"
    law: LawFn
    max_calls: int | None = None  # a slow contender runs on the first inputs only


def fixed_input_cost(M: LPMatrices, p: np.ndarray, iu: int, u: float) -> float | None:
    """The LP's optimal cost at ``p`` with its first input fixed to ``u`` (None: infeasible)."""
    import scipy.optimize

    g = M.Gp @ p + M.g0
    fu, fl = np.isfinite(M.ubg), np.isfinite(M.lbg)
    A_ub = np.vstack([M.Gz[fu], -M.Gz[fl]])
    b_ub = np.concatenate([M.ubg[fu] - g[fu], -(M.lbg[fl] - g[fl])])
    bounds = [
        (lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
        for lo, hi in zip(M.lbx, M.ubx, strict=True)
    ]
    bounds[iu] = (u - 1e-9, u + 1e-9)
    res = scipy.optimize.linprog(M.c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    return None if res.status != 0 else float(res.fun + M.d @ p)


def disagreement(
    answer: tuple[float, LawInfo], ref: tuple[float, LawInfo], p: np.ndarray, lps: LawLPs
) -> str | None:
    """Why ``answer`` is not the reference's at ``p`` (None: it agrees)."""
    (u, info), (u_ref, info_ref) = answer, ref
    if info.feasible != info_ref.feasible:
        return f"feasible {info.feasible}, reference {info_ref.feasible}"
    if not info_ref.feasible:
        return None
    # the horizon tells the saccade's LPs apart (a pursuit law may leave it unset)
    horizon_differs = len(lps.lps) > 1 and info.horizon != info_ref.horizon
    if info.status is not info_ref.status or horizon_differs:
        got, want = (f"{i.status.value} N={i.horizon}" for i in (info, info_ref))
        return f"{got}, reference {want}"
    if info_ref.status is not LawStatus.OPTIMAL:
        return None if u == u_ref else f"input {u}, reference {u_ref}"
    scale = max(1.0, abs(info_ref.cost))
    if not abs(info.cost - info_ref.cost) <= COST_TOL * scale:
        return f"cost {info.cost:.9g}, reference {info_ref.cost:.9g}"
    k = lps.lp_of(info_ref)
    M, iu = lps.matrices[k], lps.u_index[k]
    if abs(u - u_ref) <= INPUT_TOL * M.ubx[iu]:
        return None
    q = p if lps.domain is None else np.clip(p, *lps.domain)
    fixed = fixed_input_cost(M, q, iu, u)
    if fixed is None or abs(fixed - info_ref.cost) > COST_TOL * scale:
        return (
            f"input {u:.9g} outside the optimal set (cost with it fixed {fixed}, "
            f"optimum {info_ref.cost:.9g})"
        )
    return None


def _quantiles_us(samples: Sequence[float]) -> dict[str, float]:
    a = np.asarray(samples) * 1e6
    return {
        "p50_us": round(float(np.percentile(a, 50)), 1),
        "p99_us": round(float(np.percentile(a, 99)), 1),
        "max_us": round(float(a.max()), 1),
    }


def _warm(law: LawFn, params: Sequence[np.ndarray], repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        for p in params:
            t0 = time.perf_counter()
            law(p)
            out.append(time.perf_counter() - t0)
    return out


def cold_times(
    contenders: Sequence[Contender], params: Sequence[np.ndarray]
) -> dict[str, list[float]]:
    """Each contender's calls interleaved with every other's, input by input, the scratch
    buffer written before each call."""
    scratch = np.zeros(SCRATCH_BYTES // 8)
    out: dict[str, list[float]] = {c.backend: [] for c in contenders}
    for i, p in enumerate(params):
        for c in contenders:
            if c.max_calls is not None and i >= c.max_calls:
                continue
            scratch += 1.0
            t0 = time.perf_counter()
            c.law(p)
            out[c.backend].append(time.perf_counter() - t0)
    return out


def compare(
    name: str,
    contenders: Sequence[Contender],
    reference: LawFn,
    lps: LawLPs,
    params: Sequence[np.ndarray],
    *,
    warm_repeat: Callable[[str], int] = lambda backend: 1,
) -> list[dict[str, Any]]:
    """One row per contender of law ``name``: calls, warm and cold p50/p99/max (us), whether
    it agrees with ``reference`` on every input, how many it did not, and the first reason."""
    ref = [reference(p) for p in params]
    cold = cold_times(contenders, params)
    rows = []
    for c in contenders:
        some = list(params) if c.max_calls is None else list(params)[: c.max_calls]
        reasons = [
            why
            for p, r in zip(some, ref, strict=False)
            if (why := disagreement(c.law(p), r, p, lps)) is not None
        ]
        warm = _quantiles_us(_warm(c.law, some, warm_repeat(c.backend)))
        row: dict[str, Any] = {"law": name, "backend": c.backend, "calls": len(some), **warm}
        row.update({f"cold_{k}": v for k, v in _quantiles_us(cold[c.backend]).items()})
        row["agrees"] = not reasons
        row["disagreements"] = len(reasons)
        if reasons:
            row["disagreement"] = reasons[0]
        rows.append(row)
    return rows


def ratios(rows: Sequence[dict[str, Any]], base: str = "explicit") -> list[dict[str, Any]]:
    """Every other backend's times over ``base``'s, law by law; None where the backend
    disagrees with the reference (its time is no win)."""
    keys = ("p50_us", "p99_us", "max_us", "cold_p50_us", "cold_p99_us", "cold_max_us")
    by_law: dict[str, dict[str, dict[str, Any]]] = {}
    for row in rows:
        by_law.setdefault(row["law"], {})[row["backend"]] = row
    out = []
    for law, backends in by_law.items():
        b = backends.get(base)
        if b is None:
            continue
        for backend, o in backends.items():
            if backend == base:
                continue
            entry: dict[str, Any] = {"law": law, "versus": backend, "agrees": o["agrees"]}
            for k in keys:
                ratio = round(o[k] / b[k], 1) if o["agrees"] and b[k] > 0 else None
                entry[k.replace("_us", "_ratio")] = ratio
            out.append(entry)
    return out
