"""An eye's laws, called through a memo: guards and actions of one frame share results.

A frame asks the same law about the same parameters several times (a guard tests pursuit
feasible, the action then applies the same input); the memo keeps the last call per law and
axis and is cleared at the start of every frame.
"""

from __future__ import annotations

import math

import numpy as np

from oculomotor.automaton.eye.records import EyeState
from oculomotor.control.law import AxisLaws, Law, LawInfo, LawStatus
from oculomotor.errors import SimulationError
from oculomotor.models.estimator import KalmanState
from oculomotor.models.plant import AxisKind

PURSUIT, SACCADE = 0, 1
_OPTIMAL, _LANDED, _FALLBACK = LawStatus.OPTIMAL, LawStatus.LANDED, LawStatus.FALLBACK


class LawBank:
    """The pursuit and saccade laws of both axes of one eye, memoised per frame."""

    __slots__ = ("memo", "name", "plausible", "pursuit", "saccade", "servo")

    def __init__(self, name: str, axes: tuple[AxisLaws, AxisLaws]):
        self.name = name
        self.pursuit: tuple[Law, Law] = (axes[0].pursuit, axes[1].pursuit)
        self.saccade: tuple[Law, Law] = (axes[0].saccade, axes[1].saccade)
        self.servo = tuple(a.axis.kind is AxisKind.VELOCITY_SERVO for a in axes)
        # per slot 2 * kind + axis: (parameters, (u, info)) of the frame's last call
        self.memo: list[tuple[tuple[float, ...], tuple[float, LawInfo]] | None] = [None] * 4
        # the frame's last pursuit_plausible answer, keyed by the very objects it was asked
        # about (filter states and unit state are immutable): a pursuing frame asks it in its
        # guard and again in its action. Any write to a pursuit slot of the memo forgets it.
        self.plausible: tuple[object, object, object, float, bool] | None = None

    def clear(self) -> None:
        """A new frame: forget the last frame's calls."""
        memo = self.memo
        memo[0] = memo[1] = memo[2] = memo[3] = None
        self.plausible = None

    def call(self, kind: int, i: int, p: tuple[float, ...]) -> tuple[float, LawInfo]:
        """Law ``kind`` (:data:`PURSUIT` or :data:`SACCADE`) of axis ``i`` at ``p``, once per
        frame and argument."""
        slot = 2 * kind + i
        hit = self.memo[slot]
        if hit is not None and hit[0] == p:
            return hit[1]
        law = self.pursuit[i] if kind == PURSUIT else self.saccade[i]
        out = law(np.array(p))
        self.memo[slot] = (p, out)
        if kind == PURSUIT:
            self.plausible = None
        return out

    def pursuit_feasible(self, kf: list[KalmanState | None], state: EyeState) -> bool:
        """Whether pursuit is feasible on both axes at the track ``kf`` (the per-frame path
        of smooth pursuit, written out: each call frame costs ~0.1 us)."""
        memo = self.memo
        for i in (0, 1):
            k = kf[i]
            if k is None:
                raise SimulationError(f"eye '{self.name}': no target estimate")
            cam = state[i]
            p = (cam[0], cam[1], k.angle - cam[0], k.rate - cam[1])
            hit = memo[i]
            if hit is None or hit[0] != p:
                hit = (p, self.pursuit[i](np.array(p)))
                memo[i] = hit
                self.plausible = None
            s = hit[1][1].status  # LawInfo.feasible written in
            if not (s is _OPTIMAL or s is _LANDED or s is _FALLBACK):
                return False
        return True

    def pursuit_plausible(
        self,
        kf: list[KalmanState | None],
        state: EyeState,
        k_sigma: float,
    ) -> bool:
        """Whether pursuit is feasible on both axes at a target state the track cannot tell
        from its estimate: the estimate, else on an axis where it is not, the estimate moved
        toward zero error by up to ``k_sigma`` of its own standard deviations in the error and
        its rate (:meth:`pursuit_input` is then the law's input there). ``k_sigma = 0`` is
        :meth:`pursuit_feasible`."""
        key = self.plausible
        if (
            key is not None
            and key[0] is kf[0]
            and key[1] is kf[1]
            and key[2] is state
            and key[3] == k_sigma
        ):
            return key[4]  # asked already this frame, nothing written since
        answer = self._plausible(kf, state, k_sigma)
        self.plausible = (kf[0], kf[1], state, k_sigma, answer)
        return answer

    def _plausible(self, kf: list[KalmanState | None], state: EyeState, k_sigma: float) -> bool:
        if self.pursuit_feasible(kf, state):
            return True
        if k_sigma <= 0.0:
            return False
        for i in (0, 1):
            k = kf[i]
            if k is None:
                raise SimulationError(f"eye '{self.name}': no target estimate")
            cam = state[i]
            e, ed = k.angle - cam[0], k.rate - cam[1]
            if self.call(PURSUIT, i, (cam[0], cam[1], e, ed))[1].feasible:  # memo: no new call
                continue
            f = k._flat
            me, med = k_sigma * math.sqrt(f[3]), k_sigma * math.sqrt(f[7])
            q = (cam[0], cam[1], e - min(max(e, -me), me), ed - min(max(ed, -med), med))
            out = self.pursuit[i](np.array(q))
            if not out[1].feasible:
                return False
            self.memo[i] = (q, out)
        return True

    def pursuit_input(self, i: int) -> float:
        """The input of axis ``i``'s last pursuit call this frame (after
        :meth:`pursuit_feasible` held)."""
        hit = self.memo[i]
        assert hit is not None
        return hit[1][0]

    def saccade_to(
        self, i: int, cam: tuple[float, float], pred: tuple[float, float], vbar: float
    ) -> tuple[float, LawInfo]:
        """Axis ``i``'s minimum-time law from the unit's ``cam`` to the predicted target."""
        angle, rate = pred
        return self.call(SACCADE, i, (cam[0], cam[1], angle - cam[0], rate - cam[1], vbar))

    def missed_landing(
        self, i: int, cam: tuple[float, float], pred: tuple[float, float], due: bool
    ) -> bool:
        """Whether axis ``i``, which the last frame's input was to land (``due``) but is not
        in its landing set, is handed to pursuit all the same: a unit slower or later than
        its model stops just short of the set, and the minimum-time law, asked again, lands
        it on the set's edge once more (measured: seven frames of "one frame to go" with a
        servo 10 % slower than its model, while the predicted target drifted from the real
        one). Pursuit takes it where its own law is feasible, which ``T_set`` is inside of."""
        if not due:
            return False
        angle, rate = pred
        return self.call(PURSUIT, i, (cam[0], cam[1], angle - cam[0], rate - cam[1]))[1].feasible

    def hold(self, i: int, cam: tuple[float, float]) -> float:
        """Safe default input: keep the current rate (servo) / no acceleration (integrator)."""
        return cam[1] if self.servo[i] else 0.0
