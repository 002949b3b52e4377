"""The vision core: rendered frames, the target detector, frame sources.

Accuracy is asserted as an RMS over Hypothesis-drawn cases (each case must also be found);
rejection as zero false positives over cluttered frames with distractors and no target.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oculomotor.errors import ConfigError, SimulationError
from oculomotor.models.head import CameraSpec
from oculomotor.models.kinematics import Pinhole
from oculomotor.vision import (
    Background,
    Detector,
    DeviceSource,
    Disc,
    FrameSource,
    Renderer,
    SyntheticSource,
    VideoFileSource,
    bench_detection,
    open_source,
)
from oculomotor.vision import sources as sources_module
from oculomotor.vision.render import CLUTTER_MIN_GREY

W, H = 640, 480
PIN = Pinhole(W, H, math.radians(60.0))
F = PIN.focal_px
KINDS = ("uniform", "gradient", "texture", "clutter")
SETTINGS = settings(derandomize=True, max_examples=120, deadline=None, database=None)

_renderers: dict[tuple[str, int, float], Renderer] = {}


def renderer(kind: str = "uniform", seed: int = 0, noise: float = 2.0, rng: int = 0) -> Renderer:
    """A cached renderer (its noise bank is costly), its generator reseeded with ``rng``."""
    key = (kind, seed, noise)
    if key not in _renderers:
        _renderers[key] = Renderer(PIN, Background(kind, seed=seed), noise_std=noise, rng=0)
    ren = _renderers[key]
    ren.rng = np.random.default_rng(rng)
    return ren


def target_at(u: float, v: float, r_px: float, **kw: object) -> Disc:
    d_psi, d_theta = PIN.angles_from_pixel(u, v)
    return Disc(d_psi, d_theta, math.atan(r_px / F), **kw)  # type: ignore[arg-type]


@st.composite
def inside_targets(draw: st.DrawFn) -> tuple[float, float, float, str, int, int]:
    """``(u, v, r, background kind, background seed, noise seed)``, the disc inside the frame."""
    r = draw(st.floats(4.0, 20.0))
    u = draw(st.floats(r + 1.0, W - r - 1.0))
    v = draw(st.floats(r + 1.0, H - r - 1.0))
    return u, v, r, draw(st.sampled_from(KINDS)), draw(st.integers(0, 2)), draw(st.integers(0, 999))


def rms(errors: list[float]) -> float:
    return math.sqrt(sum(e * e for e in errors) / len(errors))


def pixel_errors(noise: float) -> list[float]:
    errors: list[float] = []

    @SETTINGS
    @given(case=inside_targets())
    def run(case: tuple[float, float, float, str, int, int]) -> None:
        u, v, r, kind, seed, rng = case
        frame = renderer(kind, seed, noise, rng).render([target_at(u, v, r)])
        det = Detector(PIN).detect(frame)
        assert det is not None, f"target at ({u}, {v}) r={r} on {kind} not found"
        errors.append(math.hypot(det.u_px - u, det.v_px - v))

    run()
    return errors


# -- accuracy ---------------------------------------------------------------------------------


def test_rms_error_noise_free() -> None:
    errors = pixel_errors(0.0)
    assert len(errors) >= 100
    assert rms(errors) <= 0.25, f"RMS {rms(errors):.3f} px, worst {max(errors):.3f} px"


def test_rms_error_default_noise() -> None:
    errors = pixel_errors(Renderer(PIN).noise_std)
    assert len(errors) >= 100
    assert rms(errors) <= 1.0, f"RMS {rms(errors):.3f} px, worst {max(errors):.3f} px"


def test_round_trip_through_the_pinhole() -> None:
    """Render at known image errors, detect, convert back: the angles agree to a pixel's worth
    of accuracy (0.5 px over the focal length; an angle changes by at most 1/f per pixel)."""
    half_h = math.atan((W / 2 - 25) / F)
    half_v = math.atan((H / 2 - 25) / F)
    tol = 0.5 / F
    errors: list[float] = []

    @SETTINGS
    @given(
        d_psi=st.floats(-half_h, half_h),
        d_theta=st.floats(-half_v * 0.9, half_v * 0.9),
        r_px=st.floats(4.0, 15.0),
        rng=st.integers(0, 999),
    )
    def run(d_psi: float, d_theta: float, r_px: float, rng: int) -> None:
        disc = Disc(d_psi, d_theta, math.atan(r_px / F))
        det = Detector(PIN).detect(renderer("texture", 1, 2.0, rng).render([disc]))
        assert det is not None
        assert abs(det.d_psi_rad - d_psi) <= tol
        assert abs(det.d_theta_rad - d_theta) <= tol
        errors.append(math.hypot(det.d_psi_rad - d_psi, det.d_theta_rad - d_theta))

    run()
    assert rms(errors) <= 0.25 / F


def test_image_error_signs() -> None:
    """Left of and above the centre is positive ``d_psi`` and ``d_theta``."""
    cx, cy = PIN.center_px
    det = Detector(PIN).detect(renderer(noise=0.0).render([target_at(cx - 100.0, cy - 50.0, 8.0)]))
    assert det is not None
    assert det.u_px < cx and det.v_px < cy
    assert det.d_psi_rad > 0.0 and det.d_theta_rad > 0.0


# -- rendering --------------------------------------------------------------------------------


@pytest.mark.parametrize(("u", "v", "r"), [(320.0, 240.0, 6.0), (100.37, 411.81, 9.3)])
def test_rendered_disc_is_exact(u: float, v: float, r: float) -> None:
    """Anti-aliased with its true sub-pixel centre: the darkness' centroid is the centre and
    its sum the disc's area."""
    frame = renderer(noise=0.0).render([target_at(u, v, r)]).astype(np.float64)
    dark = (170.0 - frame) / 170.0
    ys, xs = np.mgrid[0:H, 0:W]
    area = dark.sum()
    assert area == pytest.approx(math.pi * r * r, rel=0.01)
    assert (dark * (xs + 0.5)).sum() / area == pytest.approx(u, abs=0.01)
    assert (dark * (ys + 0.5)).sum() / area == pytest.approx(v, abs=0.01)
    assert ((dark > 0.0) & (dark < 1.0)).any()  # edge pixels partly covered


