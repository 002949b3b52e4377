"""A small declarative schema for the project's TOML files, and its validator.

A :class:`Table` lists its allowed keys as :class:`Field` s: the expected type (:class:`Kind`),
required or optional with a default, bounds, and the unit the file uses (:class:`Unit`; files
use degrees, the objects radians). :meth:`Validator.table` checks a parsed TOML table against
it and returns a :class:`Section` holding the values converted to SI units, or raises
:class:`~oculomotor.errors.ConfigError` naming the file, the dotted key
(``targets[0].azimuth.kind``), what was expected and what came. The schemas of the plant,
behaviour and scenario files are at the end of this module; :mod:`oculomotor.scenario.loader`
builds the objects from the sections.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from oculomotor import values as v
from oculomotor.errors import ConfigError
from oculomotor.scenario.model import LIMITS
from oculomotor.values import (
    ARCSEC,
    DEG,
    RESOLUTION_KEY,
    Kind,
    Unit,
    Value,
    bound_text,
    check_scalar,
    describe,
    suggest,
)


class _Omit:
    def __repr__(self) -> str:
        return "OMIT"


OMIT: Any = _Omit()  # an optional key the file leaves out: the built object's default applies


@dataclass(frozen=True)
class Field:
    """One key of a table.

    name : the key in the file.  attr : the keyword of the object built from the table
    (``None``: not passed on).  aliases : other names an object's own check may report.
    minimum / maximum : bounds in file units (``exclusive``: the minimum itself is refused;
    ``exclusive_max``: the maximum).
    length : exact length of a NUMBERS array; width : length of each ROWS row;
    column_units : unit of each ROWS column.  ordered : a NUMBERS pair needs ``min < max``.
    allow_inf : FLOAT also takes ``inf`` or the string ``"inf"``.
    default : for an optional key; for a TABLE, the raw table validated in its place.
    """

    name: str
    kind: Kind
    required: bool = False
    default: Any = OMIT
    attr: str | None = None
    aliases: tuple[str, ...] = ()
    unit: Unit | None = None
    column_units: tuple[Unit | None, ...] = ()
    minimum: float | None = None
    exclusive: bool = False
    maximum: float | None = None
    exclusive_max: bool = False
    length: int | None = None
    width: int = 0
    ordered: bool = False
    min_items: int = 0
    choices: tuple[str, ...] = ()
    allow_inf: bool = False
    table: Table | None = None
    why: str = ""  # the reason for the bounds, said when they are broken

    @classmethod
    def of(
        cls, value: Value, attr: str | None = None, *, required: bool = False, **kw: Any
    ) -> Field:
        """The file key of a declared :class:`~oculomotor.values.Value` (its name, kind,
        unit, bounds and choices), built into the object's keyword ``attr``."""
        return cls(
            value.name,
            value.kind,
            required=required,
            attr=attr,
            unit=value.unit,
            column_units=value.column_units,
            minimum=value.minimum,
            exclusive=value.exclusive,
            exclusive_max=value.exclusive_max,
            maximum=value.maximum,
            length=value.length,
            ordered=value.ordered,
            width=value.width,
            min_items=value.min_items,
            choices=value.choices,
            allow_inf=value.allow_inf,
            why=value.why,
            **kw,
        )

    def bound(self) -> str:
        why = f" ({self.why})" if self.why else ""
        return bound_text(self.minimum, self.maximum, self.exclusive, self.exclusive_max) + why

    def expected(self) -> str:
        """What this key takes, in words."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        count = f"{self.length} " if self.length is not None else ""
        return {
            Kind.INT: f"an integer{self.bound()}",
            Kind.FLOAT: f"a number{self.bound()}" + (' or "inf"' if self.allow_inf else ""),
            Kind.NUMBERS: f"an array of {count}numbers{self.bound()}"
            + (" [min, max] with min < max" if self.ordered else ""),
            Kind.ROWS: f"an array of arrays of {self.width} numbers",
            Kind.STR: "a string",
            Kind.BOOL: "true or false",
            Kind.TABLE: "a table",
            Kind.TABLES: "an array of tables",
        }[self.kind]


@dataclass(frozen=True)
class Variant:
    """The table's key ``tag`` (a STR field with choices) selects extra fields per value."""

    tag: str
    cases: dict[str, tuple[Field, ...]]


