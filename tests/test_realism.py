"""What a real camera and a real unit do (issue 22, items 1-2): latency, dropouts, outliers,
motion blur, and a unit unlike its model, each held against an independent computation.

The keys' refusals (file and Python, naming the key) are in ``tests/test_values_agree.py``,
which covers every declared value, these included.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.automaton.chart import Mode
from oculomotor.automaton.eye import AxisState, Command, EyeState
from oculomotor.errors import ConfigError
from oculomotor.models import kinematics as kin
from oculomotor.scenario.model import ActuatorSpec, CameraKind, CameraMode
from oculomotor.sim.actuator import TrueUnit, simulated_unit
from oculomotor.sim.camera import CameraEffects
from oculomotor.sim.metrics import summary, unit_motion, within_unit_limits
from oculomotor.sim.parts import EyePose, IdealSource, Scene, SimClock, SimulatedUnit
from oculomotor.sim.run import build_rig, run_rig
from oculomotor.vision.detect import Detector
from oculomotor.vision.render import Background, Disc, Renderer

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml"
SC = oculomotor.load_scenario(PAPER)
CAM = SC.plant.camera
PIN = kin.Pinhole(CAM.width_px, CAM.height_px, CAM.fov_h_rad)
MOUNT = SC.eyes[0].mount
R = dataclasses.replace


def _frames(n: int, seed: int = 0) -> list[tuple]:
    """``n`` frames of the paper scenario's scene, each from a different pose near it."""
    scene = Scene(SC.targets)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        at = scene.at(k * CAM.period_s)
        pose = EyePose(MOUNT, float(rng.uniform(-0.1, 0.1)), float(rng.uniform(-0.05, 0.05)))
        out.append((at, pose))
    return out


def _effects(mode: CameraMode, noise: float = 0.0, seed: int = 1) -> CameraEffects:
    ideal = IdealSource(PIN, noise, np.random.default_rng(seed))
    return CameraEffects(ideal, mode, seed=seed, eye_index=0)


def _as_array(obs: list) -> np.ndarray:
    return np.array([(math.nan, math.nan) if o is None else tuple(o) for o in obs])


# ------------------------------------------------------------------ camera
@pytest.mark.parametrize("latency", [1, 2, 5])
def test_latency_delivers_the_frame_taken_latency_frames_ago(latency):
    frames = _frames(40)
    cam = _effects(CameraMode(latency_frames=latency))
    ideal = IdealSource(PIN, 0.0, np.random.default_rng(0))
    for k, (scene, pose) in enumerate(frames):
        got = cam.observe(scene, pose)
        if k < latency:
            assert got is None
        else:
            assert got == ideal.observe(*frames[k - latency])  # exactly


def test_a_lazy_source_processes_the_old_frame_only_when_asked():
    calls = []

    class Lazy:
        lazy = True

        def observe(self, scene, pose):
            calls.append(scene.time_s)
            return IdealSource(PIN, 0.0, np.random.default_rng(0)).observe(scene, pose)

    cam = CameraEffects(Lazy(), CameraMode(latency_frames=2), seed=1, eye_index=0)
    frames = _frames(6)
    thunks = [cam.capture(*f) for f in frames]
    assert thunks[:2] == [None, None] and not calls
    assert all(callable(t) for t in thunks[2:])
    thunks[4]()  # the eye takes frame 4 in: frame 2 is processed, nothing else
    assert calls == [frames[2][0].time_s]


def test_dropout_fraction_is_binomial():
    p, n = 0.3, 4000
    cam = _effects(CameraMode(dropout_probability=p))
    ideal = IdealSource(PIN, 0.0, np.random.default_rng(0))
    frames = _frames(n)
    seen = [ideal.observe(*f) for f in frames]
    got = [cam.observe(*f) for f in frames]
    assert all(g is None or g == s for g, s in zip(got, seen, strict=True))
    visible = sum(s is not None for s in seen)
    dropped = sum(g is None and s is not None for g, s in zip(got, seen, strict=True))
    sigma = math.sqrt(visible * p * (1 - p))
    assert abs(dropped - p * visible) < 4 * sigma, (dropped, visible)


def test_outliers_lie_outlier_deg_from_the_truth():
    p, n, r = 0.2, 3000, math.radians(3.0)
    cam = _effects(CameraMode(outlier_probability=p, outlier_rad=r))
    ideal = IdealSource(PIN, 0.0, np.random.default_rng(0))
    frames = _frames(n)
    outliers, visible, angles = 0, 0, []
    for f in frames:
        truth, got = ideal.observe(*f), cam.observe(*f)
        if truth is None:
            assert got is None
            continue
        visible += 1
        d = (got.d_psi_rad - truth.d_psi_rad, got.d_theta_rad - truth.d_theta_rad)
        if got != truth:
            outliers += 1
            assert math.hypot(*d) == pytest.approx(r, rel=1e-9)
            angles.append(math.atan2(d[1], d[0]))
    assert abs(outliers - p * visible) < 4 * math.sqrt(visible * p * (1 - p))
    # a uniformly random direction: every quadrant gets its share
    counts = np.histogram(angles, bins=4, range=(-math.pi, math.pi))[0]
    assert counts.min() > 0.6 * outliers / 4


