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

import difflib
import enum
import math
import re
from dataclasses import dataclass
from typing import Any

from oculomotor.errors import ConfigError
from oculomotor.sim.config import Check


class _Omit:
    def __repr__(self) -> str:
        return "OMIT"


OMIT: Any = _Omit()  # an optional key the file leaves out: the built object's default applies


class Kind(enum.Enum):
    """FLOAT accepts an int (a bool is not a number); NUMBERS is an array of numbers (of
    Field.length when set); ROWS an array of arrays of Field.width numbers; TABLES [[name]]."""

    INT, FLOAT, STR, BOOL, NUMBERS, ROWS, TABLE, TABLES = range(8)


@dataclass(frozen=True)
class Unit:
    """How a file value becomes an SI value: ``value * factor``, squared when ``square`` (a
    standard deviation read as a variance); ``value * resolution`` when ``steps`` (motor steps,
    the resolution coming from the sibling key ``resolution_arcsec``)."""

    factor: float = 1.0
    square: bool = False
    steps: bool = False


RAD_PER_DEG = math.pi / 180.0
DEG = Unit(RAD_PER_DEG)  # deg, deg/s and deg/s^2 alike
DEG2 = Unit(RAD_PER_DEG**2)
STD_DEG = Unit(RAD_PER_DEG, square=True)
ARCSEC = Unit(RAD_PER_DEG / 3600.0)
STEPS = Unit(steps=True)
RESOLUTION_KEY = "resolution_arcsec"