def test_render_shape_noise_clipping_and_skipping() -> None:
    ren = renderer(noise=2.0, rng=3)
    empty = ren.render([])
    assert empty.dtype == np.uint8 and empty.shape == (H, W)
    assert float(empty.std()) == pytest.approx(2.0, rel=0.1)
    assert float(empty.mean()) == pytest.approx(170.0, abs=0.2)
    quiet = renderer(noise=0.0)
    assert (quiet.render([]) == 170).all()
    behind = Disc(2.5, 0.0, 0.05)  # behind the camera
    outside = target_at(-50.0, 240.0, 10.0)  # wholly left of the frame
    assert (quiet.render([behind, outside]) == 170).all()
    cut = quiet.render([target_at(3.0, 240.0, 10.0)])  # half out of the frame: drawn clipped
    assert cut[240, 0] == 0 and cut[240, 11] == 0 and cut[240, 14] == 170


def test_background_kinds() -> None:
    for kind in KINDS:
        img = Background(kind, seed=4).image(W, H)
        assert img.shape == (H, W) and img.dtype == np.float32
        assert float(img.min()) >= CLUTTER_MIN_GREY - 0.5
        assert float(img.mean()) == pytest.approx(170.0, abs=25.0)
        assert img is Background(kind, seed=4).image(W, H)  # cached
    assert np.ptp(Background("uniform").image(W, H)) == 0.0
    for kind in ("gradient", "texture", "clutter"):
        assert np.ptp(Background(kind).image(W, H)) > 30.0
    a, b = Background("clutter", seed=1).image(W, H), Background("clutter", seed=2).image(W, H)
    assert not np.array_equal(a, b)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"kind": "stripes"}, "camera.background.kind"),
        ({"level": 300.0}, "camera.background.level"),
        ({"level": "grey"}, "camera.background.level"),
        ({"contrast": -1.0}, "camera.background.contrast"),
        ({"level": 90.0, "contrast": 60.0, "kind": "texture"}, "camera.background"),
        ({"level": 240.0, "contrast": 60.0, "kind": "gradient"}, "camera.background"),
        ({"seed": 1.5}, "camera.background.seed"),
    ],
)
def test_background_validation(kwargs: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError) as err:
        Background(**kwargs)  # type: ignore[arg-type]
    assert err.value.key == key
    assert "expected" in str(err.value)