def test_same_seed_identical_and_one_effect_leaves_the_others_draws():
    frames = _frames(600)
    noise = math.radians(0.05)
    both = CameraMode(dropout_probability=0.2, outlier_probability=0.1)
    first, second = _effects(both, noise), _effects(both, noise)
    a = _as_array([first.observe(*f) for f in frames])
    b = _as_array([second.observe(*f) for f in frames])
    np.testing.assert_array_equal(a, b)
    # outliers alone: the same outliers and the same noise on every frame the dropout kept
    alone = _effects(CameraMode(outlier_probability=0.1), noise)
    c = _as_array([alone.observe(*f) for f in frames])
    kept = ~np.isnan(b[:, 0])
    np.testing.assert_array_equal(b[kept], c[kept])
    # dropout alone: the noise draws as with no effect at all
    plain = IdealSource(PIN, noise, np.random.default_rng(1))
    d = _as_array([plain.observe(*f) for f in frames])
    drop = _effects(CameraMode(dropout_probability=0.2), noise)
    e = _as_array([drop.observe(*f) for f in frames])
    kept = ~np.isnan(e[:, 0])
    np.testing.assert_array_equal(e[kept], d[kept])
    assert kept.sum() < (~np.isnan(d[:, 0])).sum()


def test_a_run_with_every_camera_effect_is_deterministic():
    over = {
        "camera.noise_deg": 0.05,
        "camera.latency_frames": 2,
        "camera.dropout_probability": 0.1,
        "camera.outlier_probability": 0.05,
        "scenario.duration_s": 2.0,
    }
    sc = oculomotor.load_scenario(PAPER, over)
    a, b = (oculomotor.simulate(sc, backend="online", stream=None) for _ in range(2))
    for name, arr in a.eyes["left"].arrays().items():
        np.testing.assert_array_equal(arr, b.eyes["left"].arrays()[name], err_msg=name)
    # the first two frames reach the eye as nothing
    assert not a.eyes["left"].visible[:2].any()


# ------------------------------------------------------------------ motion blur
def test_a_blurred_disc_is_found_at_the_middle_of_its_path():
    renderer = Renderer(PIN, Background("uniform", 170.0, 0.0), noise_std=0.0, rng=0)
    detector = Detector(PIN)
    radius = math.radians(1.0)
    end = (math.radians(2.0), math.radians(-1.0))
    path = (math.radians(-1.5), math.radians(0.5))  # where it was when the exposure began
    sharp = detector.detect(renderer.render([Disc(*end, radius)]))
    blurred = detector.detect(renderer.render([Disc(*end, radius, 0.0, "target", "disc", 0.0,
                                                    *path)]))  # fmt: skip
    assert sharp is not None and blurred is not None
    assert sharp.d_psi_rad == pytest.approx(end[0], abs=math.radians(0.02))
    mid = (end[0] + path[0] / 2, end[1] + path[1] / 2)
    assert blurred.d_psi_rad == pytest.approx(mid[0], abs=math.radians(0.05))
    assert blurred.d_theta_rad == pytest.approx(mid[1], abs=math.radians(0.05))


def test_rendered_runs_with_an_exposure_still_find_the_target(default_law_cache):
    path = ROOT / "scenarios" / "rendered" / "sinusoid-0.60hz.toml"
    sc = oculomotor.load_scenario(path, {"camera.exposure_ms": 20.0, "scenario.duration_s": 3.0})
    res = oculomotor.simulate(sc, stream=None)
    tr = res.eyes["left"]
    pursuit = tr.mode == Mode.SMOOTH_PURSUIT.value
    assert tr.visible[pursuit].mean() > 0.95  # the detector finds the smeared target
    assert not res.lost("left")


def test_an_exposure_needs_rendered_frames_and_one_frame_at_most():
    with pytest.raises(ConfigError, match="exposure_ms") as info:
        R(SC, camera=CameraMode(exposure_s=0.01))
    assert info.value.key == "camera.exposure_ms"
    rendered = CameraMode(kind=CameraKind.RENDERED, exposure_s=0.05)  # 50 ms > 33 ms
    with pytest.raises(ConfigError, match="one frame") as info:
        R(SC, camera=rendered)
    assert info.value.key == "camera.exposure_ms"


# ------------------------------------------------------------------ the unit
TS = CAM.period_s
START = EyeState(AxisState(0.0, 0.0), AxisState(0.0, 0.0))
FAR = EyeState(AxisState(-1.0, 0.0), AxisState(0.5, 0.0))  # room to run (pan +, tilt -)


