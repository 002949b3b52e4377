"""Reusable Hypothesis strategies for the model tests (angles, poses, profiles, filters).

Import this module before ``oculomotor``: if the package is not importable (no editable
install, no ``pythonpath`` in the pytest configuration) the repository root is put on
``sys.path`` here, so the tests also run straight from a checkout.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

if importlib.util.find_spec("oculomotor") is None:  # pragma: no cover - depends on the setup
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np
from hypothesis import strategies as st

from oculomotor.models.estimator import KalmanConfig
from oculomotor.models.kinematics import direction_from_angles
from oculomotor.models.trajectory import Accelerate, Piecewise, Profile, Sinusoid, Still

TILT_LIMIT = 1.4  # rad, keeps directions away from the poles (+-90 deg)
IMAGE_LIMIT = math.pi / 3.0  # rad, +-60 deg image errors


def finite(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Finite floats in ``[lo, hi]``."""
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def pans() -> st.SearchStrategy[float]:
    """Pan angles in the open interval ``(-pi, pi)``."""
    return st.floats(
        -math.pi, math.pi, exclude_min=True, exclude_max=True, allow_nan=False, allow_infinity=False
    )


def tilts(limit: float = TILT_LIMIT) -> st.SearchStrategy[float]:
    """Tilt angles in ``[-limit, limit]``."""
    return finite(-limit, limit)


def poses(limit: float = TILT_LIMIT) -> st.SearchStrategy[tuple[float, float]]:
    """Camera poses ``(pan, tilt)``."""
    return st.tuples(pans(), tilts(limit))


def image_errors(limit: float = IMAGE_LIMIT) -> st.SearchStrategy[tuple[float, float]]:
    """Image errors ``(d_psi, d_theta)`` inside ``+-limit``."""
    return st.tuples(finite(-limit, limit), finite(-limit, limit))


@st.composite
def directions(draw: st.DrawFn, limit: float = TILT_LIMIT) -> np.ndarray:
    """Non-unit world directions whose elevation lies in ``[-limit, limit]``; ``(3,)``."""
    pan, tilt = draw(poses(limit))
    scale = draw(finite(1e-3, 1e3))
    return scale * direction_from_angles(pan, tilt)


def times(lo: float = -1.0, hi: float = 5.0, max_size: int = 20) -> st.SearchStrategy[np.ndarray]:
    """Sorted-free arrays of sample times in ``[lo, hi]``; ``(n,)`` with ``n >= 1``."""
    return st.lists(finite(lo, hi), min_size=1, max_size=max_size).map(
        lambda xs: np.array(xs, dtype=np.float64)
    )


def stills() -> st.SearchStrategy[Still]:
    return st.builds(Still, finite(-3.0, 3.0))


def sinusoids() -> st.SearchStrategy[Sinusoid]:
    return st.builds(
        Sinusoid,
        finite(-1.0, 1.0),
        finite(-1.0, 1.0),
        finite(0.05, 2.0),
        finite(-math.pi, math.pi),
    )


def accelerates() -> st.SearchStrategy[Accelerate]:
    return st.builds(
        Accelerate, finite(-1.0, 1.0), finite(-2.0, 2.0), finite(0.0, 1.0), finite(-5.0, 5.0)
    )


def segment_lists(max_size: int = 5) -> st.SearchStrategy[tuple[tuple[float, float], ...]]:
    """Tuples of ``(duration_s, acceleration_rad_s2)``; zero durations allowed."""
    seg = st.tuples(st.one_of(st.just(0.0), finite(0.0, 1.0)), finite(-5.0, 5.0))
    return st.lists(seg, max_size=max_size).map(tuple)


def piecewises() -> st.SearchStrategy[Piecewise]:
    return st.builds(Piecewise, finite(-1.0, 1.0), finite(-2.0, 2.0), segment_lists())


def profiles() -> st.SearchStrategy[Profile]:
    """Any of the trajectory profiles, with moderate magnitudes."""
    return st.one_of(stills(), sinusoids(), accelerates(), piecewises())


def switch_times(p: Profile) -> list[float]:
    """Times where a profile's acceleration may jump."""
    if isinstance(p, Accelerate):
        return [p.base_duration_s]
    if isinstance(p, Piecewise):
        return [0.0, *np.cumsum([d for d, _ in p.segments]).tolist()]
    return []


def kalman_configs() -> st.SearchStrategy[KalmanConfig]:
    return st.builds(
        KalmanConfig,
        period_s=finite(1e-3, 0.1),
        jerk_psd=st.one_of(st.just(0.0), finite(1e-6, 1e3)),
        meas_var_rad2=finite(1e-8, 1e-2),
        init_rate_var=finite(0.0, 10.0),
        init_accel_var=finite(0.0, 100.0),
    )


def measurements(max_size: int = 60) -> st.SearchStrategy[list[float | None]]:
    """Angle measurements with gaps (``None`` = no measurement)."""
    return st.lists(st.one_of(st.none(), finite(-3.0, 3.0)), max_size=max_size)