def test_renderer_validation() -> None:
    with pytest.raises(ConfigError) as err:
        Renderer(PIN, noise_std=-1.0)
    assert err.value.key == "camera.noise_std" and "-1.0" in str(err.value)
    ren = renderer(noise=0.0)
    with pytest.raises(ConfigError, match="distractor disc"):
        ren.render([Disc(0.0, 0.0, 0.02, level=10.0, kind="distractor")])
    with pytest.raises(ConfigError, match="target to be a disc"):
        ren.render([Disc(0.0, 0.0, 0.02, shape="square")])
    with pytest.raises(ConfigError, match="angular radius"):
        ren.render([Disc(0.0, 0.0, -0.02)])
    with pytest.raises(ConfigError) as err:
        ren.render([Disc(0.0, 0.0, 0.02, kind="decoy")])
    assert err.value.key == "discs[0]"


def test_camera_spec_builds_a_renderer_and_detector() -> None:
    cam = CameraSpec(30.0, 320, 240, math.radians(50.0))
    pin = Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
    frame = Renderer(pin, rng=1).render([Disc(0.05, -0.03, 0.02)])
    det = Detector(pin).detect(frame)
    assert det is not None
    assert det.d_psi_rad == pytest.approx(0.05, abs=1.0 / pin.focal_px)
    assert det.d_theta_rad == pytest.approx(-0.03, abs=1.0 / pin.focal_px)


# -- rejection --------------------------------------------------------------------------------


def distractors(
    rng: np.random.Generator, n: int, keep_clear: list[tuple[float, float, float]]
) -> list[Disc]:
    """``n`` distractors anywhere (partly outside the frame too), clear of ``keep_clear``:
    dark squares at any rotation, dark rings, lighter discs."""
    out: list[Disc] = []
    placed = list(keep_clear)
    while len(out) < n:
        shape = ("square", "ring", "disc")[int(rng.integers(0, 3))]
        r = float(rng.uniform(3.0, 25.0))
        u, v = float(rng.uniform(-r, W + r)), float(rng.uniform(-r, H + r))
        if any(math.hypot(u - pu, v - pv) < 1.5 * (r + pr) + 6.0 for pu, pv, pr in placed):
            continue
        placed.append((u, v, r))
        level = float(rng.uniform(85.0, 115.0)) if shape == "disc" else float(rng.uniform(0, 40))
        angle = float(rng.uniform(0.0, math.pi))
        out.append(target_at(u, v, r, level=level, kind="distractor", shape=shape, angle_rad=angle))
    return out


def test_no_false_positives_without_a_target() -> None:
    rng = np.random.default_rng(11)
    detector = Detector(PIN)
    found = []
    for i in range(200):
        kind = KINDS[i % 4]
        ren = renderer(kind, i % 3, 2.0, i)
        frame = ren.render(distractors(rng, int(rng.integers(0, 9)), []))
        det = detector.detect(frame)
        if det is not None:
            found.append((i, kind, det))
    assert found == []


def test_target_found_among_distractors() -> None:
    rng = np.random.default_rng(12)
    detector = Detector(PIN)
    errors = []
    for i in range(60):
        r = float(rng.uniform(4.0, 20.0))
        u, v = float(rng.uniform(r + 1, W - r - 1)), float(rng.uniform(r + 1, H - r - 1))
        discs = [*distractors(rng, int(rng.integers(1, 8)), [(u, v, r)]), target_at(u, v, r)]
        rng.shuffle(discs)
        det = detector.detect(renderer(KINDS[i % 4], i % 3, 2.0, i).render(discs))
        assert det is not None, f"frame {i}: target at ({u:.1f}, {v:.1f}) r={r:.1f} not found"
        errors.append(math.hypot(det.u_px - u, det.v_px - v))
        assert errors[-1] < 1.0, f"frame {i}: reported {det}, target at ({u:.1f}, {v:.1f})"
        assert det.radius_px == pytest.approx(r, abs=0.5)


