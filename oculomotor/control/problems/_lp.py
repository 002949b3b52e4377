"""Parametric linear programs built with CasADi, and their online solver.

A problem is held symbolically, ``min_z c(p)' z  s.t.  lbg <= g(z, p) <= ubg, lbx <= z <= ubx``
with ``g`` affine in ``(z, p)``. The same symbolic object feeds the online solver (CasADi's conic
interface with HiGHS, matrices baked into one ``casadi.Function``) and, through
:meth:`ParametricLP.matrices`, any offline (multi-parametric) treatment: there is one copy of
each formulation, the CasADi one.
"""

from __future__ import annotations

import enum
import hashlib
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

import casadi as ca
import numpy as np

from oculomotor.errors import ControllerBuildError

log = logging.getLogger(__name__)

HIGHS_OPTS: dict[str, Any] = {
    "highs": {"output_flag": False, "log_to_console": False},
    "error_on_fail": False,
}


class SolveStatus(enum.Enum):
    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


@dataclass(frozen=True)
class LPMatrices:
    """Numeric data of ``min c'z + d'p s.t. lbg <= Gz z + Gp p + g0 <= ubg, lbx <= z <= ubx``.

    c : (nz,), d : (np,), Gz : (ng, nz), Gp : (ng, np), g0, lbg, ubg : (ng,), lbx, ubx : (nz,).
    """

    c: np.ndarray
    d: np.ndarray
    Gz: np.ndarray
    Gp: np.ndarray
    g0: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray

    def digest(self) -> str:
        h = hashlib.sha256()
        for name in ("c", "d", "Gz", "Gp", "g0", "lbg", "ubg", "lbx", "ubx"):
            h.update(name.encode())
            h.update(np.ascontiguousarray(getattr(self, name), dtype=np.float64).tobytes())
        return h.hexdigest()


class LPSolution(NamedTuple):
    """One solve's answer (a named tuple: made at every online call, where a frozen
    dataclass's construction costs a few times more)."""

    status: SolveStatus
    z: np.ndarray
    cost: float
    raw_status: str


@dataclass
class ParametricLP:
    """A parametric LP held as CasADi SX expressions.

    z : (nz,) decision symbols, p : (np,) parameter symbols, f : scalar linear objective,
    g : (ng,) affine constraint expressions.
    """

    name: str
    z: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    lbg: np.ndarray
    ubg: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    labels: dict[str, slice] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.lbg = np.asarray(self.lbg, dtype=float).ravel()
        self.ubg = np.asarray(self.ubg, dtype=float).ravel()
        self.lbx = np.asarray(self.lbx, dtype=float).ravel()
        self.ubx = np.asarray(self.ubx, dtype=float).ravel()
        ng, nz = self.g.shape[0], self.z.shape[0]
        if self.lbg.shape != (ng,) or self.ubg.shape != (ng,):
            raise ControllerBuildError(
                f"{self.name}: constraint bounds must have shape ({ng},), "
                f"got {self.lbg.shape} and {self.ubg.shape}"
            )
        if self.lbx.shape != (nz,) or self.ubx.shape != (nz,):
            raise ControllerBuildError(
                f"{self.name}: variable bounds must have shape ({nz},), "
                f"got {self.lbx.shape} and {self.ubx.shape}"
            )
        both = ca.vertcat(self.z, self.p)
        for what, expr in (("objective", self.f), ("constraints", self.g)):
            if ca.depends_on(ca.jacobian(expr, both), both):
                raise ControllerBuildError(f"{self.name}: {what} are not affine in (z, p)")

    @property
    def nz(self) -> int:
        return int(self.z.shape[0])

    @property
    def np_(self) -> int:
        return int(self.p.shape[0])

    def matrices(self) -> LPMatrices:
        """Extract the affine data from the CasADi expressions (no second copy of the model)."""
        zero_z = ca.DM.zeros(self.nz)
        zero_p = ca.DM.zeros(self.np_)
        fun = ca.Function(
            "affine_parts",
            [self.z, self.p],
            [
                ca.jacobian(self.f, self.z),
                ca.jacobian(self.f, self.p),
                ca.jacobian(self.g, self.z),
                ca.jacobian(self.g, self.p),
                self.g,
            ],
        )
        c, d, Gz, Gp, g0 = fun(zero_z, zero_p)
        return LPMatrices(
            c=np.asarray(ca.densify(c)).ravel(),
            d=np.asarray(ca.densify(d)).ravel(),
            Gz=np.asarray(ca.densify(Gz)),
            Gp=np.asarray(ca.densify(Gp)),
            g0=np.asarray(ca.densify(g0)).ravel(),
            lbg=self.lbg.copy(),
            ubg=self.ubg.copy(),
            lbx=self.lbx.copy(),
            ubx=self.ubx.copy(),
        )


