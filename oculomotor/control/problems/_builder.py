"""A small accumulator for CasADi parametric LPs: variables, rows, norm epigraphs."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from oculomotor.control.problems._lp import ParametricLP
from oculomotor.control.tuning import Norm

INF = np.inf


class LPBuilder:
    def __init__(self, name: str, n_params: int):
        self.name = name
        self.p = ca.SX.sym("p", n_params)
        self._vars: list[ca.SX] = []
        self._lbx: list[float] = []
        self._ubx: list[float] = []
        self._rows: list[ca.SX] = []
        self._lbg: list[float] = []
        self._ubg: list[float] = []
        self.labels: dict[str, slice] = {}

    def var(self, label: str, n: int, lb: float = -INF, ub: float = INF) -> ca.SX:
        start = sum(int(v.shape[0]) for v in self._vars)
        v = ca.SX.sym(label, n)
        self._vars.append(v)
        self._lbx += [lb] * n
        self._ubx += [ub] * n
        prev = self.labels.get(label)
        if prev is None:
            self.labels[label] = slice(start, start + n)
        return v

    def row(self, expr: ca.SX, lb: float, ub: float) -> None:
        """``lb <= expr <= ub`` (scalar expression)."""
        self._rows.append(expr)
        self._lbg.append(lb)
        self._ubg.append(ub)

    def abs_le(self, expr: ca.SX, bound: float) -> None:
        """``|expr| <= bound``."""
        self.row(expr, -bound, bound)

    def le(self, expr: ca.SX, bound: float) -> None:
        self.row(expr, -INF, bound)

    def norm_epigraph(self, terms: Sequence[ca.SX], weights: Sequence[float], norm: Norm) -> ca.SX:
        """A scalar expression equal (at the optimum) to the weighted 1- or inf-norm of ``terms``.

        Adds epigraph variables ``a >= |w_i t_i|`` (1-norm: one per nonzero weight; inf-norm:
        one shared). Returns 0 when every weight is zero.
        """
        pairs = [(t, w) for t, w in zip(terms, weights, strict=True) if w != 0.0]
        if not pairs:
            return ca.SX(0)
        if norm is Norm.ONE:
            a = self.var("aux", len(pairs), lb=0.0)
            for i, (t, w) in enumerate(pairs):
                self.row(a[i] - w * t, 0.0, INF)
                self.row(a[i] + w * t, 0.0, INF)
            return ca.sum1(a)
        s = self.var("aux", 1, lb=0.0)
        for t, w in pairs:
            self.row(s - w * t, 0.0, INF)
            self.row(s + w * t, 0.0, INF)
        return s[0]

    def build(self, objective: ca.SX) -> ParametricLP:
        z = ca.vertcat(*self._vars)
        g = ca.vertcat(*self._rows)
        return ParametricLP(
            name=self.name,
            z=z,
            p=self.p,
            f=objective,
            g=g,
            lbg=np.array(self._lbg),
            ubg=np.array(self._ubg),
            lbx=np.array(self._lbx),
            ubx=np.array(self._ubx),
            labels=dict(self.labels),
        )