@dataclass(frozen=True)
class Table:
    fields: tuple[Field, ...]
    variant: Variant | None = None
    exactly_one: tuple[tuple[str, ...], ...] = ()  # groups of keys of which exactly one is given


def join(path: str, key: str) -> str:
    return f"{path}{key}" if not path or key.startswith("[") else f"{path}.{key}"


@dataclass
class Section:
    """A validated table: ``values`` by file key in SI units (absent optional keys: default)."""

    path: str
    fields: tuple[Field, ...]
    values: dict[str, Any]
    present: tuple[str, ...]  # keys given in the file, in file order

    def key(self, name: str) -> str:
        return join(self.path, name)

    def given(self, *names: str) -> str:
        """The one of ``names`` the file gives (the validator checked there is exactly one)."""
        return next(n for n in names if n in self.present)

    def kwargs(self) -> dict[str, Any]:
        """Keyword arguments for the object built from this table (omitted keys left out)."""
        return {
            f.attr: self.values[f.name]
            for f in self.fields
            if f.attr is not None and self.values[f.name] is not OMIT
        }

    def map_key(self, key: str | None) -> str:
        """The file's dotted key for a key an object's check reported (a field name or attribute
        name, maybe followed by ``.sub`` or ``[i]``). A key naming no field of this table is
        taken as already dotted from the file's root."""
        if key is None:
            return self.path
        name = re.match(r"[^.\[]*", key).group(0)  # type: ignore[union-attr]
        matches = [f for f in self.fields if name in (f.name, f.attr, *f.aliases)]
        if not matches:
            return key
        best = next((f for f in matches if f.name in self.present), matches[0])
        return self.key(best.name) + key[len(name) :]