@dataclass(frozen=True)
class Field:
    """One key of a table.

    name : the key in the file.  attr : the keyword of the object built from the table
    (``None``: not passed on).  aliases : other names an object's own check may report.
    minimum / maximum : bounds in file units (``exclusive``: the minimum itself is refused).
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
    length: int | None = None
    width: int = 0
    ordered: bool = False
    min_items: int = 0
    choices: tuple[str, ...] = ()
    allow_inf: bool = False
    table: Table | None = None

    def bound(self) -> str:
        lo, hi = self.minimum, self.maximum
        if lo is not None and hi is not None:
            return f" in [{lo:g}, {hi:g}]"
        if lo is not None:
            return f" {'>' if self.exclusive else '>='} {lo:g}"
        return f" <= {hi:g}" if hi is not None else ""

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


def describe(value: Any) -> str:
    """A value as read from TOML, with its type: ``str 'abc'``, ``bool true``, ``int 3``."""
    if isinstance(value, bool):
        return f"bool {'true' if value else 'false'}"
    if isinstance(value, dict):
        return f"table with keys {list(value)}"
    name = {int: "int", float: "float", str: "str", list: "array"}.get(type(value))
    text = repr(value)
    text = text if len(text) <= 60 else text[:57] + "..."
    return f"{name or type(value).__name__} {text}"


def join(path: str, key: str) -> str:
    return f"{path}{key}" if not path or key.startswith("[") else f"{path}.{key}"


def suggest(word: str, options: list[str]) -> str:
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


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
        if f.kind is Kind.INT:
            if isinstance(raw, bool) or not isinstance(raw, int):
                raise self.fail(key, got)
            self.bounds(f, raw, key)
            return raw
        if f.kind is Kind.FLOAT:
            return self.number(f, raw, key, f.expected())
        if f.kind is Kind.STR:
            if not isinstance(raw, str):
                raise self.fail(key, got)
            if f.choices and raw not in f.choices:
                raise self.fail(key, got + suggest(raw, list(f.choices)))
            return raw
        if f.kind is Kind.BOOL:
            if not isinstance(raw, bool):
                raise self.fail(key, got)
            return raw
        if f.kind is Kind.NUMBERS:
            if not isinstance(raw, list) or (f.length is not None and len(raw) != f.length):
                raise self.fail(key, got)
            out = [
                self.number(f, v, f"{key}[{i}]", f"a number{f.bound()}") for i, v in enumerate(raw)
            ]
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

    def number(self, f: Field, raw: Any, key: str, expected: str) -> float:
        if f.allow_inf and raw == "inf":
            return math.inf
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise self.fail(key, f"expected {expected}, got {describe(raw)}")
        out = float(raw)
        if math.isnan(out) or (math.isinf(out) and not (f.allow_inf and out > 0)):
            raise self.fail(key, f"expected a finite number, got {describe(raw)}")
        self.bounds(f, raw, key)
        return out

    def bounds(self, f: Field, value: float, key: str) -> None:
        lo, hi = f.minimum, f.maximum
        low = lo is not None and (value <= lo if f.exclusive else value < lo)
        if low or (hi is not None and value > hi):
            raise self.fail(key, f"expected a value{f.bound()}, got {describe(value)}")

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
POS: dict[str, Any] = {"minimum": 0.0, "exclusive": True}
NONNEG: dict[str, Any] = {"minimum": 0.0}


def req(name: str, kind: Kind, attr: str | None = None, **kw: Any) -> Field:
    """A required key."""
    return Field(name, kind, required=True, attr=attr, **kw)


def opt(name: str, kind: Kind, attr: str | None = None, **kw: Any) -> Field:
    """An optional key (absent: ``default``, or the built object's own default)."""
    return Field(name, kind, attr=attr, **kw)


def _meta(*extra: Field) -> Table:
    return Table((req("name", STR), opt("description", STR, default=""), *extra))


_LIMITS = (
    ("range", NUMS, "", ("range", "angle_min_rad", "angle_max_rad")),
    ("max_speed", FLT, "_s", ("max_rate_rad_s",)),
    ("max_accel", FLT, "_s2", ("max_accel_rad_s2",)),
)
_RANGE: dict[str, Any] = {"length": 2, "ordered": True}
AXIS = Table(
    (
        req("kind", STR, choices=("velocity_servo", "double_integrator")),
        opt(RESOLUTION_KEY, FLT, "resolution_rad", aliases=("resolution",), unit=ARCSEC, **NONNEG),
        *(
            opt(
                f"{lim}_{u}{suffix}",
                kind,
                aliases=aliases,
                unit=unit,
                **(_RANGE if kind is NUMS else POS),
            )
            for lim, kind, suffix, aliases in _LIMITS
            for u, unit in (("deg", DEG), ("steps", STEPS))
        ),
    ),
    variant=Variant(
        "kind",
        {
            "velocity_servo": (req("time_constant_s", FLT, "time_constant_s", **POS),),
            "double_integrator": (),
        },
    ),
    exactly_one=tuple((f"{lim}_deg{s}", f"{lim}_steps{s}") for lim, _, s, _ in _LIMITS),
)
CAMERA = Table(
    (
        req("frame_rate_hz", FLT, "frame_rate_hz", **POS),
        req("width_px", INT, "width_px", minimum=1),
        req("height_px", INT, "height_px", minimum=1),
        opt("fov_h_deg", FLT, "fov_h_rad", unit=DEG, maximum=177.0, **POS),
        # or the lens and the sensor: fov_h = 2 atan(sensor_width / (2 focal_length))
        opt("focal_length_mm", FLT, "focal_length_mm", **POS),
        opt("sensor_width_mm", FLT, "sensor_width_mm", **POS),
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

_NORM = opt("norm", STR, "norm", choices=("1", "inf"))
_TAU = "target_speed_time_constant_s"
PURSUIT = Table(
    (
        req("horizon", INT, "horizon", minimum=1),
        req("window_deg", FLT, "window_rad", unit=DEG, **POS),
        req("v_max_deg_s2", FLT, "v_max_rad_s2", unit=DEG, **POS),
        req(_TAU, FLT, _TAU, allow_inf=True, **POS),
        _NORM,
        opt("q", NUMS, "q", length=4, **NONNEG),
        opt("r", FLT, "r", **NONNEG),
        opt("lqr_q", NUMS, "lqr_q", length=3, **NONNEG),
        opt("lqr_r", FLT, "lqr_r", **POS),
        opt("max_accel_deg_s2", FLT, "max_accel_rad_s2", unit=DEG, **POS),
    )
)
SACCADE = Table(
    (
        req("n_max", INT, "n_max", minimum=1),
        req("landing_window_deg", FLT, "landing_window_rad", unit=DEG, **POS),
        req("landing_error_rate_deg_s", FLT, "landing_error_rate_rad_s", unit=DEG, **POS),
        req("landing_rate_deg_s", FLT, "landing_rate_rad_s", unit=DEG, **POS),
        opt("q", NUMS, "q", length=4, **NONNEG),
        opt("r", FLT, "r", **NONNEG),
        opt("fallback_q", NUMS, "fallback_q", length=4, **NONNEG),
        opt("fallback_r", FLT, "fallback_r", **NONNEG),
        opt("fallback_horizon", INT, "fallback_horizon", minimum=0),
        _NORM,
        opt("timeout_s", FLT, aliases=("saccade_timeout_s",), **POS),
    )
)
ESTIMATOR = Table(
    (
        opt("jerk_psd_deg2_s5", FLT, "jerk_psd", unit=DEG2, **POS),
        opt("meas_std_deg", FLT, "meas_var_rad2", unit=STD_DEG, **POS),
        opt("init_rate_std_deg_s", FLT, "init_rate_var", unit=STD_DEG, **POS),
        opt("init_accel_std_deg_s2", FLT, "init_accel_var", unit=STD_DEG, **POS),
        opt("jump_deg", FLT, "jump_rad", unit=DEG, **POS),
        opt("coast_frames", INT, "coast_frames", minimum=0),
        opt("accel_horizon_s", FLT, "accel_horizon_s", allow_inf=True, **POS),
    )
)
SCAN = Table(
    (
        opt(
            "policy",
            STR,
            choices=("fixations", "cover", "chameleon", "human", "owl"),
            default="fixations",
        ),
        opt("dwell_s", FLT, "dwell_s", **NONNEG),
    ),
    variant=Variant(
        "policy",
        {
            "fixations": (
                req(
                    "fixations_deg",
                    ROWS,
                    "fixations",
                    width=2,
                    min_items=1,
                    column_units=(DEG, DEG),
                ),
            ),
            "cover": (opt("overlap", FLT, "overlap", minimum=0.0, maximum=0.9),),
            "chameleon": (
                opt("overlap", FLT, "overlap", minimum=0.0, maximum=0.9),
                opt(
                    "opposite_probability",
                    FLT,
                    "opposite_probability",
                    minimum=0.0,
                    maximum=1.0,
                ),
            ),
            "human": (
                opt("overlap", FLT, "overlap", minimum=0.0, maximum=0.9),
                opt("distance_m", FLT, "distance_m", **POS),
            ),
            "owl": (opt("overlap", FLT, "overlap", minimum=0.0, maximum=0.9),),
        },
    ),
)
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
                    opt("frames", INT, "reacquire_frames", minimum=1),
                    opt("radius_deg", FLT, "reacquire_radius_rad", unit=DEG, **POS),
                )
            ),
        ),
        req("scan", TAB, table=SCAN),
        opt(
            "coordination",
            TAB,
            table=Table(
                (
                    opt("handover_range_m", FLT, "handover_range_m", **POS),
                    opt("handover_retry_s", FLT, "handover_retry_s", **POS),
                    opt("enabled", BOOL, "enabled"),
                )
            ),
        ),
    )
)

