"""The planner: minimum-time saccades over the whole range, planned once at onset.

Beyond the explicit laws' ``K_nmax`` a saccade is one LP plan (HiGHS, rows per step) executed
ballistically (:class:`MinTimePlanner`, :class:`PlannedSaccadeLaw`); the search for its
horizon asks DAQP, where installed, which horizons are feasible (``_feasible``).

May import: numpy, scipy, highspy, numba, daqp (optional), :mod:`oculomotor.models` and the
control-level modules :mod:`~oculomotor.control.law` and :mod:`~oculomotor.control.tuning`; it
needs nothing from the problems, solver or explicit layers (its LP is stated per step, not built
with CasADi; ``tests/test_mintime.py`` holds it against the problems' saccade LP).
"""

from oculomotor.control.planner._mintime import (
    MinTimePlanner,
    PlannedSaccadeLaw,
    SaccadePlan,
    horizon_cap,
)

__all__ = [
    "MinTimePlanner",
    "PlannedSaccadeLaw",
    "SaccadePlan",
    "horizon_cap",
]
