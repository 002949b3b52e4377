"""An eye's law memo (:class:`~oculomotor.automaton.eye.lawbank.LawBank`): a pursuing frame
asks ``pursuit_plausible`` in its guard and again in its action, and the second answer comes
from the first (no law is called again) only while nothing has been written to the pursuit
memo since; otherwise it is worked out afresh, so the inputs the action reads back are always
those of the answer it gets."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from oculomotor.automaton.eye.lawbank import PURSUIT, LawBank
from oculomotor.automaton.eye.records import AxisState, EyeState
from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.models.estimator import KalmanConfig, kf_init
from oculomotor.models.plant import AxisKind


class CountingLaw:
    """Feasible where the error is within 0.1 rad; the input is a function of ``p``."""

    n_params = 4

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, p: np.ndarray):
        self.calls += 1
        if abs(p[2]) > 0.1:
            return 0.0, LawInfo(LawStatus.INFEASIBLE, 2, np.inf)
        return float(10.0 * p[2] + p[3]), LawInfo(LawStatus.OPTIMAL, 2, 0.0)


def _bank():
    laws = (CountingLaw(), CountingLaw())
    servo = SimpleNamespace(kind=AxisKind.VELOCITY_SERVO)
    axes = tuple(SimpleNamespace(pursuit=law, saccade=law, axis=servo) for law in laws)
    return LawBank("left", axes), laws  # type: ignore[arg-type]


def test_a_second_question_is_answered_from_the_first_until_the_memo_changes():
    bank, laws = _bank()
    cfg = KalmanConfig(period_s=1 / 30, jerk_psd=1.0, meas_var_rad2=1e-6,
                       init_rate_var=1.0, init_accel_var=1.0)  # fmt: skip
    kf = [kf_init(cfg, 0.05, 0.2), kf_init(cfg, -0.02, 0.0)]
    state = EyeState(AxisState(0.01, 0.1), AxisState(0.0, 0.0))
    assert bank.pursuit_plausible(kf, state, 2.0)
    u = (bank.pursuit_input(0), bank.pursuit_input(1))
    assert [law.calls for law in laws] == [1, 1]
    assert bank.pursuit_plausible(kf, state, 2.0)  # the action's question: no new call
    assert [law.calls for law in laws] == [1, 1]
    # another pursuit input written to axis 0's slot (as a landed ballistic axis does)
    other = bank.call(PURSUIT, 0, (0.01, 0.1, 0.09, 0.0))
    assert bank.pursuit_input(0) == other[0] != u[0]
    assert bank.pursuit_plausible(kf, state, 2.0)  # worked out again: the memo changed
    assert laws[0].calls == 3
    assert (bank.pursuit_input(0), bank.pursuit_input(1)) == u
    # a new filter state (a new frame's track) is a new question
    kf[1] = kf_init(cfg, -0.03, 0.0)
    bank.pursuit_plausible(kf, state, 2.0)
    assert laws[1].calls == 2
    # a new frame forgets it
    bank.clear()
    bank.pursuit_plausible(kf, state, 2.0)
    assert [law.calls for law in laws] == [4, 3]