def _drive(unit, commands: list[tuple[float, float]]) -> np.ndarray:
    """The unit's reported (pan, pan rate, tilt, tilt rate) before each command."""
    out = []
    for up, ut in commands:
        (pa, pr), (ta, tr) = unit.state()
        out.append((pa, pr, ta, tr))
        unit.apply(Command(Mode.SACCADE, up, ut, -1, -1))
    return np.array(out)


def _bang(n: int = 40) -> list[tuple[float, float]]:
    """Full speed one way, then the other: the unit runs into its rate and acceleration (from
    :data:`FAR`, never into a hard stop)."""
    return [(10.0, -10.0)] * (n // 2) + [(-10.0, 10.0)] * (n - n // 2)


def test_positions_are_quantised_to_the_resolution():
    step = math.radians(0.0514286)
    unit = TrueUnit(SC.plant, ActuatorSpec(resolution_rad=step), TS, START)
    x = _drive(unit, [(math.radians(7.0), math.radians(-3.0))] * 60)
    for col in (0, 2):
        steps = x[:, col] / step
        np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    assert len(np.unique(np.round(x[:, 0] / step))) > 10  # it moved, step by step


@pytest.mark.parametrize(("accel", "rate"), [(0.7, 0.8), (1.2, 0.5)])
def test_rate_and_acceleration_are_clamped_at_the_scaled_bounds(accel, rate):
    unit = TrueUnit(SC.plant, ActuatorSpec(accel_scale=accel, rate_scale=rate), TS, FAR)
    x = _drive(unit, _bang())
    for col, axis in ((1, SC.plant.pan), (3, SC.plant.tilt)):
        top = axis.max_rate_rad_s * rate
        a_top = axis.max_accel_rad_s2 * accel
        r = np.abs(x[:, col])
        stop = np.isin(x[1:, col - 1], (axis.angle_min_rad, axis.angle_max_rad))  # hard stop
        a = (np.abs(np.diff(x[:, col])) / TS)[~stop]
        assert r.max() <= top * (1 + 1e-12) and r.max() >= top * (1 - 1e-2)  # the lag nears it
        assert a.max() <= a_top * (1 + 1e-9) and a.max() >= a_top * (1 - 1e-6)


@pytest.mark.parametrize("delay", [1, 3])
def test_a_command_delay_shifts_the_response_by_exactly_that_many_frames(delay):
    start = EyeState(AxisState(0.1, 0.0), AxisState(-0.05, 0.0))  # at rest: it holds still
    cmds = [(0.2, -0.1)] * 5 + _bang(60)
    plain = _drive(SimulatedUnit(SC.plant, TS, start), cmds)
    late = _drive(TrueUnit(SC.plant, ActuatorSpec(command_delay_frames=delay), TS, start), cmds)
    np.testing.assert_array_equal(late[delay:], plain[: len(plain) - delay])


def test_the_default_spec_is_the_plain_unit():
    assert type(simulated_unit(SC.plant, ActuatorSpec(), TS, START)) is SimulatedUnit
    assert type(simulated_unit(SC.plant, ActuatorSpec(lag_scale=2.0), TS, START)) is TrueUnit


def test_within_unit_limits_fails_on_a_unit_driven_beyond_them():
    sc = oculomotor.load_scenario(PAPER, {"actuator.accel_scale": 0.5, "actuator.rate_scale": 0.8})
    laws = oculomotor.sim.run.scenario_laws(sc, "online", stream=None)
    res = oculomotor.simulate(sc, laws=laws, stream=None)
    assert within_unit_limits(sc, res, "left")  # the true unit keeps its own bounds
    motion = unit_motion(sc, res, "left")
    assert motion["max_accel_deg_s2"] <= 150.0 * (1 + 1e-6)
    # the plant's own unit (300 deg/s^2) in place of the true one (150) breaks them
    start = oculomotor.sim.run.start_states(sc)["left"][0]
    rig = build_rig(sc, laws, actuators={"left": SimulatedUnit(sc.plant, TS, start)})
    beyond = run_rig(rig, SimClock(rig.period_s, rig.n_ticks)).result
    assert unit_motion(sc, beyond, "left")["max_accel_deg_s2"] > 200.0
    assert not within_unit_limits(sc, beyond, "left")
    out = summary(sc, beyond, [])
    assert set(out["eyes"]["left"]) >= {"max_rate_deg_s", "max_accel_deg_s2"}


def test_lag_scale_is_refused_without_a_servo():
    chameleon = oculomotor.load_scenario(ROOT / "scenarios" / "chameleon" / "sinusoid-0.20hz.toml")
    assert chameleon.plant.pan.kind.value == "double_integrator"
    with pytest.raises(ConfigError) as info:
        R(chameleon, actuator=ActuatorSpec(lag_scale=2.0))
    assert info.value.key == "actuator.lag_scale"
