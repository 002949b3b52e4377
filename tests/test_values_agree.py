"""A file and the Python API refuse the same values, naming the same key.

Every value declared in :mod:`oculomotor.values` (and every ``[expect]`` limit, declared
beside its Check) is set to values outside its declaration (a
bound broken, a wrong type, nan) once in a scenario file (a copy of a shipped scenario in a
temporary folder, loaded with ``load_scenario``; values of its behaviour file are set through
the loader's overrides, which edit the file's data before it is checked) and once from Python
(``dataclasses.replace`` or the constructor), and both must raise a ConfigError naming the
value's key. A value declared without a case here fails the test, so a new one cannot slip by.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import oculomotor
from oculomotor import values as decl
from oculomotor.automaton.belief_scan import BeliefScan
from oculomotor.automaton.config import CoordinationTuning, FixationCycle, RangeCover
from oculomotor.automaton.head_scan import ChameleonScan, ConjugateScan
from oculomotor.errors import ConfigError
from oculomotor.models.kinematics import Pinhole
from oculomotor.models.trajectory import Accelerate, Piecewise, Sinusoid, StepRamp, Still
from oculomotor.scenario import schema
from oculomotor.scenario.model import LIMITS, Check, Expectation
from oculomotor.vision.render import Background, Renderer

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml"
SC = oculomotor.load_scenario(PAPER)
R = dataclasses.replace
PIN = Pinhole(64, 48, 0.8)


Build = Callable[[str, Any], Any]


def _scan(cls: type[Any], policy: str) -> tuple[str, Build, dict[str, Any]]:
    return "behavior.", lambda attr, x: cls(**{attr: x}), {"behavior.scan.policy": policy}


def _obj(get: Callable[[], Any]) -> Build:
    return lambda attr, x: R(get(), **{attr: x})


# key (or its table) -> (prefix of the override key, build(attr, bad) from Python, extra
# overrides for the file)
EYE = ("head.eyes[0].", _obj(lambda: SC.eyes[0]), {})
WHERE: dict[str, tuple[str, Build, dict[str, Any]]] = {
    "scenario": ("", _obj(lambda: SC), {}),
    "camera": ("", _obj(lambda: SC.camera), {}),
    "actuator": ("", _obj(lambda: SC.actuator), {}),
    "estimator": ("behavior.", _obj(lambda: SC.behavior.estimator), {}),
    "reacquire": ("behavior.", _obj(lambda: SC.behavior), {}),
    "saccade.timeout_s": ("behavior.", _obj(lambda: SC.behavior), {}),
    "pursuit": ("behavior.", _obj(lambda: SC.behavior.pursuit), {}),
    "saccade": ("behavior.", _obj(lambda: SC.behavior.saccade), {}),
    "coordination": ("behavior.", lambda attr, x: CoordinationTuning(**{attr: x}), {}),
    "expect": ("", lambda attr, x: Expectation(Check(attr), x), {}),
}
PLANT_CAMERA = {"frame_rate_hz", "width_px", "height_px", "fov_h_deg"}
SCAN = {
    "scan.policy": _scan(RangeCover, "cover"),
    "scan.dwell_s": _scan(RangeCover, "cover"),
    "scan.overlap": _scan(RangeCover, "cover"),
    "scan.fixations_deg": _scan(FixationCycle, "fixations"),
    "scan.opposite_probability": _scan(ChameleonScan, "chameleon"),
    "scan.distance_m": _scan(ConjugateScan, "human"),
    **{
        "scan." + k: _scan(BeliefScan, "belief")
        for k in (
            "horizon",
            "cell_deg",
            "detection_probability",
            "edge_fraction",
            "appearance_rate_hz",
            "present_probability",
            "diffusion_deg_s",
            "drift_deg_s",
            "prior_azimuth_deg",
            "prior_elevation_deg",
        )
    },
}
# a good profile of each kind: (file table, the class, its keyword arguments)
PROFILES: dict[str, tuple[dict[str, Any], type[Any], dict[str, Any]]] = {
    "still": ({"value_deg": 1.0}, Still, {"value_rad": 0.1}),
    "sinusoid": (
        {"center_deg": 0.0, "amplitude_deg": 10.0, "frequency_hz": 0.1, "phase_deg": 0.0},
        Sinusoid,
        {"center_rad": 0.0, "amplitude_rad": 0.2, "frequency_hz": 0.1, "phase_rad": 0.0},
    ),
    "accelerate": (
        {"start_deg": 0, "base_speed_deg_s": 1, "base_duration_s": 1, "acceleration_deg_s2": 1},
        Accelerate,
        {"start_rad": 0, "base_speed_rad_s": 0.1, "base_duration_s": 1, "acceleration_rad_s2": 1},
    ),
    "piecewise": (
        {"start_deg": 0.0, "start_speed_deg_s": 1.0, "segments": [[1.0, 1.0]]},
        Piecewise,
        {"start_rad": 0.0, "start_speed_rad_s": 0.1, "segments": ((1.0, 0.1),)},
    ),
    "step_ramp": (
        {"start_deg": 0.0, "at_s": 1.0, "step_deg": 1.0, "speed_deg_s": 1.0},
        StepRamp,
        {"start_rad": 0.0, "at_s": 1.0, "step_rad": 0.1, "speed_rad_s": 0.1},
    ),
}
# the attribute of the object that holds each value (the file's key when not listed)
ATTR = {
    "scan.cell_deg": "cell_rad",
    "scan.diffusion_deg_s": "diffusion_rad_s",
    "scan.drift_deg_s": "drift_rad_s",
    "scan.prior_azimuth_deg": "prior_azimuth_rad",
    "scan.prior_elevation_deg": "prior_elevation_rad",
    "scenario.name": "name",
    "scenario.duration_s": "duration_s",
    "scenario.seed": "seed",
    "pan_deg": "pan_rad",
    "tilt_deg": "tilt_rad",
    "rest_deg": "rest_rad",
    "camera.noise_deg": "noise_rad",
    "camera.exposure_ms": "exposure_s",
    "camera.fov_h_deg": "fov_h_rad",
    "estimator.jerk_psd_deg2_s5": "jerk_psd",
    "estimator.meas_std_deg": "meas_var_rad2",
    "estimator.init_rate_std_deg_s": "init_rate_var",
    "estimator.init_accel_std_deg_s2": "init_accel_var",
    "estimator.jump_deg": "jump_rad",
    "reacquire.frames": "reacquire_frames",
    "reacquire.radius_deg": "reacquire_radius_rad",
    "saccade.timeout_s": "saccade_timeout_s",
    "scan.fixations_deg": "fixations",
}
for _v in decl.__dict__.values():  # pursuit, saccade and profile values: *_deg* holds *_rad*
    if isinstance(_v, decl.Value) and _v.key not in ATTR and "_deg" in _v.name:
        ATTR[_v.key] = _v.name.replace("_deg", "_rad")
FILE_ONLY = {"scan.policy", "camera.focal_length_mm", "camera.sensor_width_mm"}
# an axis' range and limits in steps: the object holds them in radians, checked by the
# degree twin of each
FILE_ONLY |= {"range_steps", "max_speed_steps_s", "max_accel_steps_s2"}
AXIS = {
    "kind": "velocity_servo",
    "time_constant_s": 0.05,
    "resolution_arcsec": 185.1428,
    "range_deg": [-150.0, 150.0],
    "max_speed_deg_s": 100.0,
    "max_accel_deg_s2": 300.0,
}
assert schema.AXIS.variant is not None
AXIS_FIELDS = (*schema.AXIS.fields, *(f for c in schema.AXIS.variant.cases.values() for f in c))
AXIS_KEYS = {f.name for f in AXIS_FIELDS}
AXIS_ATTR = {
    "scan.cell_deg": "cell_rad",
    "scan.diffusion_deg_s": "diffusion_rad_s",
    "scan.drift_deg_s": "drift_rad_s",
    "scan.prior_azimuth_deg": "prior_azimuth_rad",
    "scan.prior_elevation_deg": "prior_elevation_rad",
    "kind": "kind",
    "time_constant_s": "time_constant_s",
    "resolution_arcsec": "resolution_rad",
    "max_speed_deg_s": "max_rate_rad_s",
    "max_accel_deg_s2": "max_accel_rad_s2",
}


def _axis(attr: str, x: Any) -> Any:
    if attr == "range_deg":
        return R(SC.plant.pan, angle_min_rad=x[0], angle_max_rad=x[-1])
    return R(SC.plant.pan, **{AXIS_ATTR[attr]: x})


# taken from Python only (by the renderer), checked in test_python_only_values
PYTHON_ONLY = {"camera.background.seed", "camera.noise_std"}

DECLARED = [x for x in vars(decl).values() if isinstance(x, decl.Value)] + list(LIMITS.values())
FILE_VALUES = [x for x in DECLARED if x.key not in PYTHON_ONLY]


def bad_values(x: decl.Value) -> list[Any]:
    """File values (file units) outside the declaration."""
    if x.kind is decl.Kind.BOOL:
        return [1, "yes"]
    if x.kind is decl.Kind.STR:
        return ["nope", 3] if x.choices else [3]
    if x.kind is decl.Kind.NUMBERS:
        n = x.length or 1
        out_of_bounds = [] if x.minimum is None else [[x.minimum - 1.0] * n]
        return [[0.0] * (n + 1), [math.nan] * n, *out_of_bounds]
    if x.kind is decl.Kind.ROWS:
        return [[], [[0.0, math.nan]]]
    out: list[Any] = ["abc"] if x.kind is decl.Kind.FLOAT else [1.5, True]

    # the nearest values outside each bound, so that a bound moved a little on one side only
    # is caught (an integer's are one away; a number's a millionth, above any unit's rounding)
    def gap(bound: float) -> float:
        return 1 if x.kind is decl.Kind.INT else 1e-6 * max(1.0, abs(bound))

    if x.minimum is not None:
        out.append(x.minimum if x.exclusive else x.minimum - gap(x.minimum))
    if x.maximum is not None:
        out.append(x.maximum if x.exclusive_max else x.maximum + gap(x.maximum))
    if x.kind is decl.Kind.FLOAT:
        out.append(math.nan)
        if not x.allow_inf:
            out.append(math.inf)
    return out


def to_si(x: decl.Value, bad: Any, unit: decl.Unit | None = None) -> Any:
    """A file value in the SI unit the objects hold (non-numbers unchanged)."""
    unit = x.unit if unit is None else unit
    if isinstance(bad, list):
        cols = x.column_units or (x.unit,) * len(bad)
        return tuple(
            tuple(to_si(x, c, u) for c, u in zip(r, cols, strict=False))
            if isinstance(r, list)
            else to_si(x, r)
            for r in bad
        )
    if unit is None or isinstance(bad, bool) or not isinstance(bad, int | float):
        return bad
    si = bad * unit.factor
    return math.copysign(si * si, si) if unit.square else si


def where(x: decl.Value, bad: Any) -> tuple[dict[str, Any], str, Build | None]:
    """For a bad value: the file's overrides, the key the file's error names, and how to
    build the object from Python (None: no object holds the value)."""
    if x.key in AXIS_KEYS:
        table = dict(AXIS)
        if "_steps" in x.name:  # the steps spelling in place of the degrees'
            deg = x.name.replace("_steps", "_deg")
            table[x.name] = table.pop(deg)
        table[x.name] = bad
        return {"plant.axes.pan": table}, "axes.pan." + x.key, None
    if x.name in PLANT_CAMERA and x.key.startswith("camera."):
        return {"plant." + x.key: bad}, x.key, _obj(lambda: SC.plant.camera)
    if x.key in ("camera.focal_length_mm", "camera.sensor_width_mm"):
        cam = {"frame_rate_hz": 30, "width_px": 64, "height_px": 48}
        lens = {"focal_length_mm": 6.0, "sensor_width_mm": 4.8, x.name: bad}
        return {"plant.camera": {**cam, **lens}}, x.key, None
    if x.key in ("range_m", "radius_m"):
        return {"targets[0]." + x.key: bad}, "targets[0]." + x.key, _obj(lambda: SC.targets[0])
    kind = next((k for k, p in PROFILES.items() if x.name in p[0]), None)
    if kind is not None:
        table, cls, kwargs = PROFILES[kind]
        key = "targets[0].azimuth"
        over = {key: {"kind": kind, **table, x.name: bad}}
        return over, f"{key}.{x.key}", lambda attr, y: cls(**{**kwargs, attr: y})
    if x.key in SCAN:
        prefix, build, extra = SCAN[x.key]
    elif "." not in x.key:
        prefix, build, extra = EYE
    else:
        prefix, build, extra = WHERE.get(x.key) or WHERE[x.key.split(".", 1)[0]]
    file_key = prefix.removeprefix("behavior.") + x.key
    return {**extra, prefix + x.key: bad}, file_key, None if x.key in FILE_ONLY else build


CASES = [pytest.param(x, bad, id=f"{x.key}={bad!r}") for x in FILE_VALUES for bad in bad_values(x)]


def test_every_declared_value_has_a_case() -> None:
    keys = {x.key for x in DECLARED}
    assert len(keys) == len(DECLARED), "a key declared twice"
    for x in FILE_VALUES:
        where(x, 0)  # raises KeyError for a value no case covers
    assert all(LIMITS[c].name == c.value for c in Check)


@pytest.mark.parametrize(("value", "bad"), CASES)
def test_a_file_and_python_refuse_the_same_value(
    tmp_path: Path, value: decl.Value, bad: Any
) -> None:
    overrides, file_key, build = where(value, bad)
    path = tmp_path / "s.toml"
    path.write_text(PAPER.read_text())
    with pytest.raises(ConfigError) as from_file:
        oculomotor.load_scenario(path, overrides)
    err = from_file.value
    # the file names the key (an element of an array is named below it)
    assert err.key is not None and err.key.startswith(file_key), str(err)
    assert "expected" in str(err) and err.file is not None
    if value.key in AXIS_KEYS and value.key not in FILE_ONLY:
        # the axis names a value a file spells in degrees or steps by an alias, which the
        # loader maps to the key the file gave
        with pytest.raises(ConfigError) as from_axis:
            _axis(value.key, to_si(value, bad))
        field = next(f for f in AXIS_FIELDS if f.name == value.name)
        names = (field.name, field.attr, *field.aliases)
        base = (from_axis.value.key or "").split("[")[0]
        assert base in names and "expected" in str(from_axis.value), str(from_axis.value)
    if build is None:
        return
    attr = ATTR.get(value.key, value.name)
    with pytest.raises(ConfigError) as from_python:
        build(attr, to_si(value, bad))
    got = from_python.value
    assert got.key is not None and got.key.startswith(value.key), str(got)
    assert "expected" in str(got)
    # the same key to the element: the file's key ends with the Python one
    assert err.key == file_key.removesuffix(value.key) + got.key, (str(err), str(got))


@pytest.mark.parametrize(
    ("build", "key"),
    [
        (lambda: Background(seed=1.5), "camera.background.seed"),
        (lambda: Renderer(PIN, noise_std=-1.0), "camera.noise_std"),
        (lambda: Renderer(PIN, noise_std=300.0), "camera.noise_std"),
    ],
)
def test_python_only_values(build: Callable[[], Any], key: str) -> None:
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.key == key and "expected" in str(info.value)


def test_a_config_error_is_a_value_error() -> None:
    with pytest.raises(ValueError, match=r"scenario\.seed"):
        R(SC, seed=-1)
