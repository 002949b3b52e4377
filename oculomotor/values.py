"""Every configuration value (scenario, plant, behaviour), declared once: key, kind, unit, bounds.

A scenario file and the Python API must refuse the same values, with the same words. They used
to state each rule twice (the file schema and each dataclass's ``__post_init__``) and the two
drifted apart. Now both come from here: :mod:`oculomotor.scenario.schema` builds its file keys
from these :class:`Value` s (``Field.of``), and the frozen dataclasses check what they hold
with :meth:`Value.check`; both end in the one routine :func:`check_scalar`.

A value is declared in file units (degrees, seconds, metres...): ``Value.unit`` turns it into
the SI unit the objects hold, and :meth:`Value.check` turns an object's SI value back into file
units, so a bound and a message read the same from either side (``camera.noise_deg``: expected
a value >= 0, got float -5.7). ``Value.key`` is the dotted key from the file's root; for a
value in an array of tables (an eye, a target's profile) the key is relative to its table, and
the loader puts the table's path in front.

This module sits at the bottom (it imports only the errors), so the data models of every layer
check their values with it. The one exception is ``[expect]``: a check's limit is declared beside
its :class:`~oculomotor.scenario.model.Check`, because the names a mode or a region takes come
from the chart's enums, above this module.
"""

from __future__ import annotations

import difflib
import enum
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from oculomotor.errors import ConfigError


class Kind(enum.Enum):
    """FLOAT accepts an int (a bool is not a number); NUMBERS is an array of numbers (of
    ``length`` when set); ROWS an array of arrays of ``width`` numbers; TABLES [[name]]."""

    INT, FLOAT, STR, BOOL, NUMBERS, ROWS, TABLE, TABLES = range(8)


@dataclass(frozen=True)
class Unit:
    """How a file value becomes an SI value: ``value * factor``, squared when ``square`` (a
    standard deviation read as a variance); ``value * resolution`` when ``steps`` (motor steps,
    the resolution coming from the sibling key ``resolution_arcsec``)."""

    factor: float = 1.0
    square: bool = False
    steps: bool = False

    def to_file(self, si: float) -> float:
        """An SI value back in the file's unit (a variance's sign is kept on its root)."""
        if self.square:
            return math.copysign(math.sqrt(abs(si)), si) / self.factor
        return si / self.factor


RAD_PER_DEG = math.pi / 180.0
DEG = Unit(RAD_PER_DEG)  # deg, deg/s and deg/s^2 alike
DEG2 = Unit(RAD_PER_DEG**2)
STD_DEG = Unit(RAD_PER_DEG, square=True)
ARCSEC = Unit(RAD_PER_DEG / 3600.0)
STEPS = Unit(steps=True)
RESOLUTION_KEY = "resolution_arcsec"

NUMBER_TYPES = (int, float, np.integer, np.floating)
INT_TYPES = (int, np.integer)


def describe(value: Any) -> str:
    """A value with its type: ``str 'abc'``, ``bool true``, ``int 3``, ``float64 0.5``."""
    if isinstance(value, bool | np.bool_):
        return f"bool {'true' if value else 'false'}"
    if isinstance(value, dict):
        return f"table with keys {list(value)}"
    name = {int: "int", float: "float", str: "str", list: "array"}.get(type(value))
    text = repr(value)
    text = text if len(text) <= 60 else text[:57] + "..."
    return f"{name or type(value).__name__} {text}"


def suggest(word: str, options: list[str]) -> str:
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


class Bounded(Protocol):
    """What :func:`check_scalar` reads: a :class:`Value` or a file schema's field."""

    @property
    def kind(self) -> Kind: ...
    @property
    def minimum(self) -> float | None: ...
    @property
    def maximum(self) -> float | None: ...
    @property
    def exclusive(self) -> bool: ...
    @property
    def exclusive_max(self) -> bool: ...
    @property
    def allow_inf(self) -> bool: ...
    @property
    def choices(self) -> tuple[str, ...]: ...

    def bound(self) -> str: ...

    def expected(self) -> str: ...


