"""The eye's measurement model follows its camera (issue 22): latency predicted across, false
detections gated, the camera's noise in the filter's measurement variance.

The tracker is driven directly where a property is about the estimate (exact inputs, no
laws), and whole runs show what it buys: the paper's 0.30 Hz sinusoid with two frames of
latency, or with 1 % false detections 3 deg away, is held in the window without a saccade
(before: lost, or 2-11 saccades).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from test_eye import BEHAVIOR, PLANT, TS, state, stubs

import oculomotor
from oculomotor import Mode, Observation
from oculomotor.automaton.eye import Eye, SensorModel, Tracker
from oculomotor.automaton.eye.memory import TrackMemory
from oculomotor.models import kinematics as kin
from oculomotor.models.geometry import direction

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
MODELS = (stubs().laws.pan.model, stubs().laws.tilt.model)


def _obs(target_pan: float, pose_pan: float) -> Observation:
    """What the camera at ``pose_pan`` (tilt 0) sees of a target at ``target_pan`` (tilt 0)."""
    d_psi, d_theta = kin.k_im(pose_pan, 0.0, direction(target_pan, 0.0))
    return Observation(float(d_psi), float(d_theta))


@pytest.mark.parametrize("latency", [1, 3])
def test_latency_is_predicted_across(latency):
    """A target moving at 0.3 rad/s, seen by a camera turning at 0.1 rad/s whose images arrive
    ``latency`` frames late: the eye's estimate is of the target now, not when the image was
    taken (which is latency * T * 0.3 rad behind)."""
    rate, cam_rate = 0.3, 0.1
    e = Eye("left", BEHAVIOR, stubs().laws, start=Mode.SMOOTH_PURSUIT,
            field_of_view_rad=PLANT.camera.field_of_view_rad,
            sensor=SensorModel(latency_frames=latency))  # fmt: skip
    e.start_on_target((0.0, 0.0), (rate, 0.0))
    for k in range(60):
        seen = k - latency
        obs = None if seen < 0 else _obs(rate * seen * TS, cam_rate * seen * TS)
        e.step(k, k * TS, state(pan=cam_rate * k * TS, rate=cam_rate), obs)
    est = e.target_estimate()
    assert est is not None
    now = rate * 59 * TS
    assert est[0].angle_rad == pytest.approx(now, abs=1e-3)  # behind by 0.01-0.03 if not
    assert est[0].rate_rad_s == pytest.approx(rate, abs=1e-2)


def _tracker(outliers: float) -> tuple[Tracker, TrackMemory]:
    t = Tracker(BEHAVIOR, MODELS, SensorModel(outlier_probability=outliers))
    track = TrackMemory()
    t.start(track, (0.1, 0.0), (0.0, 0.0))
    return t, track


def test_a_false_detection_is_refused_and_a_jump_is_taken():
    t, track = _tracker(0.01)
    still = state()
    for _ in range(10):
        t.update(track, still, _obs(0.1, 0.0))
    t.update(track, still, _obs(0.1 + math.radians(3.0), 0.0))  # one false detection, 3 deg off
    assert track.kf[0] is not None and track.kf[0].angle == pytest.approx(0.1, abs=1e-3)
    t.update(track, still, _obs(0.1, 0.0))  # the target again: the track never left it
    assert track.kf[0].angle == pytest.approx(0.1, abs=1e-3) and track.refused == 0
    t.update(track, still, _obs(0.3, 0.0))  # the target jumped: refused once ...
    assert track.kf[0].angle == pytest.approx(0.1, abs=1e-3)
    t.update(track, still, _obs(0.3, 0.0))  # ... and taken on the second frame that shows it
    assert track.kf[0].angle == pytest.approx(0.3, abs=1e-6) and track.kf[0].rate == 0.0


def test_without_false_detections_a_jump_is_taken_at_once():
    t, track = _tracker(0.0)
    still = state()
    for _ in range(10):
        t.update(track, still, _obs(0.1, 0.0))
    t.update(track, still, _obs(0.3, 0.0))
    assert track.kf[0] is not None and track.kf[0].angle == pytest.approx(0.3, abs=1e-6)


def test_the_cameras_noise_is_the_filters_measurement_variance():
    noise = math.radians(0.05)
    assert Tracker(BEHAVIOR, MODELS, SensorModel(noise_rad=noise)).kalman.meas_var_rad2 == (
        pytest.approx(noise**2)
    )
    floor = BEHAVIOR.estimator.meas_var_rad2  # a camera better than the behaviour's floor
    assert Tracker(BEHAVIOR, MODELS, SensorModel(noise_rad=1e-6)).kalman.meas_var_rad2 == floor


def _run(overrides: dict, seed: int = 1) -> tuple[float, bool, int]:
    path = PAPER / "sinusoid-0.30hz.toml"
    sc = oculomotor.load_scenario(path, {**overrides, "scenario.seed": seed})
    res = oculomotor.simulate(sc, stream=None)
    return res.in_window_fraction("left"), bool(res.lost("left")), len(res.saccades("left"))


def test_two_frames_of_latency_keep_the_target_without_a_saccade():
    in_window, lost, saccades = _run({"camera.latency_frames": 2})
    assert in_window >= 0.95 and not lost and saccades == 0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_false_detections_cost_no_saccade(seed):
    overrides = {"camera.outlier_probability": 0.01, "camera.outlier_deg": 3.0}
    in_window, lost, saccades = _run(overrides, seed)
    assert in_window >= 0.99 and not lost and saccades == 0


@pytest.mark.parametrize("seed", [3, 4])
def test_noise_alone_does_not_end_pursuit(seed, monkeypatch):
    # Fig. 4 at 0.45 Hz (80 deg/s^2, within pursuit's 90): no saccade without noise, and none
    # with a pixel of it (0.05 deg); these seeds' noise crosses pursuit's set on the estimate
    path = PAPER / "sinusoid-0.45hz.toml"
    sc = oculomotor.load_scenario(path, {"camera.noise_deg": 0.05, "scenario.seed": seed})
    res = oculomotor.simulate(sc, stream=None)
    assert len(res.saccades("left")) == 0 and res.in_window_fraction("left") >= 0.99
    # deciding on the estimate alone, the same noise ends pursuit
    from oculomotor.automaton.eye import tracker

    monkeypatch.setattr(tracker, "DOUBT_SIGMA", 0.0)
    res = oculomotor.simulate(sc, stream=None)
    assert len(res.saccades("left")) >= 1


@pytest.mark.parametrize("seed", [5, 6])
def test_a_noisy_acceleration_is_not_extrapolated_across_the_latency(seed, monkeypatch):
    # Fig. 4 at 0.45 Hz with everything a real camera does at once: 0.05 deg of noise, two
    # frames of latency, 10 % dropouts, 1 % false detections 3 deg off
    path = PAPER / "sinusoid-0.45hz.toml"
    real = {
        "camera.noise_deg": 0.05,
        "camera.latency_frames": 2,
        "camera.dropout_probability": 0.1,
        "camera.outlier_probability": 0.01,
        "camera.outlier_deg": 3.0,
        "scenario.seed": seed,
    }
    sc = oculomotor.load_scenario(path, real)
    res = oculomotor.simulate(sc, stream=None)
    assert res.in_window_fraction("left") >= 0.9 and not res.lost("left")
    # predicted across the latency with the raw acceleration estimate, it holds much less
    from oculomotor.automaton.eye import tracker

    monkeypatch.setattr(tracker, "_shrunk_accel", lambda k: k)
    raw = oculomotor.simulate(sc, stream=None)
    assert raw.in_window_fraction("left") < 0.85