class Validator:
    """Checks parsed TOML against a :class:`Table`; every error names ``file``."""

    def __init__(self, file: str):
        self.file = file

    def fail(self, key: str, message: str) -> ConfigError:
        return ConfigError(message, file=self.file, key=key or None)

    def table(self, spec: Table, raw: Any, path: str) -> Section:
        if not isinstance(raw, dict):
            raise self.fail(path, f"expected a table, got {describe(raw)}")
        fields, tag_name, tag = spec.fields, "", ""
        elsewhere: dict[str, list[str]] = {}
        if spec.variant is not None:
            tag_name = spec.variant.tag
            tag_field = next(f for f in fields if f.name == tag_name)
            tag = self.value(tag_field, raw.get(tag_name, OMIT), join(path, tag_name))
            fields = fields + spec.variant.cases[tag]
            for case, extra in spec.variant.cases.items():
                for f in extra:
                    elsewhere.setdefault(f.name, []).append(repr(case))
        names = [f.name for f in fields]
        for key in raw:
            if key in elsewhere and key not in names:
                cases = " or ".join(elsewhere[key])
                raise self.fail(
                    join(path, key),
                    f"key {key!r} is not allowed when {tag_name} = "
                    f"{tag!r}; it belongs to {tag_name} = {cases}",
                )
            if key not in names:
                raise self.fail(
                    join(path, key),
                    f"unknown key {key!r}; expected one of {names}{suggest(key, names)}",
                )
        for group in spec.exactly_one:
            given = [k for k in group if k in raw]
            if len(given) != 1:
                got = "both " + " and ".join(map(repr, given)) if given else "neither"
                raise self.fail(
                    join(path, given[-1] if given else group[0]),
                    f"expected exactly one of {', '.join(map(repr, group))}; got {got}",
                )
        values = {f.name: self.value(f, raw.get(f.name, OMIT), join(path, f.name)) for f in fields}
        converted = {f.name: self.convert(f, values[f.name], values, path) for f in fields}
        present = tuple(k for k in raw if k in names)
        return Section(path=path, fields=fields, values=converted, present=present)

    def value(self, f: Field, raw: Any, key: str) -> Any:
        """Type and bound checks, in file units."""
        if raw is OMIT:
            if f.required:
                what = "table" if f.kind in (Kind.TABLE, Kind.TABLES) else "key"
                raise self.fail(key, f"missing required {what}; expected {f.expected()}")
            if f.kind is Kind.TABLE:
                return self.table(f.table or Table(()), {} if f.default is OMIT else f.default, key)
            return f.default
        got = f"expected {f.expected()}, got {describe(raw)}"
        if f.kind in (Kind.INT, Kind.FLOAT, Kind.STR, Kind.BOOL):
            return check_scalar(f, raw, key, self.file)
        if f.kind is Kind.NUMBERS:
            if not isinstance(raw, list) or (f.length is not None and len(raw) != f.length):
                raise self.fail(key, got)
            out = [check_scalar(f, x, f"{key}[{i}]", self.file) for i, x in enumerate(raw)]
            if f.ordered and not out[0] < out[1]:
                raise self.fail(key, f"expected [min, max] with min < max, got {describe(raw)}")
            return out
        if f.kind is Kind.ROWS:
            return self.rows(f, raw, key)
        if f.kind is Kind.TABLE:
            return self.table(f.table or Table(()), raw, key)
        if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
            raise self.fail(key, f"expected an array of tables [[{key}]], got {describe(raw)}")
        if len(raw) < f.min_items:
            raise self.fail(key, f"expected at least {f.min_items} [[{key}]] table(s), got none")
        return [self.table(f.table or Table(()), t, f"{key}[{i}]") for i, t in enumerate(raw)]

    def rows(self, f: Field, raw: Any, key: str) -> list[list[float]]:
        if not isinstance(raw, list):
            raise self.fail(key, f"expected {f.expected()}, got {describe(raw)}")
        if len(raw) < f.min_items:
            raise self.fail(key, f"expected at least {f.min_items} row(s), got an empty array")
        row = Field(f.name, Kind.NUMBERS, length=f.width)
        return [self.value(row, r, f"{key}[{i}]") for i, r in enumerate(raw)]

    def convert(self, f: Field, value: Any, values: dict[str, Any], path: str) -> Any:
        """File units to SI units (once every key of the table passed its checks)."""
        key = join(path, f.name)
        if value is OMIT or f.kind not in (Kind.ROWS, Kind.NUMBERS, Kind.INT, Kind.FLOAT):
            return value
        if f.kind is Kind.ROWS:
            units = f.column_units or (None,) * f.width
            pairs = (zip(units, r, strict=True) for r in value)
            return tuple(tuple(self.scale(u, v, values, key) for u, v in p) for p in pairs)
        if f.kind is Kind.NUMBERS:
            return tuple(self.scale(f.unit, v, values, key) for v in value)
        return self.scale(f.unit, value, values, key)

    def scale(self, unit: Unit | None, value: Any, values: dict[str, Any], key: str) -> Any:
        if unit is None:
            return value
        if unit.steps:
            res = values.get(RESOLUTION_KEY, OMIT)
            if res is OMIT or not res > 0:
                got = f"{RESOLUTION_KEY} = {res:g}" if res is not OMIT else f"no {RESOLUTION_KEY}"
                raise self.fail(
                    key,
                    f"expected {RESOLUTION_KEY} > 0 in the same table (a value "
                    f"in steps needs the step size to become an angle), got {got}",
                )
            return value * res * ARCSEC.factor
        out = value * unit.factor
        return out * out if unit.square else out


# --- the file schemas ------------------------------------------------------------------------

FLT, INT, STR, BOOL, NUMS, ROWS, TAB = (
    Kind.FLOAT,
    Kind.INT,
    Kind.STR,
    Kind.BOOL,
    Kind.NUMBERS,
    Kind.ROWS,
    Kind.TABLE,
)
of = Field.of


