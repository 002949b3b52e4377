"""What a run is: head, behaviour, eyes, targets, duration, seed, expectations."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from oculomotor import values as v
from oculomotor.arguments import described, expect_sequence
from oculomotor.automaton.chart import Mode, Region, check_eye_names
from oculomotor.automaton.config import Behavior
from oculomotor.errors import ConfigError
from oculomotor.models.head import EyePlant, Head, HeadEye, Mount
from oculomotor.models.trajectory import Target
from oculomotor.values import CameraKind, StartMode

MIN_CLEARANCE_M = 0.01  # a target never comes nearer an eye than this
# a range written exactly at the clearance (0.05 m eye, 0.06 m range) is accepted: the
# subtraction's rounding (0.06 - 0.05 = 0.00999...) is not a nearer target
_CLEARANCE_TOLERANCE_M = 1e-9
MIN_TICKS = 3  # the metrics difference the target's angle (np.gradient needs two samples)
MAX_DURATION_S = 4 * 3600.0  # the trace is kept in memory: ~0.5 KB per eye and tick
# eye-frames of one run (duration x frame rate x eyes): the trace of every one is kept in
# memory (112 B of arrays each, more while a chunk is Python rows), so a 10 kHz camera for 4 h
# (144 M frames, 16 GB) is refused before any work; 8 eyes at 30 Hz for 4 h (3.5 M) is not
MAX_EYE_FRAMES = 4_000_000


@dataclass(frozen=True)
class EyeSpec:
    """One eye of a scenario: its name, mount (``position_m`` : (3,) in the head frame, X
    forward, Y left, Z up; ``rest_rad``: the head-frame azimuth and elevation its unit
    faces at pan = tilt = 0), how it starts and its initial pose (unit frame)."""

    name: str
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: StartMode = StartMode.ON_TARGET
    pan_rad: float = 0.0
    tilt_rad: float = 0.0
    rest_rad: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        v.EYE_NAME.check(self.name)
        if not self.name:
            raise ConfigError("expected a non-empty string, got ''", key=v.EYE_NAME.key)
        v.EYE_START.check(self.start)
        v.EYE_PAN.check(self.pan_rad)
        v.EYE_TILT.check(self.tilt_rad)
        self.mount  # noqa: B018 -- checks position_m and rest_deg (EYE_POSITION, EYE_REST)

    @property
    def mount(self) -> Mount:
        return Mount(self.position_m, self.rest_rad)


@dataclass(frozen=True)
class CameraMode:
    """How the eyes measure: ``kind`` of source; for ``ideal``, Gaussian noise on the image
    errors (rad, per axis); for ``rendered``, the frames' background (kind, mean grey level,
    contrast), the sensor noise (grey levels), the number of distractors placed around the
    head and the detector's minimum confidence (:mod:`oculomotor.vision`).

    What a real camera does, for both kinds (:mod:`oculomotor.sim.camera`): the observation
    reaching the eye at frame k shows frame ``k - latency_frames``; a frame has no detection
    with ``dropout_probability``, and a false one ``outlier_rad`` from the truth with
    ``outlier_probability``; a rendered frame is exposed over ``exposure_s`` (motion blur).
    The defaults are a perfect camera."""

    kind: CameraKind = CameraKind.IDEAL
    noise_rad: float = 0.0
    background: str = "texture"
    background_level: float = 170.0
    background_contrast: float = 60.0
    sensor_noise: float = 2.0
    distractors: int = 0
    min_confidence: float = 0.5
    latency_frames: int = 0
    dropout_probability: float = 0.0
    outlier_probability: float = 0.0
    outlier_rad: float = math.radians(3.0)
    exposure_s: float = 0.0

    @property
    def realistic(self) -> bool:
        """Whether any effect beyond the noise is on (else the sources run unwrapped)."""
        return bool(
            self.latency_frames
            or self.dropout_probability
            or self.outlier_probability
            or self.exposure_s
        )

    def __post_init__(self) -> None:
        v.CAMERA_KIND.check(self.kind)
        v.CAMERA_NOISE.check(self.noise_rad)
        v.CAMERA_BACKGROUND.check(self.background)
        v.CAMERA_BACKGROUND_LEVEL.check(self.background_level)
        v.CAMERA_BACKGROUND_CONTRAST.check(self.background_contrast)
        v.CAMERA_SENSOR_NOISE.check(self.sensor_noise)
        v.CAMERA_DISTRACTORS.check(self.distractors)
        v.CAMERA_MIN_CONFIDENCE.check(self.min_confidence)
        v.CAMERA_LATENCY.check(self.latency_frames)
        v.CAMERA_DROPOUT.check(self.dropout_probability)
        v.CAMERA_OUTLIER.check(self.outlier_probability)
        v.CAMERA_OUTLIER_DEG.check(self.outlier_rad)
        v.CAMERA_EXPOSURE.check(self.exposure_s)
        v.check_grey_range(
            self.background,
            self.background_level,
            self.background_contrast,
            key=v.CAMERA_BACKGROUND_LEVEL.key,
        )


@dataclass(frozen=True)
class ActuatorSpec:
    """The simulated unit against the plant file's model (``[actuator]``; the laws are built
    from the plant file whatever this says): its true acceleration and rate bounds over the
    modelled ones, its position step (rad; 0: continuous), the frames a command waits before
    it takes effect, and its velocity servo's time constant over the modelled one. The
    defaults are the plant exactly (:mod:`oculomotor.sim.actuator`)."""

    accel_scale: float = 1.0
    rate_scale: float = 1.0
    resolution_rad: float = 0.0
    command_delay_frames: int = 0
    lag_scale: float = 1.0

    def __post_init__(self) -> None:
        v.ACTUATOR_ACCEL_SCALE.check(self.accel_scale)
        v.ACTUATOR_RATE_SCALE.check(self.rate_scale)
        v.ACTUATOR_RESOLUTION.check(self.resolution_rad)
        v.ACTUATOR_DELAY.check(self.command_delay_frames)
        v.ACTUATOR_LAG_SCALE.check(self.lag_scale)

    @property
    def exact(self) -> bool:
        """Whether the unit is its model (every value at its default)."""
        return self == ActuatorSpec()


class Check(enum.Enum):
    """Expectation kinds of a scenario's ``[expect]`` table, checked per eye."""

    MAX_SACCADES = "max_saccades"
    MIN_SACCADES = "min_saccades"
    MIN_IN_WINDOW_FRACTION = "min_in_window_fraction"
    LOST = "lost"  # bool: the target is (true) / is not (false) lost at some point
    FINAL_MODE = "final_mode"
    MIN_SACCADE_RATE_HZ = "min_saccade_rate_hz"
    MAX_SACCADE_RATE_HZ = "max_saccade_rate_hz"
    SACCADES_NEAR_DIRECTION_CHANGES_S = "saccades_near_direction_changes_s"
    SACCADES_REACQUIRE = "saccades_reacquire"  # bool: every saccade ends back in pursuit
    LOST_AFTER_SACCADE = "lost_after_saccade"  # int k: target lost after the k-th saccade
    MAX_SACCADE_OVERSHOOT_DEG = "max_saccade_overshoot_deg"  # the camera past the target
    MAX_SACCADE_DURATION_S = "max_saccade_duration_s"
    # head checks (two eyes or more; reported once, for eye "head")
    MAX_TIME_TO_FIRST_DETECTION_S = "max_time_to_first_detection_s"
    MIN_TIME_SYNCHRONOUS_S = "min_time_synchronous_s"
    MAX_SCAN_CORRELATION = "max_scan_correlation"  # forward/backward components while both scan
    MIN_SCAN_CORRELATION = "min_scan_correlation"
    SYNCHRONOUS_SACCADES_TOGETHER = "synchronous_saccades_together"  # bool: lags 0
    MAX_RANGE_RMSE_M = "max_range_rmse_m"
    FINAL_COORDINATION = "final_coordination"
    # bool: the simulated unit's rate and acceleration stayed within its true bounds
    WITHIN_UNIT_LIMITS = "within_unit_limits"