def bound_text(
    minimum: float | None, maximum: float | None, exclusive: bool, exclusive_max: bool = False
) -> str:
    if minimum is not None and maximum is not None:
        close = ")" if exclusive_max else "]"
        return f" in {'(' if exclusive else '['}{minimum:g}, {maximum:g}{close}"
    if minimum is not None:
        return f" {'>' if exclusive else '>='} {minimum:g}"
    if maximum is not None:
        return f" {'<' if exclusive_max else '<='} {maximum:g}"
    return ""


def check_scalar(spec: Bounded, raw: Any, key: str, file: str | None = None) -> Any:
    """``raw`` (in file units) if it is of ``spec.kind`` and within its bounds, else a
    ConfigError naming ``file`` and ``key``: the one check of a file's and an object's value.
    A NUMBERS spec checks one element. FLOAT gives a float; the others ``raw`` unchanged."""

    def fail(message: str) -> ConfigError:
        return ConfigError(message, file=file, key=key or None)

    got = f"expected {spec.expected()}, got {describe(raw)}"
    if spec.kind is Kind.BOOL:
        if not isinstance(raw, bool):
            raise fail(got)
        return raw
    if spec.kind is Kind.STR:
        if not isinstance(raw, str):
            raise fail(got)
        if spec.choices and raw not in spec.choices:
            raise fail(got + suggest(raw, list(spec.choices)))
        return raw
    if spec.kind is Kind.INT:
        if isinstance(raw, bool) or not isinstance(raw, INT_TYPES):
            raise fail(got)
        value = float(raw)
    else:
        if spec.allow_inf and raw == "inf":
            return math.inf
        if isinstance(raw, bool) or not isinstance(raw, NUMBER_TYPES):
            what = spec.expected() if spec.kind is Kind.FLOAT else f"a number{spec.bound()}"
            raise fail(f"expected {what}, got {describe(raw)}")
        value = float(raw)
        if math.isnan(value) or (math.isinf(value) and not (spec.allow_inf and value > 0)):
            raise fail(f"expected a finite number, got {describe(raw)}")
    lo, hi = spec.minimum, spec.maximum
    low = lo is not None and (value <= lo if spec.exclusive else value < lo)
    high = hi is not None and (value >= hi if spec.exclusive_max else value > hi)
    if low or high:
        raise fail(f"expected a value{spec.bound()}, got {describe(raw)}")
    return value if spec.kind is not Kind.INT else raw