def req(name: str, kind: Kind, attr: str | None = None, **kw: Any) -> Field:
    """A required key."""
    return Field(name, kind, required=True, attr=attr, **kw)


def opt(name: str, kind: Kind, attr: str | None = None, **kw: Any) -> Field:
    """An optional key (absent: ``default``, or the built object's own default)."""
    return Field(name, kind, attr=attr, **kw)


def _meta(*extra: Field) -> Table:
    return Table((req("name", STR), opt("description", STR, default=""), *extra))


# each limit in degrees or in steps: the axis reports it by an alias (see AxisPlant)
_LIMITS = (
    (v.AXIS_RANGE, v.AXIS_RANGE_STEPS, ("range", "angle_min_rad", "angle_max_rad")),
    (v.AXIS_MAX_SPEED, v.AXIS_MAX_SPEED_STEPS, ("max_rate_rad_s",)),
    (v.AXIS_MAX_ACCEL, v.AXIS_MAX_ACCEL_STEPS, ("max_accel_rad_s2",)),
)
AXIS = Table(
    (
        of(v.AXIS_KIND, required=True),
        of(v.AXIS_RESOLUTION, "resolution_rad", aliases=("resolution",)),
        *(of(x, aliases=aliases) for deg, steps, aliases in _LIMITS for x in (deg, steps)),
    ),
    variant=Variant(
        "kind",
        {
            "velocity_servo": (of(v.AXIS_TIME_CONSTANT, "time_constant_s", required=True),),
            "double_integrator": (),
        },
    ),
    exactly_one=tuple((deg.name, steps.name) for deg, steps, _ in _LIMITS),
)
CAMERA = Table(
    (
        of(v.FRAME_RATE, "frame_rate_hz", required=True),
        of(v.WIDTH, "width_px", required=True),
        of(v.HEIGHT, "height_px", required=True),
        of(v.FOV_H, "fov_h_rad"),
        # or the lens and the sensor: fov_h = 2 atan(sensor_width / (2 focal_length))
        of(v.FOCAL_LENGTH, "focal_length_mm"),
        of(v.SENSOR_WIDTH, "sensor_width_mm"),
    ),
    exactly_one=(("fov_h_deg", "focal_length_mm"),),
)
PLANT_FILE = Table(
    (
        req("plant", TAB, table=_meta()),
        req("camera", TAB, table=CAMERA),
        req("axes", TAB, table=Table((req("pan", TAB, table=AXIS), req("tilt", TAB, table=AXIS)))),
    )
)