HEAD_CHECKS = frozenset(
    (
        Check.MAX_TIME_TO_FIRST_DETECTION_S,
        Check.MIN_TIME_SYNCHRONOUS_S,
        Check.MAX_SCAN_CORRELATION,
        Check.MIN_SCAN_CORRELATION,
        Check.SYNCHRONOUS_SACCADES_TOGETHER,
        Check.MAX_RANGE_RMSE_M,
        Check.FINAL_COORDINATION,
    )
)


def _limit(check: Check, kind: v.Kind, **bounds: Any) -> v.Value:
    return v.Value(f"expect.{check.value}", kind, **bounds)


C, INT, FLT, BOOL, STR = Check, v.INT, v.FLT, v.BOOL, v.STR
# what each check's limit takes (the file schema's [expect] keys are built from these)
LIMITS: dict[Check, v.Value] = {
    C.MAX_SACCADES: _limit(C.MAX_SACCADES, INT, minimum=0),
    C.MIN_SACCADES: _limit(C.MIN_SACCADES, INT, minimum=0),
    C.MIN_IN_WINDOW_FRACTION: _limit(C.MIN_IN_WINDOW_FRACTION, FLT, **v.FRACTION),
    C.LOST: _limit(C.LOST, BOOL),
    C.FINAL_MODE: _limit(C.FINAL_MODE, STR, choices=tuple(m.label for m in Mode)),
    C.MIN_SACCADE_RATE_HZ: _limit(C.MIN_SACCADE_RATE_HZ, FLT, **v.NONNEG),
    C.MAX_SACCADE_RATE_HZ: _limit(C.MAX_SACCADE_RATE_HZ, FLT, **v.NONNEG),
    # a time window around each direction change: pursuit fails some frames after the
    # change it cannot follow, so a window of 0 could never be met
    C.SACCADES_NEAR_DIRECTION_CHANGES_S: _limit(C.SACCADES_NEAR_DIRECTION_CHANGES_S, FLT, **v.POS),
    C.SACCADES_REACQUIRE: _limit(C.SACCADES_REACQUIRE, BOOL),
    C.LOST_AFTER_SACCADE: _limit(C.LOST_AFTER_SACCADE, INT, minimum=1),
    C.MAX_SACCADE_OVERSHOOT_DEG: _limit(C.MAX_SACCADE_OVERSHOOT_DEG, FLT, **v.NONNEG),
    C.MAX_SACCADE_DURATION_S: _limit(C.MAX_SACCADE_DURATION_S, FLT, **v.NONNEG),
    C.MAX_TIME_TO_FIRST_DETECTION_S: _limit(C.MAX_TIME_TO_FIRST_DETECTION_S, FLT, **v.NONNEG),
    C.MIN_TIME_SYNCHRONOUS_S: _limit(C.MIN_TIME_SYNCHRONOUS_S, FLT, **v.NONNEG),
    C.MAX_SCAN_CORRELATION: _limit(C.MAX_SCAN_CORRELATION, FLT, minimum=-1.0, maximum=1.0),
    C.MIN_SCAN_CORRELATION: _limit(C.MIN_SCAN_CORRELATION, FLT, minimum=-1.0, maximum=1.0),
    C.SYNCHRONOUS_SACCADES_TOGETHER: _limit(C.SYNCHRONOUS_SACCADES_TOGETHER, BOOL),
    C.MAX_RANGE_RMSE_M: _limit(C.MAX_RANGE_RMSE_M, FLT, **v.NONNEG),
    C.WITHIN_UNIT_LIMITS: _limit(C.WITHIN_UNIT_LIMITS, BOOL),
    C.FINAL_COORDINATION: _limit(
        C.FINAL_COORDINATION, STR, choices=tuple(r.name.lower() for r in Region)
    ),
}
if set(LIMITS) != set(Check):
    raise RuntimeError("LIMITS must declare every Check's limit")