def test_partial_targets_are_never_far_off() -> None:
    """Cut by the frame edge: found while about 60 % or more of the disc is in view, always
    within a pixel or so, and with less confidence than a whole disc."""
    detector = Detector(PIN)
    rng = np.random.default_rng(13)
    for i in range(80):
        r = float(rng.uniform(5.0, 20.0))
        depth = float(rng.uniform(-1.0, 1.0)) * r  # centre's distance inside the left edge
        v = float(rng.uniform(r, H - r))
        u = depth if i % 2 else W - depth
        frame = renderer(KINDS[i % 4], 0, 2.0, i).render([target_at(u, v, r)])
        det = detector.detect(frame)
        t = max(-1.0, min(1.0, depth / r))
        visible = (math.acos(-t) - (-t) * math.sqrt(1.0 - t * t)) / math.pi
        if visible >= 0.6:
            assert det is not None, f"{visible:.0%} visible target at ({u:.1f}, {v:.1f}) lost"
        if det is not None:
            assert math.hypot(det.u_px - u, det.v_px - v) <= 1.5, (u, v, r, det)
            assert det.confidence <= visible + 0.05


# -- input checks -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "frame",
    [
        np.zeros((H, W), np.float32),
        np.zeros((H, W), np.int16),
        np.zeros((H, W, 2), np.uint8),
        np.zeros((H, W, 3, 1), np.uint8),
        np.zeros((H // 2, W // 2), np.uint8),
        [[0, 1], [2, 3]],
    ],
)
def test_bad_frames(frame: object) -> None:
    with pytest.raises(ConfigError) as err:
        Detector(PIN).detect(frame)  # type: ignore[arg-type]
    assert err.value.key == "frame" and "expected" in str(err.value)


def test_bgr_frames_are_converted() -> None:
    gray = renderer(noise=0.0).render([target_at(200.3, 150.6, 7.0)])
    bgr = np.asarray(cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR), dtype=np.uint8)
    det = Detector(PIN).detect(bgr)
    assert det is not None and math.hypot(det.u_px - 200.3, det.v_px - 150.6) < 0.1


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"threshold": 0.0}, "detector.threshold"),
        ({"min_radius_px": 0.0}, "detector.min_radius_px"),
        ({"min_radius_px": 10.0, "max_radius_px": 5.0}, "detector.max_radius_px"),
        ({"min_confidence": 1.5}, "detector.min_confidence"),
        ({"max_candidates": 0}, "detector.max_candidates"),
    ],
)
def test_detector_validation(kwargs: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError) as err:
        Detector(PIN, **kwargs)  # type: ignore[arg-type]
    assert err.value.key == key


def test_blank_frame_is_not_found() -> None:
    assert Detector(PIN).detect(np.full((H, W), 170, np.uint8)) is None
    assert Detector(PIN).detect(np.zeros((H, W), np.uint8)) is None  # all dark: no disc


# -- sources ----------------------------------------------------------------------------------


def _write_video(path: Path, frames: list[np.ndarray]) -> bool:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 30.0, (W, H))
    if not writer.isOpened():
        return False
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path.is_file() and path.stat().st_size > 0


def test_video_file_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(14)
    truth = []
    frames = []
    for i in range(6):
        r = float(rng.uniform(5.0, 18.0))
        u, v = float(rng.uniform(r + 2, W - r - 2)), float(rng.uniform(r + 2, H - r - 2))
        truth.append((u, v))
        frames.append(renderer(KINDS[i % 4], 0, 2.0, i).render([target_at(u, v, r)]))
    path = tmp_path / "clip.avi"
    if not _write_video(path, frames):
        pytest.skip("no OpenCV video writer for MJPG in .avi on this machine")
    detector = Detector(PIN)
    with VideoFileSource(path) as src:
        assert isinstance(src, FrameSource)
        assert src.name == str(path)
        got = []
        while (frame := src.read()) is not None:
            assert frame.dtype == np.uint8 and frame.shape == (H, W)
            got.append(detector.detect(frame))
        assert src.read() is None
    assert len(got) == len(truth)
    for det, (u, v) in zip(got, truth, strict=True):
        assert det is not None
        assert math.hypot(det.u_px - u, det.v_px - v) < 0.5
    with VideoFileSource(path, gray=False) as src:
        first = src.read()
        assert first is not None and first.shape == (H, W, 3)
        assert src.frame_rate_hz == pytest.approx(30.0)