PROFILE_KINDS: dict[str, tuple[Field, ...]] = {
    "still": (req("value_deg", FLT, "value_rad", unit=DEG),),
    "sinusoid": (
        req("center_deg", FLT, "center_rad", unit=DEG),
        req("amplitude_deg", FLT, "amplitude_rad", unit=DEG),
        req("frequency_hz", FLT, "frequency_hz", **POS),
        opt("phase_deg", FLT, "phase_rad", unit=DEG),
    ),
    "accelerate": (
        req("start_deg", FLT, "start_rad", unit=DEG),
        req("base_speed_deg_s", FLT, "base_speed_rad_s", unit=DEG),
        req("base_duration_s", FLT, "base_duration_s", **NONNEG),
        req("acceleration_deg_s2", FLT, "acceleration_rad_s2", unit=DEG),
    ),
    "piecewise": (
        req("start_deg", FLT, "start_rad", unit=DEG),
        req("start_speed_deg_s", FLT, "start_speed_rad_s", unit=DEG),
        req("segments", ROWS, "segments", width=2, column_units=(None, DEG)),
    ),
    "step": (
        req("start_deg", FLT, "start_rad", unit=DEG),
        req("at_s", FLT, "at_s", **NONNEG),
        req("step_deg", FLT, "step_rad", unit=DEG),
    ),
    "step_ramp": (
        req("start_deg", FLT, "start_rad", unit=DEG),
        req("at_s", FLT, "at_s", **NONNEG),
        req("step_deg", FLT, "step_rad", unit=DEG),
        req("speed_deg_s", FLT, "speed_rad_s", unit=DEG),
    ),
    "staircase": (
        req("start_deg", FLT, "start_rad", unit=DEG),
        req("steps", ROWS, "steps", width=2, min_items=1, column_units=(None, DEG)),
    ),
}
PROFILE = Table(
    (req("kind", STR, choices=tuple(PROFILE_KINDS)),), variant=Variant("kind", PROFILE_KINDS)
)
TARGET = Table(
    (
        opt("name", STR, default=""),
        req("range_m", FLT, "range_m", **POS),
        opt("radius_m", FLT, "radius_m", **POS),
        req("azimuth", TAB, "azimuth", table=PROFILE),
        opt(
            "elevation", TAB, "elevation", table=PROFILE, default={"kind": "still", "value_deg": 0}
        ),
    )
)
EYE = Table(
    (
        req("name", STR, "name"),
        opt("position_m", NUMS, "position_m", length=3),
        opt("start", STR, "start", choices=("on_target", "scan")),
        opt("pan_deg", FLT, "pan_rad", unit=DEG),
        opt("tilt_deg", FLT, "tilt_rad", unit=DEG),
        opt("rest_deg", NUMS, "rest_rad", length=2, unit=DEG),
    )
)
FINAL_MODES = ("scan", "smooth_pursuit", "saccade", "reacquire")
EXPECT_FIELDS: dict[Check, Field] = {
    Check.MAX_SACCADES: opt("max_saccades", INT, minimum=0),
    Check.MIN_SACCADES: opt("min_saccades", INT, minimum=0),
    Check.MIN_IN_WINDOW_FRACTION: opt("min_in_window_fraction", FLT, minimum=0.0, maximum=1.0),
    Check.LOST: opt("lost", BOOL),
    Check.FINAL_MODE: opt("final_mode", STR, choices=FINAL_MODES),
    Check.MIN_SACCADE_RATE_HZ: opt("min_saccade_rate_hz", FLT, **NONNEG),
    Check.MAX_SACCADE_RATE_HZ: opt("max_saccade_rate_hz", FLT, **NONNEG),
    Check.SACCADES_NEAR_DIRECTION_CHANGES_S: opt("saccades_near_direction_changes_s", FLT, **POS),
    Check.SACCADES_REACQUIRE: opt("saccades_reacquire", BOOL),
    Check.LOST_AFTER_SACCADE: opt("lost_after_saccade", INT, minimum=1),
    Check.MAX_SACCADE_OVERSHOOT_DEG: opt("max_saccade_overshoot_deg", FLT, **NONNEG),
    Check.MAX_SACCADE_DURATION_S: opt("max_saccade_duration_s", FLT, **NONNEG),
    Check.MAX_TIME_TO_FIRST_DETECTION_S: opt("max_time_to_first_detection_s", FLT, **NONNEG),
    Check.MIN_TIME_SYNCHRONOUS_S: opt("min_time_synchronous_s", FLT, **NONNEG),
    Check.MAX_SCAN_CORRELATION: opt("max_scan_correlation", FLT, minimum=-1.0, maximum=1.0),
    Check.MIN_SCAN_CORRELATION: opt("min_scan_correlation", FLT, minimum=-1.0, maximum=1.0),
    Check.SYNCHRONOUS_SACCADES_TOGETHER: opt("synchronous_saccades_together", BOOL),
    Check.MAX_RANGE_RMSE_M: opt("max_range_rmse_m", FLT, **NONNEG),
    Check.FINAL_COORDINATION: opt(
        "final_coordination", STR, choices=("independent", "synchronous")
    ),
}
if set(EXPECT_FIELDS) != set(Check) or any(c.value != f.name for c, f in EXPECT_FIELDS.items()):
    raise RuntimeError("EXPECT_FIELDS must cover oculomotor.sim.config.Check exactly")