PURSUIT = Table(
    (
        of(v.PURSUIT_HORIZON, "horizon", required=True),
        of(v.PURSUIT_WINDOW, "window_rad", required=True),
        of(v.PURSUIT_V_MAX, "v_max_rad_s2", required=True),
        of(v.PURSUIT_TAU, "target_speed_time_constant_s", required=True),
        of(v.PURSUIT_NORM, "norm"),
        of(v.PURSUIT_Q, "q"),
        of(v.PURSUIT_R, "r"),
        of(v.PURSUIT_LQR_Q, "lqr_q"),
        of(v.PURSUIT_LQR_R, "lqr_r"),
        of(v.PURSUIT_MAX_ACCEL, "max_accel_rad_s2"),
    )
)
SACCADE = Table(
    (
        of(v.SACCADE_N_MAX, "n_max", required=True),
        of(v.SACCADE_LANDING_WINDOW, "landing_window_rad", required=True),
        of(v.SACCADE_LANDING_ERROR_RATE, "landing_error_rate_rad_s", required=True),
        of(v.SACCADE_LANDING_RATE, "landing_rate_rad_s", required=True),
        of(v.SACCADE_Q, "q"),
        of(v.SACCADE_R, "r"),
        of(v.SACCADE_FALLBACK_Q, "fallback_q"),
        of(v.SACCADE_FALLBACK_R, "fallback_r"),
        of(v.SACCADE_FALLBACK_HORIZON, "fallback_horizon"),
        of(v.SACCADE_NORM, "norm"),
        of(v.SACCADE_TIMEOUT, aliases=("saccade_timeout_s",)),
    )
)
ESTIMATOR = Table(
    (
        of(v.JERK_PSD, "jerk_psd"),
        of(v.MEAS_STD, "meas_var_rad2"),
        of(v.INIT_RATE_STD, "init_rate_var"),
        of(v.INIT_ACCEL_STD, "init_accel_var"),
        of(v.JUMP, "jump_rad"),
        of(v.COAST_FRAMES, "coast_frames"),
        of(v.ACCEL_HORIZON, "accel_horizon_s"),
    )
)
_OVERLAP = of(v.SCAN_OVERLAP, "overlap")
SCAN = Table(
    (of(v.SCAN_POLICY, default="fixations"), of(v.SCAN_DWELL, "dwell_s")),
    variant=Variant(
        "policy",
        {
            "fixations": (of(v.SCAN_FIXATIONS, "fixations", required=True),),
            "cover": (_OVERLAP,),
            "chameleon": (_OVERLAP, of(v.SCAN_OPPOSITE, "opposite_probability")),
            "human": (_OVERLAP, of(v.SCAN_DISTANCE, "distance_m")),
            "owl": (_OVERLAP,),
            "belief": (
                of(v.SCAN_HORIZON, "horizon"),
                of(v.SCAN_CELL, "cell_rad"),
                of(v.SCAN_DETECTION, "detection_probability"),
                of(v.SCAN_EDGE, "edge_fraction"),
                of(v.SCAN_APPEARANCE, "appearance_rate_hz"),
                of(v.SCAN_PRESENT, "present_probability"),
                of(v.SCAN_DIFFUSION, "diffusion_rad_s"),
                of(v.SCAN_DRIFT, "drift_rad_s"),
                of(v.SCAN_PRIOR_AZIMUTH, "prior_azimuth_rad"),
                of(v.SCAN_PRIOR_ELEVATION, "prior_elevation_rad"),
            ),
        },
    ),
)
if SCAN.variant is None or set(SCAN.variant.cases) != set(v.SCAN_POLICIES):
    raise RuntimeError("the [scan] cases must be oculomotor.values.SCAN_POLICIES")
BEHAVIOR_FILE = Table(
    (
        req("behavior", TAB, table=_meta(opt("base", STR))),
        req("pursuit", TAB, table=PURSUIT),
        req("saccade", TAB, table=SACCADE),
        opt("estimator", TAB, table=ESTIMATOR),
        opt(
            "reacquire",
            TAB,
            table=Table(
                (
                    of(v.REACQUIRE_FRAMES, "reacquire_frames"),
                    of(v.REACQUIRE_RADIUS, "reacquire_radius_rad"),
                )
            ),
        ),
        req("scan", TAB, table=SCAN),
        opt(
            "coordination",
            TAB,
            table=Table(
                (
                    of(v.HANDOVER_RANGE, "handover_range_m"),
                    of(v.HANDOVER_RETRY, "handover_retry_s"),
                    of(v.COORDINATION_ENABLED, "enabled"),
                )
            ),
        ),
    )
)