class LPSolver(Protocol):
    """What the online laws ask of an LP solver: ``solve(p)`` with a status, never raising
    on numbers (:class:`OnlineLP` with HiGHS, :class:`~oculomotor.control.problems.DaqpLP`)."""

    lp: ParametricLP

    def solve(self, p: np.ndarray) -> LPSolution: ...


def reset_solvers(solvers: Iterable[Any]) -> None:
    """Call ``reset()`` on each solver that has one (a warm-started solver forgets its last
    answer; :class:`OnlineLP` keeps none)."""
    for s in solvers:
        reset = getattr(s, "reset", None)
        if reset is not None:
            reset()


# How a law makes the solver of each of its LPs (a class such as OnlineLP or DaqpLP).
LPSolverFactory = Callable[[ParametricLP], LPSolver]


class OnlineLP:
    """The LP solved at each call by HiGHS through CasADi's conic interface.

    Solver failures and infeasibility are returned as a status, never raised.
    """

    def __init__(self, lp: ParametricLP, *, tol: float = 1e-7):
        self.lp = lp
        self.tol = tol
        self._solver = ca.qpsol(
            f"{lp.name}_highs", "highs", {"x": lp.z, "p": lp.p, "f": lp.f, "g": lp.g}, HIGHS_OPTS
        )
        # Rows that depend on the parameter only: checked before calling the solver, which
        # saves a solve and gives a crisp infeasibility answer.
        M = lp.matrices()
        param_only = ~np.any(M.Gz != 0.0, axis=1)
        self._pr_G = M.Gp[param_only]
        self._pr_g0 = M.g0[param_only]
        self._pr_lb = M.lbg[param_only]
        self._pr_ub = M.ubg[param_only]
        self._d = M.d

    def param_rows_ok(self, p: np.ndarray) -> bool:
        val = self._pr_G @ p + self._pr_g0
        return bool(np.all(val >= self._pr_lb - self.tol) and np.all(val <= self._pr_ub + self.tol))

    def solve(self, p: np.ndarray) -> LPSolution:
        p = np.asarray(p, dtype=float).ravel()
        nz = self.lp.nz
        if not self.param_rows_ok(p):
            return LPSolution(SolveStatus.INFEASIBLE, np.full(nz, np.nan), np.inf, "param-rows")
        try:
            res = self._solver(
                p=p, lbg=self.lp.lbg, ubg=self.lp.ubg, lbx=self.lp.lbx, ubx=self.lp.ubx
            )
            stats = self._solver.stats()
        except RuntimeError as exc:  # CasADi raises RuntimeError on internal failures
            log.debug("%s: solver error %s", self.lp.name, exc)
            return LPSolution(SolveStatus.FAILED, np.full(nz, np.nan), np.inf, str(exc))
        raw = str(stats.get("return_status", ""))
        if stats.get("success", False):
            z = np.asarray(res["x"]).ravel()
            return LPSolution(SolveStatus.OPTIMAL, z, float(res["f"]), raw)
        status = SolveStatus.INFEASIBLE if "nfeasible" in raw else SolveStatus.FAILED
        return LPSolution(status, np.full(nz, np.nan), np.inf, raw)