SCENARIO_FILE = Table(
    (
        req(
            "scenario",
            TAB,
            table=_meta(
                req("duration_s", FLT, **POS), req("seed", INT, minimum=0), opt("base", STR)
            ),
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
                    opt("kind", STR, "kind", choices=("ideal", "rendered")),
                    opt("noise_deg", FLT, "noise_rad", unit=DEG, **NONNEG),
                    # rendered frames (kind = "rendered")
                    opt(
                        "background",
                        STR,
                        "background",
                        choices=("uniform", "gradient", "texture", "clutter"),
                    ),
                    opt("background_level", FLT, "background_level", minimum=0.0, maximum=255.0),
                    opt(
                        "background_contrast",
                        FLT,
                        "background_contrast",
                        minimum=0.0,
                        maximum=255.0,
                    ),
                    opt("sensor_noise", FLT, "sensor_noise", minimum=0.0, maximum=64.0),
                    opt("distractors", INT, "distractors", minimum=0),
                    opt("min_confidence", FLT, "min_confidence", minimum=0.0, maximum=1.0),
                )
            ),
        ),
        req("targets", Kind.TABLES, min_items=1, table=TARGET),
        opt("expect", TAB, table=Table(tuple(EXPECT_FIELDS.values()))),
    )
)
FILE_KINDS = {"plant": PLANT_FILE, "behavior": BEHAVIOR_FILE, "scenario": SCENARIO_FILE}