_START = of(v.PROFILE_START, "start_rad", required=True)
_AT = of(v.PROFILE_AT, "at_s", required=True)
_STEP = of(v.PROFILE_STEP, "step_rad", required=True)
PROFILE_KINDS: dict[str, tuple[Field, ...]] = {
    "still": (of(v.PROFILE_VALUE, "value_rad", required=True),),
    "sinusoid": (
        of(v.PROFILE_CENTER, "center_rad", required=True),
        of(v.PROFILE_AMPLITUDE, "amplitude_rad", required=True),
        of(v.PROFILE_FREQUENCY, "frequency_hz", required=True),
        of(v.PROFILE_PHASE, "phase_rad"),
    ),
    "accelerate": (
        _START,
        of(v.PROFILE_BASE_SPEED, "base_speed_rad_s", required=True),
        of(v.PROFILE_BASE_DURATION, "base_duration_s", required=True),
        of(v.PROFILE_ACCELERATION, "acceleration_rad_s2", required=True),
    ),
    "piecewise": (
        _START,
        of(v.PROFILE_START_SPEED, "start_speed_rad_s", required=True),
        req("segments", ROWS, "segments", width=2, column_units=(None, DEG)),
    ),
    "step": (_START, _AT, _STEP),
    "step_ramp": (_START, _AT, _STEP, of(v.PROFILE_SPEED, "speed_rad_s", required=True)),
    "staircase": (
        _START,
        req("steps", ROWS, "steps", width=2, min_items=1, column_units=(None, DEG)),
    ),
}
PROFILE = Table(
    (req("kind", STR, choices=tuple(PROFILE_KINDS)),), variant=Variant("kind", PROFILE_KINDS)
)
TARGET = Table(
    (
        opt("name", STR, default=""),
        of(v.TARGET_RANGE, "range_m", required=True),
        of(v.TARGET_RADIUS, "radius_m"),
        req("azimuth", TAB, "azimuth", table=PROFILE),
        opt(
            "elevation", TAB, "elevation", table=PROFILE, default={"kind": "still", "value_deg": 0}
        ),
    )
)
EYE = Table(
    (
        of(v.EYE_NAME, "name", required=True),
        of(v.EYE_POSITION, "position_m"),
        of(v.EYE_START, "start"),
        of(v.EYE_PAN, "pan_rad"),
        of(v.EYE_TILT, "tilt_rad"),
        of(v.EYE_REST, "rest_rad"),
    )
)
EXPECT_FIELDS = tuple(of(x) for x in LIMITS.values())  # a key's name is its Check's value
SCENARIO_FILE = Table(
    (
        req(
            "scenario",
            TAB,
            table=_meta(of(v.DURATION, required=True), of(v.SEED, required=True), opt("base", STR)),
        ),
        req(
            "head",
            TAB,
            table=Table(
                (
                    req("plant", STR),
                    req("behavior", STR),
                    req("eyes", Kind.TABLES, min_items=1, table=EYE),
                )
            ),
        ),
        opt(
            "camera",
            TAB,
            table=Table(
                (
                    of(v.CAMERA_KIND, "kind"),
                    of(v.CAMERA_NOISE, "noise_rad"),
                    # rendered frames (kind = "rendered")
                    of(v.CAMERA_BACKGROUND, "background"),
                    of(v.CAMERA_BACKGROUND_LEVEL, "background_level"),
                    of(v.CAMERA_BACKGROUND_CONTRAST, "background_contrast"),
                    of(v.CAMERA_SENSOR_NOISE, "sensor_noise"),
                    of(v.CAMERA_DISTRACTORS, "distractors"),
                    of(v.CAMERA_MIN_CONFIDENCE, "min_confidence"),
                    # what a real camera does (oculomotor.sim.camera), both kinds
                    of(v.CAMERA_LATENCY, "latency_frames"),
                    of(v.CAMERA_DROPOUT, "dropout_probability"),
                    of(v.CAMERA_OUTLIER, "outlier_probability"),
                    of(v.CAMERA_OUTLIER_DEG, "outlier_rad"),
                    of(v.CAMERA_EXPOSURE, "exposure_s"),
                )
            ),
        ),
        opt(
            "actuator",
            TAB,
            table=Table(
                (
                    of(v.ACTUATOR_ACCEL_SCALE, "accel_scale"),
                    of(v.ACTUATOR_RATE_SCALE, "rate_scale"),
                    of(v.ACTUATOR_RESOLUTION, "resolution_rad"),
                    of(v.ACTUATOR_DELAY, "command_delay_frames"),
                    of(v.ACTUATOR_LAG_SCALE, "lag_scale"),
                )
            ),
        ),
        req("targets", Kind.TABLES, min_items=1, table=TARGET),
        opt("expect", TAB, table=Table(EXPECT_FIELDS)),
    )
)
FILE_KINDS = {"plant": PLANT_FILE, "behavior": BEHAVIOR_FILE, "scenario": SCENARIO_FILE}