@dataclass(frozen=True)
class Expectation:
    """One ``[expect]`` check and its limit (checked when built, as a file's would be)."""

    check: Check
    limit: Any

    def __post_init__(self) -> None:
        if not isinstance(self.check, Check):
            raise ConfigError(
                f"expected one of {[c.value for c in Check]}, got {self.check!r}", key="expect"
            )
        LIMITS[self.check].check(self.limit)


@dataclass(frozen=True)
class Scenario:
    name: str
    duration_s: float
    seed: int
    plant: EyePlant  # every eye's unit and camera
    behavior: Behavior
    eyes: tuple[EyeSpec, ...]
    targets: tuple[Target, ...]
    camera: CameraMode = CameraMode()
    expectations: tuple[Expectation, ...] = ()
    description: str = ""
    source: str = ""
    actuator: ActuatorSpec = ActuatorSpec()  # the simulated unit against the plant's model

    def __post_init__(self) -> None:
        v.SCENARIO_NAME.check(self.name)
        if not isinstance(self.plant, EyePlant):
            raise ConfigError(f"expected an EyePlant, got {self.plant!r}", key="head.plant")
        if not isinstance(self.behavior, Behavior):
            raise ConfigError(f"expected a Behavior, got {self.behavior!r}", key="head.behavior")
        v.SEED.check(self.seed)
        self._check_collections()
        self._check_duration()
        self._check_parts()
        self._check_targets()
        self._check_expectations()
        self.build_head()  # one eye at least, unique names, valid mounts
        check_eye_names([e.name for e in self.eyes])  # as the head chart names its states
        self._check_start_poses()

    def _check_collections(self) -> None:
        """``eyes``, ``targets`` and ``expectations`` as tuples (a list is taken) of their
        records, before anything reads them (``dataclasses.replace(sc, eyes=None)`` is named
        here, not met as a ``TypeError`` inside the head's geometry)."""
        for attr, key, record, one in (
            ("eyes", "head.eyes", EyeSpec, "an EyeSpec"),
            ("targets", "targets", Target, "a Target"),
            ("expectations", "expect", Expectation, "an Expectation"),
        ):
            items = expect_sequence(getattr(self, attr), key, f"{record.__name__} records")
            for i, item in enumerate(items):
                if not isinstance(item, record):
                    raise ConfigError(f"expected {one}, got {described(item)}", key=f"{key}[{i}]")
            object.__setattr__(self, attr, items)  # frozen: the tuple of what was given

    def _check_duration(self) -> None:
        period = self.plant.camera.period_s
        d = float(v.DURATION.check(self.duration_s))
        lo, hi = MIN_TICKS * period, MAX_DURATION_S
        if not lo <= d <= hi:
            raise ConfigError(
                f"expected a duration in [{lo:g}, {hi:g}] s (at least {MIN_TICKS} frames of "
                f"{period:g} s, at most {hi / 3600:g} h), got {d:g}",
                key="scenario.duration_s",
            )
        frames = round(d / period) * len(self.eyes)
        if frames > MAX_EYE_FRAMES:
            raise ConfigError(
                f"expected at most {MAX_EYE_FRAMES:,} eye-frames in a run (its trace is kept "
                f"in memory, 112 B per eye and frame), got {frames:,} ({d:g} s at "
                f"{1 / period:g} Hz for {len(self.eyes)} eye(s), ~{frames * 112 / 1e9:.1f} GB)",
                key="scenario.duration_s",
            )

    def _check_parts(self) -> None:
        """The camera and the simulated unit: their types, and what they ask of the plant (an
        exposure within one frame; a servo lag only for a servo)."""
        if not isinstance(self.camera, CameraMode):
            raise ConfigError(f"expected a CameraMode, got {self.camera!r}", key="camera")
        if not isinstance(self.actuator, ActuatorSpec):
            raise ConfigError(f"expected an ActuatorSpec, got {self.actuator!r}", key="actuator")
        period = self.plant.camera.period_s
        if self.camera.exposure_s > 0 and self.camera.kind is not CameraKind.RENDERED:
            raise ConfigError(
                f"expected exposure_ms = 0 for a camera of kind "
                f"{self.camera.kind.value!r} (motion blur is drawn in rendered frames), got "
                f"{self.camera.exposure_s * 1e3:g}",
                key=v.CAMERA_EXPOSURE.key,
            )
        if self.camera.exposure_s > period:
            raise ConfigError(
                f"expected an exposure of at most one frame ({period * 1e3:g} ms), got "
                f"{self.camera.exposure_s * 1e3:g}",
                key=v.CAMERA_EXPOSURE.key,
            )
        servo = all(a.kind is v.AxisKind.VELOCITY_SERVO for a in (self.plant.pan, self.plant.tilt))
        if self.actuator.lag_scale != 1.0 and not servo:
            raise ConfigError(
                f"expected lag_scale = 1 for a plant whose axes are not velocity servos (no "
                f"lag to scale), got {self.actuator.lag_scale:g}",
                key=v.ACTUATOR_LAG_SCALE.key,
            )

    def _check_targets(self) -> None:
        """Every target clear of the eyes, smaller than its clearance, and slower than half the
        frame rate."""
        if not self.targets:
            raise ConfigError("expected at least one target", key="targets")
        reach = max((math.hypot(*e.position_m) for e in self.eyes), default=0.0)
        nyquist = 0.5 / self.plant.camera.period_s
        for i, target in enumerate(self.targets):
            if not isinstance(target, Target):
                raise ConfigError(f"expected a Target, got {target!r}", key=f"targets[{i}]")
            if target.range_m - reach < MIN_CLEARANCE_M - _CLEARANCE_TOLERANCE_M:
                raise ConfigError(
                    f"expected a range of at least {reach + MIN_CLEARANCE_M:g} m (the farthest "
                    f"eye is {reach:g} m from the head centre; the target must stay "
                    f"{MIN_CLEARANCE_M:g} m clear of it), got {target.range_m:g}",
                    key=f"targets[{i}].range_m",
                )
            if target.radius_m >= target.range_m - reach:
                raise ConfigError(
                    f"expected a radius below the target's clearance from the farthest eye "
                    f"({target.range_m - reach:g} m), got {target.radius_m:g}",
                    key=f"targets[{i}].radius_m",
                )
            for axis in ("azimuth", "elevation"):
                f = getattr(getattr(target, axis), "frequency_hz", None)
                if f is not None and f > nyquist:
                    raise ConfigError(
                        f"expected a frequency of at most {nyquist:g} Hz (half the camera's "
                        f"frame rate: faster motion is aliased), got {f:g}",
                        key=f"targets[{i}].{axis}.frequency_hz",
                    )

    def _check_expectations(self) -> None:
        """Head checks only for two eyes or more; every min no greater than its max."""
        by_check = {e.check: e.limit for e in self.expectations}
        heads = sorted(e.check.value for e in self.expectations if e.check in HEAD_CHECKS)
        if heads and len(self.eyes) < 2:
            raise ConfigError(
                f"expected two eyes or more for the head checks {heads}, got {len(self.eyes)}",
                key=f"expect.{heads[0]}",
            )
        for low, high in (
            (Check.MIN_SACCADES, Check.MAX_SACCADES),
            (Check.MIN_SACCADE_RATE_HZ, Check.MAX_SACCADE_RATE_HZ),
            (Check.MIN_SCAN_CORRELATION, Check.MAX_SCAN_CORRELATION),
        ):
            if low in by_check and high in by_check and by_check[low] > by_check[high]:
                raise ConfigError(
                    f"expected {low.value} <= {high.value} (= {by_check[high]:g}), got "
                    f"{by_check[low]:g}",
                    key=f"expect.{low.value}",
                )

    def _check_start_poses(self) -> None:
        """Every eye's initial pose inside the plant's ranges."""
        for i, spec in enumerate(self.eyes):
            for axis_name, attr in (("pan", "pan_rad"), ("tilt", "tilt_rad")):
                axis = getattr(self.plant, axis_name)
                angle = getattr(spec, attr)
                if not axis.angle_min_rad <= angle <= axis.angle_max_rad:
                    lo, hi = math.degrees(axis.angle_min_rad), math.degrees(axis.angle_max_rad)
                    raise ConfigError(
                        f"expected an angle inside the plant's {axis_name} range [{lo:.1f}, "
                        f"{hi:.1f}] deg, got {math.degrees(angle):g}",
                        key=f"head.eyes[{i}].{axis_name}_deg",
                    )

    def build_head(self) -> Head:
        """The head (rig) of this scenario: every eye on the scenario's plant, at its mount."""
        return Head(tuple(HeadEye(e.name, self.plant, e.mount) for e in self.eyes))

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.seed)