def test_missing_and_garbage_files(tmp_path: Path) -> None:
    missing = tmp_path / "nope.avi"
    with pytest.raises(ConfigError) as err:
        VideoFileSource(missing)
    assert str(missing) in str(err.value) and err.value.key == "source"
    garbage = tmp_path / "garbage.avi"
    garbage.write_bytes(np.random.default_rng(0).bytes(20000))
    with pytest.raises(ConfigError) as err:
        VideoFileSource(garbage)
    assert str(garbage) in str(err.value) and "decode" in str(err.value)
    with pytest.raises(ConfigError) as err:
        open_source(str(tmp_path))  # a directory
    assert str(tmp_path) in str(err.value)
    with pytest.raises(ConfigError):
        open_source("  ")


def test_devices_that_cannot_open() -> None:
    with pytest.raises(ConfigError) as err:
        DeviceSource(97)
    assert "camera device 97" in str(err.value) and err.value.key == "source"
    with pytest.raises(ConfigError) as err:
        open_source("/dev/no-such-video")
    assert "/dev/no-such-video" in str(err.value)
    with pytest.raises(ConfigError):
        DeviceSource(-1)
    with pytest.raises(ConfigError):
        DeviceSource(0, width=0)


class _FakeCapture:
    """A camera that delivers ``frames`` frames, then read failures."""

    frames = 2

    def __init__(self, spec: object) -> None:
        self.spec = spec
        self.left = self.frames
        self.props: dict[int, float] = {}
        self.released = False

    def isOpened(self) -> bool:  # noqa: N802 - OpenCV's name
        return True

    def read(self) -> tuple[bool, np.ndarray | None]:
        if self.left == 0:
            return False, None
        self.left -= 1
        return True, np.full((H, W, 3), 170, np.uint8)

    def set(self, prop: int, value: float) -> bool:
        self.props[prop] = value
        return True

    def get(self, prop: int) -> float:
        return self.props.get(prop, 0.0)

    def release(self) -> None:
        self.released = True


def test_device_read_failure_mid_stream(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sources_module.cv2, "VideoCapture", _FakeCapture)
    src = open_source("3", width=W, height=H)
    assert isinstance(src, DeviceSource)
    assert src.name == "camera device 3"
    with src:
        assert src.read().shape == (H, W)
        assert src.read().shape == (H, W)
        with pytest.raises(SimulationError, match="camera device 3"):
            src.read()
    with pytest.raises(SimulationError):
        src.read()  # closed


def test_device_without_first_frame(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_FakeCapture, "frames", 0)
    monkeypatch.setattr(sources_module.cv2, "VideoCapture", _FakeCapture)
    with pytest.raises(ConfigError, match="camera device 0"):
        open_source(0)


def test_synthetic_source() -> None:
    ren = renderer(noise=0.0)
    detector = Detector(PIN)
    with SyntheticSource(ren, lambda i: [target_at(100.0 + 10 * i, 200.0, 6.0)], frames=3) as src:
        assert isinstance(src, FrameSource)
        us = []
        while (frame := src.read()) is not None:
            det = detector.detect(frame)
            assert det is not None
            us.append(det.u_px)
    assert us == pytest.approx([100.0, 110.0, 120.0], abs=0.05)
    assert src.read() is None


# -- speed ------------------------------------------------------------------------------------


def test_bench_detection_reports_accuracy() -> None:
    """The benchmark's own accuracy figures (its speed is printed by ``oculomotor bench``,
    not asserted here)."""
    figures = bench_detection(frames=40)
    small, large = figures["640x480"], figures["1024x768"]
    assert small["missed"] == 0 and large["missed"] == 0
    assert small["rms_px"] < 0.25 and large["rms_px"] < 0.25
    assert small["frames_per_s"] > 0 and large["frames_per_s"] > 0
