"""Constant-acceleration Kalman filter: model matrices, convergence, prediction, covariance."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm
from strategies import finite, kalman_configs, measurements

from oculomotor.errors import ConfigError
from oculomotor.models.estimator import (
    KalmanConfig,
    KalmanState,
    kf_init,
    kf_predict,
    kf_step,
    kf_update,
    prediction,
)

CFG = KalmanConfig(
    period_s=1 / 30, jerk_psd=1.0, meas_var_rad2=1e-4, init_rate_var=1.0, init_accel_var=10.0
)


def states(skew: float = 0.0) -> st.SearchStrategy[KalmanState]:
    """States with a random mean and a random symmetric positive-definite covariance, plus
    an unsymmetric perturbation of up to ``skew`` per entry."""

    @st.composite
    def build(draw: st.DrawFn) -> KalmanState:
        mean = np.array([draw(finite(-3.0, 3.0)), draw(finite(-5.0, 5.0)), draw(finite(-20, 20))])
        L = np.array([[draw(finite(-1.0, 1.0)) for _ in range(3)] for _ in range(3)])
        P = L @ L.T + 1e-6 * np.eye(3)
        if skew:
            P = P + np.array([[draw(finite(-skew, skew)) for _ in range(3)] for _ in range(3)])
        return KalmanState(mean, P)

    return build()


def assert_sym_psd(P: np.ndarray) -> None:
    assert P.shape == (3, 3)
    np.testing.assert_array_equal(P, P.T)
    eig = np.linalg.eigvalsh(P)
    assert eig.min() >= -1e-12 * max(1.0, float(eig.max()))


# --- model matrices ----------------------------------------------------------------------


@given(finite(1e-3, 0.5), finite(0.0, 100.0))
def test_transition_and_noise_are_exact_discretisation(T: float, q: float) -> None:
    cfg = KalmanConfig(T, q, 1e-4, 1.0, 1.0)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    G = np.array([[0.0], [0.0], [1.0]])
    np.testing.assert_allclose(cfg.F, expm(A * T), atol=1e-14)
    # Van Loan: expm([[-A, G q G^T], [0, A^T]] T) = [[., F^-1 Q], [0, F^T]].
    M = np.zeros((6, 6))
    M[:3, :3] = -A
    M[:3, 3:] = q * (G @ G.T)
    M[3:, 3:] = A.T
    B = expm(M * T)
    Q_ref = B[3:, 3:].T @ B[:3, 3:]
    np.testing.assert_allclose(cfg.Q, Q_ref, rtol=1e-9, atol=1e-14 * max(q, 1.0))
    np.testing.assert_array_equal(cfg.H, [[1.0, 0.0, 0.0]])
    assert_sym_psd(cfg.Q)


def test_config_matrices_are_read_only() -> None:
    for arr in (CFG.F, CFG.Q, CFG.H):
        with pytest.raises(ValueError):
            arr[0, 0] = 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        CFG.period_s = 0.1  # type: ignore[misc]


# --- convergence -------------------------------------------------------------------------


@pytest.mark.parametrize(("theta0", "rate", "accel"), [(0.1, 0.5, 2.0), (-1.0, -0.3, -0.7)])
def test_converges_on_noiseless_constant_acceleration(
    theta0: float, rate: float, accel: float
) -> None:
    T = CFG.period_s
    s = kf_init(CFG, theta0)  # rate and accel unknown: start at zero
    for k in range(1, 151):
        t = k * T
        s = kf_step(CFG, s, theta0 + rate * t + 0.5 * accel * t * t)
    t = 150 * T
    assert s.angle == pytest.approx(theta0 + rate * t + 0.5 * accel * t * t, abs=1e-6)
    assert s.rate == pytest.approx(rate + accel * t, abs=1e-5)
    assert s.accel == pytest.approx(accel, abs=1e-3)


# --- prediction --------------------------------------------------------------------------


@given(kalman_configs(), states(), st.integers(0, 60))
def test_predict_only_follows_constant_acceleration(
    cfg: KalmanConfig, s: KalmanState, k: int
) -> None:
    x, v, a = s.mean
    h = k * cfg.period_s
    expected = np.array([x + v * h + 0.5 * a * h * h, v + a * h, a])
    p = s
    for _ in range(k):
        p = kf_predict(cfg, p)
    np.testing.assert_allclose(p.mean, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(prediction(cfg, s, k), expected, rtol=1e-12, atol=1e-12)


@given(kalman_configs(), states())
def test_predict_matches_matrix_form(cfg: KalmanConfig, s: KalmanState) -> None:
    p = kf_predict(cfg, s)
    np.testing.assert_allclose(p.mean, cfg.F @ s.mean, rtol=1e-13, atol=1e-13)
    P_ref = cfg.F @ s.cov @ cfg.F.T + cfg.Q
    np.testing.assert_allclose(p.cov, P_ref, rtol=1e-12, atol=1e-13)


@given(kalman_configs(), states(), finite(-3.0, 3.0))
def test_update_matches_textbook_form(cfg: KalmanConfig, s: KalmanState, z: float) -> None:
    H, R, P = cfg.H, cfg.meas_var_rad2, s.cov
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    mean_ref = s.mean + (K @ (np.array([z]) - H @ s.mean))
    A = np.eye(3) - K @ H
    P_ref = A @ P @ A.T + R * (K @ K.T)
    u = kf_update(cfg, s, z)
    np.testing.assert_allclose(u.mean, mean_ref, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(u.cov, P_ref, rtol=1e-9, atol=1e-12)
    # The angle variance shrinks to the parallel combination of prior and measurement.
    assert u.cov[0, 0] == pytest.approx(P[0, 0] * R / (P[0, 0] + R), rel=1e-9)


def test_prediction_rejects_bad_steps() -> None:
    s = kf_init(CFG, 0.0)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError):
            prediction(CFG, s, bad)  # type: ignore[arg-type]
    np.testing.assert_array_equal(prediction(CFG, s, 0), s.mean)


# --- missing measurements and covariance -------------------------------------------------


@given(kalman_configs(), states())
def test_none_measurement_is_pure_prediction(cfg: KalmanConfig, s: KalmanState) -> None:
    step = kf_step(cfg, s, None)
    pred = kf_predict(cfg, s)
    np.testing.assert_array_equal(step.mean, pred.mean)
    np.testing.assert_array_equal(step.cov, pred.cov)


@given(kalman_configs(), states(), finite(-3.0, 3.0))
def test_step_is_predict_then_update(cfg: KalmanConfig, s: KalmanState, z: float) -> None:
    step = kf_step(cfg, s, z)
    ref = kf_update(cfg, kf_predict(cfg, s), z)
    np.testing.assert_array_equal(step.mean, ref.mean)
    np.testing.assert_array_equal(step.cov, ref.cov)


@given(kalman_configs(), finite(-3.0, 3.0), measurements())
def test_covariance_stays_symmetric_psd(
    cfg: KalmanConfig, z0: float, zs: list[float | None]
) -> None:
    s = kf_init(cfg, z0)
    assert_sym_psd(s.cov)
    for z in zs:
        s = kf_step(cfg, s, z)
        assert_sym_psd(s.cov)
        assert np.all(np.isfinite(s.mean))


def test_init_and_immutability() -> None:
    s = kf_init(CFG, 0.2, rate=0.1, accel=-0.3)
    np.testing.assert_array_equal(s.mean, [0.2, 0.1, -0.3])
    np.testing.assert_array_equal(s.cov, np.diag([1e-4, 1.0, 10.0]))
    assert (s.angle, s.rate, s.accel) == (0.2, 0.1, -0.3)
    with pytest.raises(ValueError):
        s.mean[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mean = np.zeros(3)  # type: ignore[misc]
    # The functions return new states and leave their input alone.
    before = (s.mean.copy(), s.cov.copy())
    kf_step(CFG, s, 0.5)
    np.testing.assert_array_equal(s.mean, before[0])
    np.testing.assert_array_equal(s.cov, before[1])
    # A state copies its inputs.
    m = np.zeros(3)
    t = KalmanState(m, np.eye(3))
    m[0] = 5.0
    assert t.angle == 0.0


def test_state_rejects_bad_shapes() -> None:
    with pytest.raises(ValueError):
        KalmanState(np.zeros(2), np.eye(3))
    with pytest.raises(ValueError):
        KalmanState(np.zeros(3), np.eye(2))


# --- validation --------------------------------------------------------------------------

GOOD = {
    "period_s": 0.03,
    "jerk_psd": 1.0,
    "meas_var_rad2": 1e-4,
    "init_rate_var": 1.0,
    "init_accel_var": 1.0,
}


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("period_s", 0.0),
        ("period_s", -0.03),
        ("period_s", math.inf),
        ("jerk_psd", -1.0),
        ("jerk_psd", math.nan),
        ("meas_var_rad2", 0.0),
        ("meas_var_rad2", -1e-4),
        ("init_rate_var", -1.0),
        ("init_accel_var", math.nan),
        ("init_accel_var", "1"),
        ("period_s", True),
    ],
)
def test_config_rejects_bad_arguments(key: str, value: object) -> None:
    with pytest.raises(ConfigError) as info:
        KalmanConfig(**{**GOOD, key: value})  # type: ignore[arg-type]
    assert info.value.key == key
    assert key in str(info.value)


def test_config_accepts_zero_jerk_and_variances() -> None:
    cfg = KalmanConfig(**{**GOOD, "jerk_psd": 0, "init_rate_var": 0.0, "init_accel_var": 0.0})
    assert cfg.jerk_psd == 0.0
    np.testing.assert_array_equal(cfg.Q, np.zeros((3, 3)))


# --- the float arithmetic against a plain matrix implementation --------------------------
#
# The filter is written out on Python floats; the reference is the textbook matrix form,
# ``F m, F P F^T + Q`` and the Joseph update, each followed by ``(P + P^T) / 2``.  The angle
# agrees to 1e-12 rad; rate and acceleration (which reach thousands after a jump) and the
# covariance to 1e-12 relative to their largest entry (at least 1).


def ref_predict(cfg: KalmanConfig, m: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    Pp = cfg.F @ P @ cfg.F.T + cfg.Q
    return cfg.F @ m, 0.5 * (Pp + Pp.T)


def ref_update(
    cfg: KalmanConfig, m: np.ndarray, P: np.ndarray, z: float
) -> tuple[np.ndarray, np.ndarray]:
    H, R = cfg.H, cfg.meas_var_rad2
    S = (H @ P @ H.T).item() + R
    K = P @ H.T / S  # (3, 1)
    A = np.eye(3) - K @ H
    Pu = A @ P @ A.T + R * (K @ K.T)
    return m + K[:, 0] * (z - m[0]), 0.5 * (Pu + Pu.T)


def ref_step(
    cfg: KalmanConfig, m: np.ndarray, P: np.ndarray, z: float | None
) -> tuple[np.ndarray, np.ndarray]:
    m, P = ref_predict(cfg, m, P)
    return (m, P) if z is None else ref_update(cfg, m, P, z)


def assert_matches(s: KalmanState, ref: tuple[np.ndarray, np.ndarray]) -> None:
    m, P = ref
    assert s.mean.shape == (3,)
    assert s.cov.shape == (3, 3)
    assert s.mean.dtype == np.float64
    assert s.cov.dtype == np.float64
    assert abs(s.angle - m[0]) <= 1e-12
    np.testing.assert_allclose(s.mean, m, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(m).max())))
    np.testing.assert_allclose(s.cov, P, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(P).max())))
    assert (s.angle, s.rate, s.accel) == tuple(s.mean.tolist())


@given(kalman_configs(), st.one_of(states(), states(skew=1e-3)))
def test_predict_matches_reference(cfg: KalmanConfig, s: KalmanState) -> None:
    assert_matches(kf_predict(cfg, s), ref_predict(cfg, s.mean, s.cov))
    assert_matches(kf_step(cfg, s, None), ref_predict(cfg, s.mean, s.cov))


@given(kalman_configs(), st.one_of(states(), states(skew=1e-3)), finite(-3.0, 3.0))
def test_update_and_step_match_reference(cfg: KalmanConfig, s: KalmanState, z: float) -> None:
    assert_matches(kf_update(cfg, s, z), ref_update(cfg, s.mean, s.cov, z))
    assert_matches(kf_step(cfg, s, z), ref_step(cfg, s.mean, s.cov, z))


@given(kalman_configs(), finite(-3.0, 3.0), measurements())
def test_every_step_of_a_track_matches_reference(
    cfg: KalmanConfig, z0: float, zs: list[float | None]
) -> None:
    # Each step from the filter's own state: rounding differences are not left to pile up
    # through the (for q = 0, barely stable) recursion.
    s = kf_init(cfg, z0)
    P0 = np.diag([cfg.meas_var_rad2, cfg.init_rate_var, cfg.init_accel_var])
    assert_matches(s, (np.array([z0, 0.0, 0.0]), P0))
    for z in zs:
        ref = ref_step(cfg, s.mean, s.cov, z)
        s = kf_step(cfg, s, z)
        assert_matches(s, ref)


@given(kalman_configs(), finite(-3.0, 3.0), finite(-5.0, 5.0), finite(-20.0, 20.0))
def test_init_matches_reference(cfg: KalmanConfig, angle: float, rate: float, accel: float) -> None:
    P0 = np.diag([cfg.meas_var_rad2, cfg.init_rate_var, cfg.init_accel_var])
    s = kf_init(cfg, angle, rate, accel)
    np.testing.assert_array_equal(s.mean, [angle, rate, accel])
    np.testing.assert_array_equal(s.cov, P0)
    assert (s.angle, s.rate, s.accel) == (angle, rate, accel)
    assert all(type(x) is float for x in (s.angle, s.rate, s.accel))
    # NumPy scalars and ints convert as an array would.
    for args in ((np.float64(angle), rate, accel), (angle, np.float32(rate), accel), (1, 0, 2)):
        t = kf_init(cfg, *args)
        np.testing.assert_array_equal(t.mean, np.array(args, dtype=np.float64))
        assert all(type(x) is float for x in (t.angle, t.rate, t.accel))


def test_filter_states_build_read_only_arrays_once() -> None:
    s = kf_step(CFG, kf_init(CFG, 0.1), 0.12)
    for name in ("mean", "cov"):
        a = getattr(s, name)
        assert getattr(s, name) is a  # built on first access, then kept
        assert a.dtype == np.float64
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a[0] = 1.0
        with pytest.raises(ValueError):
            a.flags.writeable = True  # read-only for good
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.cov = np.eye(3)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.angle = 1.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        s.nonexistent  # type: ignore[attr-defined]  # noqa: B018
    t = KalmanState(mean=np.ones(3), cov=2.0 * np.eye(3))
    with pytest.raises(ValueError):
        t.cov.flags.writeable = True
    assert t.rate == 1.0
    u = dataclasses.replace(s, mean=np.array([1.0, 2.0, 3.0]))
    assert (u.angle, u.rate, u.accel) == (1.0, 2.0, 3.0)
    np.testing.assert_array_equal(u.cov, s.cov)
    assert "KalmanState(mean=array(" in repr(s)


@given(kalman_configs(), states(), st.integers(0, 60))
def test_prediction_matches_reference(cfg: KalmanConfig, s: KalmanState, k: int) -> None:
    m = s.mean
    for _ in range(k):
        m = cfg.F @ m
    np.testing.assert_allclose(prediction(cfg, s, k), m, rtol=1e-12, atol=1e-12)
    p = kf_step(cfg, s, None)
    np.testing.assert_allclose(prediction(cfg, p, k), cfg.F @ m, rtol=1e-12, atol=1e-12)