@dataclass(frozen=True)
class Value:
    """One configuration value.

    key : dotted key in the file (relative to its table inside an array of tables).
    kind : what the file holds (INT, FLOAT, STR, BOOL, NUMBERS, ROWS).
    unit : file unit -> SI (``None``: the same).  minimum / maximum : bounds in file units
    (``exclusive``: the minimum itself is refused; ``exclusive_max``: the maximum).
    allow_inf : FLOAT also takes ``inf``.
    choices : the strings a STR takes; ``enum``: the enum the object holds for it (its
    values are the choices).  length : of a NUMBERS array; width, min_items, column_units :
    of ROWS.  ordered : a NUMBERS pair needs ``min < max``.  why : the reason for the
    bounds, said when they are broken.
    """

    key: str
    kind: Kind
    unit: Unit | None = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive: bool = False
    exclusive_max: bool = False
    allow_inf: bool = False
    choices: tuple[str, ...] = ()
    enum: type[enum.Enum] | None = None
    length: int | None = None
    width: int = 0
    min_items: int = 0
    column_units: tuple[Unit | None, ...] = ()
    ordered: bool = False
    why: str = ""

    def __post_init__(self) -> None:
        if self.enum is not None and not self.choices:
            object.__setattr__(self, "choices", tuple(str(m.value) for m in self.enum))

    @property
    def name(self) -> str:
        """The key in its table."""
        return self.key.rsplit(".", 1)[-1]

    def bound(self) -> str:
        return bound_text(self.minimum, self.maximum, self.exclusive, self.exclusive_max) + (
            f" ({self.why})" if self.why else ""
        )

    def expected(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        count = f"{self.length} " if self.length is not None else ""
        return {
            Kind.INT: f"an integer{self.bound()}",
            Kind.FLOAT: f"a number{self.bound()}" + (' or "inf"' if self.allow_inf else ""),
            Kind.NUMBERS: f"an array of {count}numbers{self.bound()}",
            Kind.ROWS: f"an array of arrays of {self.width} numbers",
            Kind.STR: "a string",
            Kind.BOOL: "true or false",
        }[self.kind]

    def _file_units(self, x: Any, unit: Unit | None) -> Any:
        if unit is None or isinstance(x, bool) or not isinstance(x, NUMBER_TYPES):
            return x
        return unit.to_file(float(x)) if math.isfinite(x) else x

    def check(self, value: Any, key: str | None = None) -> Any:
        """An object's value (SI units), checked as a file's would be, or a ConfigError
        naming ``key`` (default: this value's key); returns ``value``."""
        key = self.key if key is None else key
        if self.enum is not None:
            if not isinstance(value, self.enum):
                raise ConfigError(f"expected {self.expected()}, got {value!r}", key=key)
            return value
        if self.kind is Kind.NUMBERS:
            if not isinstance(value, tuple | list) or (
                self.length is not None and len(value) != self.length
            ):
                raise ConfigError(f"expected {self.expected()}, got {value!r}", key=key)
            for i, x in enumerate(value):
                check_scalar(self, self._file_units(x, self.unit), f"{key}[{i}]")
            if self.ordered and not value[0] < value[1]:
                shown = [self._file_units(x, self.unit) for x in value]
                raise ConfigError(f"expected [min, max] with min < max, got {shown}", key=key)
            return value
        if self.kind is Kind.ROWS:
            if not isinstance(value, tuple | list) or len(value) < self.min_items:
                raise ConfigError(
                    f"expected at least {self.min_items} row(s) of {self.width} numbers, got "
                    f"{value!r}",
                    key=key,
                )
            units = self.column_units or (None,) * self.width
            cell = Value(key, Kind.NUMBERS)
            for i, row in enumerate(value):
                if not isinstance(row, tuple | list) or len(row) != self.width:
                    raise ConfigError(
                        f"expected an array of {self.width} numbers, got {row!r}", key=f"{key}[{i}]"
                    )
                for j, (u, x) in enumerate(zip(units, row, strict=True)):
                    check_scalar(cell, self._file_units(x, u), f"{key}[{i}][{j}]")
            return value
        check_scalar(self, self._file_units(value, self.unit), key)
        return value


POS: dict[str, Any] = {"minimum": 0.0, "exclusive": True}
NONNEG: dict[str, Any] = {"minimum": 0.0}
FRACTION: dict[str, Any] = {"minimum": 0.0, "maximum": 1.0}
PROBABILITY: dict[str, Any] = {"minimum": 0.0, "maximum": 1.0, "exclusive_max": True}  # [0, 1)
MS = Unit(1e-3)
FLT, INT, STR, BOOL, NUMS, ROWS = Kind.FLOAT, Kind.INT, Kind.STR, Kind.BOOL, Kind.NUMBERS, Kind.ROWS


# --- the values ------------------------------------------------------------------------------


class StartMode(enum.Enum):
    """``start`` of an eye."""

    ON_TARGET = "on_target"  # camera aligned with the target, rates matched, in smooth pursuit
    SCAN = "scan"  # start scanning at the initial pose


class CameraKind(enum.Enum):
    """``camera.kind`` of a scenario."""

    IDEAL = "ideal"  # exact image errors from K_im (plus optional noise)
    RENDERED = "rendered"  # synthetic images + detection (vision issue)


# the frames' background (:mod:`oculomotor.vision.render`)
BACKGROUND_KINDS = ("uniform", "gradient", "texture", "clutter")
MIN_BACKGROUND_GREY = 80.0  # darkest background grey: a black target must stand out


def check_grey_range(kind: str, level: float, contrast: float, key: str) -> None:
    """The background's darkest and brightest grey within [MIN_BACKGROUND_GREY, 255]."""
    half = 0.0 if kind == "uniform" else contrast / 2.0
    if level - half < MIN_BACKGROUND_GREY:
        raise ConfigError(
            f"expected level - contrast/2 >= {MIN_BACKGROUND_GREY:g} (a black target must "
            f"stand out), got level {level:g} and contrast {contrast:g}",
            key=key,
        )
    if level + half > 255.0:
        raise ConfigError(
            f"expected level + contrast/2 <= 255, got level {level:g} and contrast {contrast:g}",
            key=key,
        )


# [scenario]
SCENARIO_NAME = Value("scenario.name", STR)
DURATION = Value("scenario.duration_s", FLT, **POS)
SEED = Value("scenario.seed", INT, minimum=0)

# [[head.eyes]] (keys relative to the eye's table)
EYE_NAME = Value("name", STR)
EYE_POSITION = Value("position_m", NUMS, length=3)
EYE_START = Value("start", STR, enum=StartMode)
EYE_PAN = Value("pan_deg", FLT, DEG)
EYE_TILT = Value("tilt_deg", FLT, DEG)
EYE_REST = Value("rest_deg", NUMS, DEG, length=2)


# a plant file's [axes.pan] / [axes.tilt] (keys relative to the axis' table); the range and
# the two limits are given in degrees or in motor steps (exactly one of each pair)
class AxisKind(enum.Enum):
    """``kind`` of an axis (:mod:`oculomotor.models.plant`)."""

    VELOCITY_SERVO = "velocity_servo"
    DOUBLE_INTEGRATOR = "double_integrator"


AXIS_KIND = Value("kind", STR, enum=AxisKind)
AXIS_RESOLUTION = Value(RESOLUTION_KEY, FLT, ARCSEC, **NONNEG)
AXIS_TIME_CONSTANT = Value("time_constant_s", FLT, **POS)
AXIS_RANGE = Value("range_deg", NUMS, DEG, length=2, ordered=True)
AXIS_RANGE_STEPS = Value("range_steps", NUMS, STEPS, length=2, ordered=True)
AXIS_MAX_SPEED = Value("max_speed_deg_s", FLT, DEG, **POS)
AXIS_MAX_SPEED_STEPS = Value("max_speed_steps_s", FLT, STEPS, **POS)
AXIS_MAX_ACCEL = Value("max_accel_deg_s2", FLT, DEG, **POS)
AXIS_MAX_ACCEL_STEPS = Value("max_accel_steps_s2", FLT, STEPS, **POS)

# a plant file's [camera] (the lens and sensor keys are the file's other way to give the fov)
MAX_FRAME_RATE_HZ = 10_000.0  # one tick per frame: beyond this a run is not a camera's
FRAME_RATE = Value("camera.frame_rate_hz", FLT, maximum=MAX_FRAME_RATE_HZ, **POS)
WIDTH = Value("camera.width_px", INT, minimum=1)
HEIGHT = Value("camera.height_px", INT, minimum=1)
FOV_H = Value("camera.fov_h_deg", FLT, DEG, maximum=177.0, **POS)
FOCAL_LENGTH = Value("camera.focal_length_mm", FLT, **POS)
SENSOR_WIDTH = Value("camera.sensor_width_mm", FLT, **POS)

# [[targets]] and their [targets.azimuth] / [targets.elevation] profiles (keys relative)
TARGET_RANGE = Value("range_m", FLT, **POS)
TARGET_RADIUS = Value("radius_m", FLT, **POS)
PROFILE_VALUE = Value("value_deg", FLT, DEG)
PROFILE_CENTER = Value("center_deg", FLT, DEG)
PROFILE_AMPLITUDE = Value("amplitude_deg", FLT, DEG)
PROFILE_FREQUENCY = Value("frequency_hz", FLT, **POS)
PROFILE_PHASE = Value("phase_deg", FLT, DEG)
PROFILE_START = Value("start_deg", FLT, DEG)
PROFILE_BASE_SPEED = Value("base_speed_deg_s", FLT, DEG)
PROFILE_BASE_DURATION = Value("base_duration_s", FLT, **NONNEG)
PROFILE_ACCELERATION = Value("acceleration_deg_s2", FLT, DEG)
PROFILE_START_SPEED = Value("start_speed_deg_s", FLT, DEG)
PROFILE_AT = Value("at_s", FLT, **NONNEG)
PROFILE_STEP = Value("step_deg", FLT, DEG)
PROFILE_SPEED = Value("speed_deg_s", FLT, DEG)

# [camera]
CAMERA_KIND = Value("camera.kind", STR, enum=CameraKind)
CAMERA_NOISE = Value("camera.noise_deg", FLT, DEG, **NONNEG)
CAMERA_BACKGROUND = Value("camera.background", STR, choices=BACKGROUND_KINDS)
CAMERA_BACKGROUND_LEVEL = Value("camera.background_level", FLT, minimum=0.0, maximum=255.0)
CAMERA_BACKGROUND_CONTRAST = Value("camera.background_contrast", FLT, minimum=0.0, maximum=255.0)
CAMERA_SENSOR_NOISE = Value("camera.sensor_noise", FLT, minimum=0.0, maximum=64.0)
CAMERA_DISTRACTORS = Value("camera.distractors", INT, minimum=0)
CAMERA_MIN_CONFIDENCE = Value("camera.min_confidence", FLT, **FRACTION)
# what a real camera does besides its noise (:mod:`oculomotor.sim.camera`), both kinds
MAX_LATENCY_FRAMES = 10
CAMERA_LATENCY = Value("camera.latency_frames", INT, minimum=0, maximum=MAX_LATENCY_FRAMES)
CAMERA_DROPOUT = Value("camera.dropout_probability", FLT, **PROBABILITY)
CAMERA_OUTLIER = Value("camera.outlier_probability", FLT, **PROBABILITY)
CAMERA_OUTLIER_DEG = Value("camera.outlier_deg", FLT, DEG, **POS)
CAMERA_EXPOSURE = Value("camera.exposure_ms", FLT, MS, **NONNEG)  # rendered: motion blur

# [actuator]: the simulated unit against its model (:mod:`oculomotor.sim.actuator`); the laws
# are built from the plant file whatever these say
ACTUATOR_ACCEL_SCALE = Value("actuator.accel_scale", FLT, **POS)
ACTUATOR_RATE_SCALE = Value("actuator.rate_scale", FLT, **POS)
ACTUATOR_RESOLUTION = Value("actuator.resolution_deg", FLT, DEG, **NONNEG)
MAX_COMMAND_DELAY_FRAMES = 10
ACTUATOR_DELAY = Value(
    "actuator.command_delay_frames", INT, minimum=0, maximum=MAX_COMMAND_DELAY_FRAMES
)
ACTUATOR_LAG_SCALE = Value("actuator.lag_scale", FLT, **POS)


# [pursuit] and [saccade] of a behaviour (weights are unit-free, applied to radian quantities)
class Norm(enum.Enum):
    """``norm`` of a controller's cost."""

    ONE = "1"
    INF = "inf"


_P = "pursuit."
PURSUIT_HORIZON = Value(_P + "horizon", INT, minimum=1, maximum=8, why="2^N scenario leaves")
PURSUIT_WINDOW = Value(_P + "window_deg", FLT, DEG, **POS)
PURSUIT_V_MAX = Value(_P + "v_max_deg_s2", FLT, DEG, **POS)
PURSUIT_TAU = Value(_P + "target_speed_time_constant_s", FLT, allow_inf=True, **POS)
PURSUIT_NORM = Value(_P + "norm", STR, enum=Norm)
PURSUIT_Q = Value(_P + "q", NUMS, length=4, **NONNEG)
PURSUIT_R = Value(_P + "r", FLT, **NONNEG)
PURSUIT_LQR_Q = Value(_P + "lqr_q", NUMS, length=3, **NONNEG)
PURSUIT_LQR_R = Value(_P + "lqr_r", FLT, **POS)
PURSUIT_MAX_ACCEL = Value(_P + "max_accel_deg_s2", FLT, DEG, **POS)
_S = "saccade."
SACCADE_N_MAX = Value(_S + "n_max", INT, minimum=1, maximum=60)
SACCADE_LANDING_WINDOW = Value(_S + "landing_window_deg", FLT, DEG, **POS)
SACCADE_LANDING_ERROR_RATE = Value(_S + "landing_error_rate_deg_s", FLT, DEG, **POS)
SACCADE_LANDING_RATE = Value(_S + "landing_rate_deg_s", FLT, DEG, **POS)
SACCADE_Q = Value(_S + "q", NUMS, length=4, **NONNEG)
SACCADE_R = Value(_S + "r", FLT, **NONNEG)
SACCADE_FALLBACK_Q = Value(_S + "fallback_q", NUMS, length=4, **NONNEG)
SACCADE_FALLBACK_R = Value(_S + "fallback_r", FLT, **NONNEG)
SACCADE_FALLBACK_HORIZON = Value(_S + "fallback_horizon", INT, minimum=0)
SACCADE_NORM = Value(_S + "norm", STR, enum=Norm)

# [estimator] of a behaviour
JERK_PSD = Value("estimator.jerk_psd_deg2_s5", FLT, DEG2, **POS)
MEAS_STD = Value("estimator.meas_std_deg", FLT, STD_DEG, **POS)
INIT_RATE_STD = Value("estimator.init_rate_std_deg_s", FLT, STD_DEG, **POS)
INIT_ACCEL_STD = Value("estimator.init_accel_std_deg_s2", FLT, STD_DEG, **POS)
JUMP = Value("estimator.jump_deg", FLT, DEG, **POS)
COAST_FRAMES = Value("estimator.coast_frames", INT, minimum=0)
ACCEL_HORIZON = Value("estimator.accel_horizon_s", FLT, allow_inf=True, **POS)

# [reacquire], [saccade] timeout
REACQUIRE_FRAMES = Value("reacquire.frames", INT, minimum=1)
REACQUIRE_RADIUS = Value("reacquire.radius_deg", FLT, DEG, **POS)
SACCADE_TIMEOUT = Value("saccade.timeout_s", FLT, **POS)

# [scan]
SCAN_POLICIES = ("fixations", "cover", "chameleon", "human", "owl", "belief")
SCAN_POLICY = Value("scan.policy", STR, choices=SCAN_POLICIES)
SCAN_DWELL = Value("scan.dwell_s", FLT, **NONNEG)
SCAN_FIXATIONS = Value("scan.fixations_deg", ROWS, width=2, min_items=1, column_units=(DEG, DEG))
SCAN_OVERLAP = Value("scan.overlap", FLT, minimum=0.0, maximum=0.9)
SCAN_OPPOSITE = Value("scan.opposite_probability", FLT, **FRACTION)
SCAN_DISTANCE = Value("scan.distance_m", FLT, **POS)
# policy = "belief" (oculomotor.automaton.belief_scan): the belief's model and the horizon
SCAN_HORIZON = Value("scan.horizon", INT, minimum=1, maximum=4, why="fixations looked ahead")
SCAN_CELL = Value("scan.cell_deg", FLT, DEG, minimum=0.5, maximum=30.0)
SCAN_DETECTION = Value("scan.detection_probability", FLT, minimum=0.0, maximum=1.0, exclusive=True)
SCAN_EDGE = Value("scan.edge_fraction", FLT, **FRACTION)
SCAN_APPEARANCE = Value("scan.appearance_rate_hz", FLT, **NONNEG)
SCAN_PRESENT = Value("scan.present_probability", FLT, **FRACTION)
SCAN_DIFFUSION = Value("scan.diffusion_deg_s", FLT, DEG, **NONNEG)
SCAN_DRIFT = Value("scan.drift_deg_s", FLT, DEG)
SCAN_PRIOR_AZIMUTH = Value(
    "scan.prior_azimuth_deg", NUMS, DEG, minimum=-180.0, maximum=180.0, length=2, ordered=True
)
SCAN_PRIOR_ELEVATION = Value(
    "scan.prior_elevation_deg", NUMS, DEG, minimum=-90.0, maximum=90.0, length=2, ordered=True
)

# [coordination]
HANDOVER_RANGE = Value("coordination.handover_range_m", FLT, **POS)
HANDOVER_RETRY = Value("coordination.handover_retry_s", FLT, **POS)
COORDINATION_ENABLED = Value("coordination.enabled", BOOL)


# values the renderer takes from Python alone (:mod:`oculomotor.vision.render`)
BACKGROUND_SEED = Value("camera.background.seed", INT)
RENDER_NOISE = Value("camera.noise_std", FLT, minimum=0.0, maximum=255.0)
