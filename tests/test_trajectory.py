"""Trajectory profiles: closed-form values, derivatives, continuity, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from strategies import finite, piecewises, profiles, switch_times, times

from oculomotor.errors import ConfigError
from oculomotor.models.kinematics import angles_from_direction, wrap_angle
from oculomotor.models.trajectory import (
    Accelerate,
    Piecewise,
    Profile,
    Sinusoid,
    Still,
    Target,
)


def at(p: Profile, t: float) -> tuple[float, float, float]:
    """Scalar sample of a profile."""
    a, r, c = p.sample(np.array([t]))
    return float(a[0]), float(r[0]), float(c[0])


def reference_piecewise(p: Piecewise, t: float) -> tuple[float, float, float]:
    """Slow, loop-based integration of a Piecewise profile at one time."""
    angle, rate = p.start_rad, p.start_speed_rad_s
    if t < 0.0:
        return angle + rate * t, rate, 0.0
    elapsed = 0.0
    for dur, acc in p.segments:
        if t < elapsed + dur:
            tau = t - elapsed
            return angle + rate * tau + 0.5 * acc * tau**2, rate + acc * tau, acc
        angle += rate * dur + 0.5 * acc * dur**2
        rate += acc * dur
        elapsed += dur
    tau = t - elapsed
    return angle + rate * tau, rate, 0.0


# --- closed-form values ------------------------------------------------------------------


def test_kinds_are_distinct_strings() -> None:
    kinds = [cls.kind for cls in (Still, Sinusoid, Accelerate, Piecewise)]
    assert kinds == ["still", "sinusoid", "accelerate", "piecewise"]


def test_still() -> None:
    angle, rate, acc = Still(0.3).sample(np.array([-1.0, 0.0, 2.5]))
    np.testing.assert_array_equal(angle, [0.3, 0.3, 0.3])
    np.testing.assert_array_equal(rate, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(acc, [0.0, 0.0, 0.0])


def test_sinusoid_closed_form() -> None:
    s = Sinusoid(center_rad=0.1, amplitude_rad=0.5, frequency_hz=2.0)
    w = 4.0 * math.pi
    assert at(s, 0.0) == pytest.approx((0.1, 0.5 * w, 0.0), abs=1e-12)
    assert at(s, 0.125) == pytest.approx((0.6, 0.0, -0.5 * w * w), abs=1e-12)  # quarter period
    assert at(s, 0.375) == pytest.approx((-0.4, 0.0, 0.5 * w * w), abs=1e-10)
    shifted = Sinusoid(0.0, 1.0, 1.0, phase_rad=math.pi / 2)
    assert at(shifted, 0.0) == pytest.approx((1.0, 0.0, -((2 * math.pi) ** 2)), abs=1e-12)


def test_accelerate_closed_form_including_switch() -> None:
    p = Accelerate(
        start_rad=0.2, base_speed_rad_s=0.5, base_duration_s=0.25, acceleration_rad_s2=4.0
    )
    assert at(p, 0.0) == (0.2, 0.5, 0.0)
    assert at(p, 0.1) == pytest.approx((0.25, 0.5, 0.0), abs=1e-15)
    assert at(p, 0.25) == pytest.approx((0.325, 0.5, 4.0), abs=1e-15)  # switch: accel starts
    t = 1.25
    assert at(p, t) == pytest.approx((0.2 + 0.5 * t + 2.0 * 1.0, 0.5 + 4.0, 4.0), abs=1e-14)
    assert at(p, -1.0) == pytest.approx((-0.3, 0.5, 0.0), abs=1e-15)


def test_piecewise_closed_form_including_switches() -> None:
    # 0.5 s at +2, 0.25 s at -4, a zero-length segment, then coast.
    p = Piecewise(0.1, 1.0, ((0.5, 2.0), (0.25, -4.0), (0.0, 100.0)))
    assert p.duration_s == pytest.approx(0.75)
    assert at(p, 0.0) == pytest.approx((0.1, 1.0, 2.0), abs=1e-15)
    # End of segment 0: angle 0.1 + 0.5 + 0.25 = 0.85, rate 2.0.
    assert at(p, 0.5) == pytest.approx((0.85, 2.0, -4.0), abs=1e-14)
    # End of segment 1: angle 0.85 + 0.5 - 0.125 = 1.225, rate 1.0; then coast.
    assert at(p, 0.75) == pytest.approx((1.225, 1.0, 0.0), abs=1e-14)
    assert at(p, 1.75) == pytest.approx((2.225, 1.0, 0.0), abs=1e-14)
    assert at(p, 0.25) == pytest.approx((0.1 + 0.25 + 0.0625, 1.5, 2.0), abs=1e-14)
    assert at(p, -0.5) == pytest.approx((-0.4, 1.0, 0.0), abs=1e-15)


def test_piecewise_without_segments_is_constant_speed() -> None:
    p = Piecewise(0.0, -0.5, ())
    angle, rate, acc = p.sample(np.array([-1.0, 0.0, 3.0]))
    np.testing.assert_allclose(angle, [0.5, 0.0, -1.5], atol=1e-15)
    np.testing.assert_array_equal(rate, [-0.5, -0.5, -0.5])
    np.testing.assert_array_equal(acc, [0.0, 0.0, 0.0])


@given(piecewises(), times(-0.5, 6.0))
def test_piecewise_matches_loop_reference(p: Piecewise, t: np.ndarray) -> None:
    angle, rate, acc = p.sample(t)
    for i, ti in enumerate(t):
        ref = reference_piecewise(p, float(ti))
        assert angle[i] == pytest.approx(ref[0], abs=1e-9)
        assert rate[i] == pytest.approx(ref[1], abs=1e-9)
        assert acc[i] == ref[2]


@given(piecewises())
def test_piecewise_switch_times_match_reference(p: Piecewise) -> None:
    for s in switch_times(p):
        ref = reference_piecewise(p, s)
        assert at(p, s) == pytest.approx(ref, abs=1e-9)


# --- derivatives and continuity ----------------------------------------------------------

H = 1e-5


@given(profiles(), times(-0.5, 4.0))
def test_rate_and_accel_are_derivatives(p: Profile, t: np.ndarray) -> None:
    for s in switch_times(p):
        t = t[np.abs(t - s) > 3 * H]  # central differences straddling a switch are not exact
    assume(t.size > 0)
    a_plus, r_plus, _ = p.sample(t + H)
    a_minus, r_minus, _ = p.sample(t - H)
    _, rate, acc = p.sample(t)
    np.testing.assert_allclose((a_plus - a_minus) / (2 * H), rate, atol=1e-5, rtol=1e-6)
    np.testing.assert_allclose((r_plus - r_minus) / (2 * H), acc, atol=1e-4, rtol=1e-5)


@given(profiles())
def test_angle_and_rate_are_continuous_at_switches(p: Profile) -> None:
    delta = 1e-9  # the strategies keep |rate| < 30 and |accel| <= 5: a jump would stand out
    for s in switch_times(p):
        angle, rate, _ = p.sample(np.array([s - delta, s, s + delta]))
        assert np.all(np.abs(np.diff(angle)) <= 1e-7)
        assert np.all(np.abs(np.diff(rate)) <= 1e-7)


@given(profiles(), times())
def test_sample_is_vectorised(p: Profile, t: np.ndarray) -> None:
    angle, rate, acc = p.sample(t)
    assert angle.shape == rate.shape == acc.shape == t.shape
    for i, ti in enumerate(t):
        assert at(p, float(ti)) == (angle[i], rate[i], acc[i])


# --- target ------------------------------------------------------------------------------


@given(times(0.0, 3.0), finite(0.1, 50.0))
def test_target_points_lie_on_sphere(t: np.ndarray, r: float) -> None:
    tgt = Target(Sinusoid(0.0, 1.0, 0.5), Accelerate(-0.2, 0.1, 0.25, 0.05), r)
    pts = tgt.point(t)
    assert pts.shape == (t.size, 3)
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), r, rtol=1e-14)
    az, el = tgt.angles(t)
    for i in range(t.size):
        a, e = angles_from_direction(pts[i])
        assert abs(wrap_angle(a - az[i])) <= 1e-12
        assert e == pytest.approx(el[i], abs=1e-12)


# --- validation --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "key"),
    [
        (lambda: Still(math.nan), "value_deg"),
        (lambda: Still("0.1"), "value_deg"),
        (lambda: Sinusoid(0.0, 1.0, 0.0), "frequency_hz"),
        (lambda: Sinusoid(0.0, 1.0, -1.0), "frequency_hz"),
        (lambda: Sinusoid(0.0, math.inf, 1.0), "amplitude_deg"),
        (lambda: Sinusoid(0.0, 1.0, 1.0, phase_rad=math.nan), "phase_deg"),
        (lambda: Sinusoid(math.nan, 1.0, 1.0), "center_deg"),
        (lambda: Accelerate(0.0, 0.1, -0.25, 1.0), "base_duration_s"),
        (lambda: Accelerate(0.0, math.nan, 0.25, 1.0), "base_speed_deg_s"),
        (lambda: Accelerate(0.0, 0.1, 0.25, math.inf), "acceleration_deg_s2"),
        (lambda: Accelerate(True, 0.1, 0.25, 1.0), "start_deg"),
        (lambda: Piecewise(math.nan, 0.0, ()), "start_deg"),
        (lambda: Piecewise(0.0, math.inf, ()), "start_speed_deg_s"),
        (lambda: Piecewise(0.0, 0.0, ((1.0, 2.0), (-0.1, 1.0))), "segments[1]"),
        (lambda: Piecewise(0.0, 0.0, ((1.0, math.nan),)), "segments[0]"),
        (lambda: Piecewise(0.0, 0.0, ((1.0,),)), "segments[0]"),
        (lambda: Piecewise(0.0, 0.0, 3.0), "segments"),
        (lambda: Target(Still(0.0), Still(0.0), 0.0), "range_m"),
        (lambda: Target(Still(0.0), Still(0.0), -2.0), "range_m"),
        (lambda: Target(0.0, Still(0.0), 2.0), "azimuth"),
        (lambda: Target(Still(0.0), None, 2.0), "elevation"),
    ],
)
def test_bad_arguments_raise_config_error(build: object, key: str) -> None:
    assert callable(build)
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.key == key
    assert key in str(info.value)


def test_numbers_are_normalised_and_profiles_frozen() -> None:
    p = Piecewise(0, 1, [[1, 2], (0.5, -1)])  # type: ignore[arg-type]
    assert p.segments == ((1.0, 2.0), (0.5, -1.0))
    assert isinstance(p.start_rad, float)
    assert p == Piecewise(0.0, 1.0, ((1.0, 2.0), (0.5, -1.0)))
    with pytest.raises(AttributeError):
        p.start_rad = 2.0  # type: ignore[misc]
    assert isinstance(p, Profile)


def test_step_and_step_ramp_profiles():
    from oculomotor.models.trajectory import Step, StepRamp

    sr = StepRamp(start_rad=0.1, at_s=1.0, step_rad=0.2, speed_rad_s=0.5)
    t = np.array([0.0, 0.99, 1.0, 1.5, 3.0])
    angle, rate, accel = sr.sample(t)
    np.testing.assert_allclose(angle, [0.1, 0.1, 0.3, 0.55, 1.3])
    np.testing.assert_allclose(rate, [0.0, 0.0, 0.5, 0.5, 0.5])
    assert not np.any(accel)
    assert [sr.angle_at(float(x)) for x in t] == pytest.approx(angle.tolist())
    st = Step(start_rad=0.0, at_s=0.5, step_rad=-0.3)
    assert st.angle_at(0.49) == 0.0 and st.angle_at(0.5) == -0.3 and st.kind == "step"
    with pytest.raises(ConfigError, match="at_s"):
        StepRamp(0.0, -1.0, 0.1, 0.0)
    with pytest.raises(ConfigError, match="step_ramp"):
        Step(0.0, 1.0, 0.1, 0.2)


def test_step_profiles_load_from_files(tmp_path):
    from pathlib import Path

    import oculomotor
    from oculomotor.models.trajectory import Step, StepRamp

    root = Path(__file__).resolve().parents[1]
    base = (root / "scenarios" / "paper" / "accel-60.toml").read_text()
    i = base.index("[targets.azimuth]")
    j = base.index("[expect]")
    for kind, extra, cls in (("step", "", Step), ("step_ramp", "speed_deg_s = 10.0\n", StepRamp)):
        text = (
            base[:i]
            + (
                f'[targets.azimuth]\nkind = "{kind}"\nstart_deg = 1.0\nat_s = 0.5\nstep_deg = 8.0\n'
                + extra
            )
            + base[j:]
        )
        p = tmp_path / f"{kind}.toml"
        p.write_text(text)
        prof = oculomotor.load_scenario(p).targets[0].azimuth
        assert isinstance(prof, cls) and prof.step_rad == pytest.approx(np.radians(8.0))
    bad = tmp_path / "bad.toml"
    bad.write_text(base[:i] + '[targets.azimuth]\nkind = "step"\nstart_deg = 1.0\nat_s = -1\n'
                   'step_deg = 2.0\n' + base[j:])  # fmt: skip
    with pytest.raises(ConfigError, match=r"targets\[0\]\.azimuth\.at_s"):
        oculomotor.load_scenario(bad)
