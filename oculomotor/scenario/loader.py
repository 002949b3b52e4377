"""Plant, behaviour and scenario files (TOML) loaded into checked, frozen objects.

Files use degrees and seconds; the objects use radians: a key ending in ``_deg``, ``_deg_s`` or
``_deg_s2`` becomes rad, rad/s or rad/s^2, ``_arcsec`` becomes rad, and ``_steps``,
``_steps_s``, ``_steps_s2`` are multiplied by the axis' step size (``resolution_arcsec``).
Every mistake raises :class:`~oculomotor.errors.ConfigError` naming the file, the dotted key
(``targets[0].azimuth.frequency_hz``), what was expected and what came; nothing is returned
half-built. The kind of a file is given by its top-level table ``[plant]``, ``[behavior]`` or
``[scenario]`` (see :func:`check_file`).

Plant file (-> :class:`~oculomotor.models.head.EyePlant`)::

    [plant]
    name = "PTU-D46-17.5"          # required
    description = "..."            # optional

    [camera]                       # required
    frame_rate_hz = 30.0
    width_px = 640
    height_px = 480
    fov_h_deg = 50.0               # or the lens and the sensor (both):
    # focal_length_mm = 6.0        #   fov_h = 2 atan(sensor_width / (2 focal_length))
    # sensor_width_mm = 4.8

    [axes.pan]                     # [axes.pan] and [axes.tilt] both required, same keys
    kind = "velocity_servo"        # or "double_integrator"
    time_constant_s = 0.05         # required for velocity_servo, refused for double_integrator
    resolution_arcsec = 185.1428   # optional, 0 (the default) = continuous axis
    range_steps = [-3090, 3090]    # exactly one of range_deg / range_steps (min < max)
    max_speed_steps_s = 2902       # exactly one of max_speed_deg_s / max_speed_steps_s
    max_accel_steps_s2 = 2000      # exactly one of max_accel_deg_s2 / max_accel_steps_s2
                                   # (a *_steps* key needs resolution_arcsec > 0)

Behaviour file (-> :class:`~oculomotor.automaton.config.Behavior`). The weights ``q``, ``r``,
``lqr_q``, ``lqr_r`` (and the saccade's ``fallback_*``) are unit-free numbers applied to radian
quantities; an optional key left out takes the dataclass default::

    [behavior]
    name = "paper"                 # required
    description = "..."            # optional

    [pursuit]                      # required -> PursuitTuning
    horizon = 3                    # required
    window_deg = 3.0               # required
    v_max_deg_s2 = 30.0            # required
    target_speed_time_constant_s = 4.0   # required; a number > 0, inf or the string "inf"
    norm = "1"                     # optional: "1" or "inf"
    q = [0.0, 0.0, 1.0, 0.05]      # optional, 4 weights >= 0
    r = 0.001                      # optional
    lqr_q = [0.1, 30.0, 0.1]       # optional, 3 weights >= 0
    lqr_r = 1.0                    # optional
    max_accel_deg_s2 = 60.0        # optional: pursuit's acceleration cap (saccades use all)

    [saccade]                      # required -> SaccadeTuning
    n_max = 12                     # required
    landing_window_deg = 1.0       # required
    landing_error_rate_deg_s = 2.0 # required
    landing_rate_deg_s = 90.0      # required
    # optional: q, r, fallback_q, fallback_r, fallback_horizon, norm
    timeout_s = 3.0                # optional -> Behavior.saccade_timeout_s

    [estimator]                    # optional -> EstimatorTuning, every key optional
    jerk_psd_deg2_s5 = 16400.0     # -> jerk_psd [rad^2/s^5] = value * (pi/180)^2
    meas_std_deg = 0.0057          # -> meas_var_rad2 = rad(value)^2
    init_rate_std_deg_s = 5.7      # -> init_rate_var [rad^2/s^2] = rad(value)^2
    init_accel_std_deg_s2 = 57.0   # -> init_accel_var [rad^2/s^4] = rad(value)^2
    jump_deg = 1.5                 # farther than this from the prediction: the target jumped
    coast_frames = 3               # frames without the target pursuit rides out (integer >= 0)
    accel_horizon_s = 0.2          # a saccade holds the acceleration estimate this long (> 0, inf)

    [reacquire]                    # optional
    frames = 3                     # integer >= 1
    radius_deg = 3.0

    [scan]                         # required -> ScanPolicy
    policy = "cover"               # optional: "fixations" (the default) or "cover"
    dwell_s = 0.5                  # optional
    # policy = "fixations" -> FixationCycle:
    fixations_deg = [[-60, 0], [0, 0], [60, 0]]   # required, [pan, tilt] pairs, at least one
    # policy = "cover" -> RangeCover: a grid over the unit's whole range spaced by the field
    # of view, so every direction the unit can point at is seen once a cycle
    overlap = 0.15                 # optional, fraction of a view shared with its neighbour
    # head policies (two or more eyes; see oculomotor.automaton.head_scan), each with overlap:
    # policy = "chameleon" -> ChameleonScan: each eye its own fixations, the other eye's
    #   forward/backward component opposite with a probability
    opposite_probability = 0.9     # optional, in [0, 1]
    # policy = "human" -> ConjugateScan: both eyes on one fixation point, verging on it
    distance_m = 2.0               # optional, > 0, from the head's centre
    # policy = "owl" -> YokedScan: the same unit angles for every eye, moved as one
    # policy = "belief" -> BeliefScan: fixations by expected detection over a shared belief
    #   (oculomotor.automaton.belief_scan; every key optional, docs/design.md says what each is)
    horizon = 2                    # fixations looked ahead, 1..4
    cell_deg = 5.0                 # the belief's grid, at most a quarter of the field of view
    detection_probability = 0.9    # per frame, at the image centre
    edge_fraction = 0.1            # falls to 0 over this outer fraction of the image
    appearance_rate_hz = 0.2       # an absent target appears at this rate
    present_probability = 0.5      # a target is already there at the start
    diffusion_deg_s = 2.0          # its random walk (per square root of a second)
    drift_deg_s = 0.0              # its azimuthal drift
    prior_azimuth_deg = [0, 90]    # optional: it appears within this box (head frame)
    prior_elevation_deg = [-10, 10]

    [coordination]                 # optional -> CoordinationTuning (heads of two eyes or more)
    handover_range_m = 2.0         # where along one eye's line of sight the other is sent
    handover_retry_s = 0.25        # how often a scanning eye is re-aimed at the tracked target
    enabled = true                 # false: no hand-over, no synchronous saccades

Scenario file (-> :class:`~oculomotor.scenario.model.Scenario`, ``source`` = the file's path)::

    [scenario]
    name = "sinusoid-0.10hz"       # required
    description = "..."            # optional
    duration_s = 10.0              # required, > 0
    seed = 1                       # required integer >= 0
    # base = "../paper/sinusoid-0.10hz.toml"  # optional: a twin of that file (a path relative
    #   to this one): its tables, each table given here replacing the base's whole, and the
    #   [scenario] keys given here replacing the base's one by one (the same for
    #   [behavior] base = "paper" in a behaviour file, found like head.behavior)

    [head]                         # required
    plant = "ptu-d46-17.5"         # bare name or relative path (see resolve_reference)
    behavior = "paper"             # idem

    [[head.eyes]]                  # at least one; names unique
    name = "left"
    position_m = [0.0, 0.0, 0.0]   # optional, head frame (X forward, Y left, Z up)
    start = "on_target"            # optional: "on_target" (default) or "scan"
    pan_deg = 0.0                  # optional initial pose, inside the plant's range
    tilt_deg = 0.0

    [camera]                       # optional
    kind = "ideal"                 # or "rendered": frames drawn and searched (oculomotor.vision)
    noise_deg = 0.0                # >= 0, ideal only: Gaussian noise on the image errors
    background = "texture"         # rendered: "uniform", "gradient", "texture" or "clutter"
    background_level = 170.0       # mean grey; level -+ contrast/2 within [80, 255]
    background_contrast = 60.0
    sensor_noise = 2.0             # grey levels, in [0, 64]
    distractors = 0                # lighter discs, dark squares and rings around the head
    min_confidence = 0.5           # the detector's, in [0, 1]
    # what a real camera does, both kinds (oculomotor.sim.camera); defaults: a perfect camera
    latency_frames = 0             # integer 0-10: the eye at frame k sees frame k - latency
    dropout_probability = 0.0      # in [0, 1): a frame with no detection
    outlier_probability = 0.0      # in [0, 1): a false detection outlier_deg from the truth
    outlier_deg = 3.0              # > 0
    exposure_ms = 0.0              # rendered: motion blur over the exposure (<= one frame)

    [actuator]                     # optional: the simulated unit unlike its model (the laws
                                   # are still built from the plant file; oculomotor.sim.actuator)
    accel_scale = 1.0              # > 0: the true acceleration bound over the plant's
    rate_scale = 1.0               # > 0: the true rate bound over the plant's
    resolution_deg = 0.0           # >= 0: the unit moves in whole steps of this (0: continuous)
    command_delay_frames = 0       # integer 0-10: a command takes effect this many frames later
    lag_scale = 1.0                # > 0: the servo's time constant over the plant's

    [[targets]]                    # at least one
    name = "dot"                   # optional
    range_m = 2.0                  # required, > 0
    radius_m = 0.05                # optional, the disc rendered frames draw, < range_m
    [targets.azimuth]              # required
    kind = "sinusoid"
    center_deg = 0.0
    amplitude_deg = 20.0
    frequency_hz = 0.1
    [targets.elevation]            # optional, default kind = "still", value_deg = 0
    kind = "still"
    value_deg = 0.0

    # Profile kinds and their keys (all required unless marked):
    #   still       value_deg
    #   sinusoid    center_deg, amplitude_deg, frequency_hz (> 0), phase_deg (optional, 0)
    #   accelerate  start_deg, base_speed_deg_s, base_duration_s (>= 0), acceleration_deg_s2
    #   step        start_deg, at_s (>= 0), step_deg
    #   step_ramp   start_deg, at_s (>= 0), step_deg, speed_deg_s (Rashbass: a jump, then a ramp)
    #   staircase   start_deg, steps = [[at_s, step_deg], ...] (steps at increasing times)
    #   piecewise   start_deg, start_speed_deg_s,
    #               segments = [[duration_s, accel_deg_s2], ...]   (durations >= 0)

    [expect]                       # optional; each key is an oculomotor.scenario.model.Check
    max_saccades = 0               # integer >= 0
    min_saccades = 1               # integer >= 0, <= max_saccades
    min_in_window_fraction = 0.9   # number in [0, 1]
    lost = false                   # bool
    final_mode = "scan"            # scan, smooth_pursuit, saccade or reacquire
    min_saccade_rate_hz = 0.5      # number >= 0, <= max_saccade_rate_hz
    max_saccade_rate_hz = 3.0      # number >= 0
    saccades_near_direction_changes_s = 0.3   # number > 0
    saccades_reacquire = true      # bool
    lost_after_saccade = 1         # integer >= 1
    max_saccade_overshoot_deg = 0.5  # how far any saccade may carry the camera past the target
    max_saccade_duration_s = 0.5   # the longest saccade
    within_unit_limits = true      # the simulated unit's true rate and acceleration bounds held
"""

from __future__ import annotations

import math
import os
import re
import stat
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from oculomotor.automaton.belief_scan import BeliefScan
from oculomotor.automaton.config import (
    Behavior,
    CoordinationTuning,
    EstimatorTuning,
    FixationCycle,
    RangeCover,
)
from oculomotor.automaton.head_scan import HEAD_POLICIES
from oculomotor.control.tuning import Norm, PursuitTuning, SaccadeTuning
from oculomotor.errors import ConfigError
from oculomotor.models.head import CameraSpec, EyePlant
from oculomotor.models.plant import AxisKind, AxisPlant
from oculomotor.models.trajectory import (
    Accelerate,
    Piecewise,
    Profile,
    Sinusoid,
    Staircase,
    Step,
    StepRamp,
    Still,
    Target,
)
from oculomotor.outputs import kind_of
from oculomotor.scenario.model import (
    ActuatorSpec,
    CameraKind,
    CameraMode,
    Check,
    Expectation,
    EyeSpec,
    Scenario,
    StartMode,
)
from oculomotor.scenario.overrides import Override, apply_overrides, parse_overrides
from oculomotor.scenario.paths import resolve_reference
from oculomotor.scenario.schema import (
    FILE_KINDS,
    OMIT,
    PROFILE_KINDS,
    Section,
    Validator,
)
from oculomotor.values import SCAN_POLICIES

__all__ = ["check_file", "load_behavior", "load_plant", "load_scenario", "resolve_reference"]

PathLike = str | Path
MAX_FILE_BYTES = 1 << 20  # a scenario, plant or behaviour file is a few KB
# a profile's kind is its class' own (Profile.kind); the schema's cases must match them
PROFILES: dict[str, type[Any]] = {
    cls.kind: cls for cls in (Still, Sinusoid, Accelerate, Piecewise, Step, StepRamp, Staircase)
}
# scan policies by name: the declared names (oculomotor.values.SCAN_POLICIES) and no other
POLICIES: dict[str, type[Any]] = {
    "cover": RangeCover,
    "fixations": FixationCycle,
    **HEAD_POLICIES,
    "belief": BeliefScan,
}
if set(PROFILES) != set(PROFILE_KINDS) or set(POLICIES) != set(SCAN_POLICIES):
    raise RuntimeError("the loader's profiles and scan policies must be the schema's")


def load_plant(path: PathLike) -> EyePlant:
    """A plant file -> :class:`EyePlant` (``source`` = the path)."""
    return _plant(str(path), _read(path))


def load_behavior(path: PathLike) -> Behavior:
    """A behaviour file -> :class:`Behavior` (``source`` = the path)."""
    return _behavior(str(path), _read(path))


MAX_BASES = 8  # a chain of behaviour bases longer than this is a loop or a mistake


def _with_base(
    file: str, data: dict[str, Any], kind: str, chain: tuple[str, ...] = ()
) -> dict[str, Any]:
    """A behaviour or scenario file's tables over its base's (``[behavior] base = "..."``,
    ``[scenario] base = "..."``): every table the file has replaces the base's table of that
    name, whole, except the ``[behavior]`` / ``[scenario]`` table itself, whose keys replace
    the base's one by one (a twin keeps the base's duration and seed unless it says); the
    other tables come from the base (itself checked as a file first, so its errors name it)."""
    meta = data.get(kind)
    if not isinstance(meta, dict) or "base" not in meta:
        return data
    key = f"{kind}.base"
    ref = meta["base"]
    if not isinstance(ref, str) or not ref:
        raise ConfigError(f"expected the name or path of a {kind}, got {ref!r}", file=file, key=key)
    if kind == "scenario":
        # a scenario's base is a path, relative to the file's folder (a twin beside its base)
        found = Path(file).absolute().parent / ref
        if not found.is_file():
            raise ConfigError(
                f"expected the path of a scenario file (relative to this file's folder), got "
                f"{ref!r}: {found} does not exist",
                file=file,
                key=key,
            )
        base_file = str(found)
    else:
        try:
            base_file = str(resolve_reference(f"{kind}s", ref, file))
        except ConfigError as exc:
            raise ConfigError(exc.detail, file=file, key=key) from None
    chain = (*chain, str(Path(file).resolve()))
    if str(Path(base_file).resolve()) in chain or len(chain) > MAX_BASES:
        raise ConfigError(
            f"expected a chain of bases without loops, got {' -> '.join([*chain, base_file])}",
            file=file,
            key=key,
        )
    base_data = _read(base_file)
    # the base alone must be a valid file of its kind
    (_behavior if kind == "behavior" else _scenario)(base_file, base_data, chain)
    merged = dict(_with_base(base_file, base_data, kind, chain))
    got = merged.get(kind)
    base_meta: dict[str, Any] = got if isinstance(got, dict) else {}
    merged.update(data)
    merged[kind] = {**base_meta, **{k: v for k, v in meta.items() if k != "base"}}
    return merged


def load_scenario(
    path: PathLike, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] | None = None
) -> Scenario:
    """A scenario file, with the plant and behaviour it names, -> :class:`Scenario`.

    ``overrides``: values set over the files before they are checked, keyed by dotted paths
    (``targets[0].azimuth.frequency_hz``, ``behavior.pursuit.v_max_deg_s2``,
    ``plant.axes.pan.max_accel_steps_s2``; see :mod:`oculomotor.scenario.overrides`)."""
    return _scenario(str(path), _read(path), overrides=tuple(parse_overrides(overrides)))


def check_file(path: PathLike) -> object:
    """Load any of the three kinds of file, told apart by its top-level table."""
    data = _read(path)
    kinds = [k for k in FILE_KINDS if isinstance(data.get(k), dict)]
    if len(kinds) != 1:
        got = f"[{'], ['.join(kinds)}]" if kinds else f"top-level keys {list(data)}"
        raise ConfigError(
            f"expected exactly one top-level table [plant], [behavior] or [scenario]; got {got}",
            file=str(path),
        )
    if kinds[0] == "plant":
        return _plant(str(path), data)
    if kinds[0] == "behavior":
        return _behavior(str(path), data)
    return _scenario(str(path), data)


# --- reading and locating errors -------------------------------------------------------------


def _read_bytes(path: Path) -> bytes:
    """A file's bytes, if it is a regular file of at most :data:`MAX_FILE_BYTES`. What it is
    is asked of ``os.stat`` before it is opened (opening a FIFO waits for a writer, for ever
    if none comes; ``/dev/zero`` never ends), and at most one byte over the limit is read
    (the file may grow between the two)."""
    mode = os.stat(path).st_mode
    if not stat.S_ISREG(mode):
        raise ConfigError(f"expected a regular TOML file, got {kind_of(mode)}", file=str(path))
    with open(path, "rb") as f:
        raw = f.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(
            f"expected a TOML file of at most {MAX_FILE_BYTES} bytes, got more", file=str(path)
        )
    return raw


def _read(path: PathLike) -> dict[str, Any]:
    if not isinstance(path, str | os.PathLike) or not str(path):
        raise ConfigError(f"expected the path of a TOML file, got {path!r}", key="path")
    try:
        # a UTF-8 byte-order mark (some editors write one) is not part of the text
        text = _read_bytes(Path(path)).decode("utf-8-sig")
    except OSError as exc:
        raise ConfigError(f"cannot read the file: {exc.strerror or exc}", file=str(path)) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"expected UTF-8 text, got {exc.reason} at byte {exc.start}", file=str(path)
        ) from exc
    try:
        return tomllib.loads(text)
    except RecursionError as exc:
        raise ConfigError(
            "expected tables and arrays nested a few levels deep, got nesting too deep to read",
            file=str(path),
        ) from exc
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        at = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
        if at:
            msg = f"line {at.group(1)}, column {at.group(2)}: {msg[: at.start()]}"
        raise ConfigError(f"TOML syntax error at {msg}", file=str(path)) from exc


@contextmanager
def _located(file: str, sec: Section) -> Iterator[None]:
    """Re-raise an object's own check with the file and the file's dotted key."""
    try:
        yield
    except ConfigError as exc:
        if exc.file is not None:
            raise
        raise ConfigError(exc.detail, file=file, key=sec.map_key(exc.key) or None) from exc
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"bad value: {exc}", file=file, key=sec.path or None) from exc


def _root(file: str, kind: str, data: dict[str, Any]) -> Section:
    return Validator(file).table(FILE_KINDS[kind], data, "")


# --- builders --------------------------------------------------------------------------------


def _axis(file: str, sec: Section) -> AxisPlant:
    v = sec.values
    lo, hi = v[sec.given("range_deg", "range_steps")]
    tau, res = v.get("time_constant_s", OMIT), v["resolution_arcsec"]
    with _located(file, sec):
        return AxisPlant(
            kind=AxisKind(v["kind"]),
            angle_min_rad=lo,
            angle_max_rad=hi,
            max_rate_rad_s=v[sec.given("max_speed_deg_s", "max_speed_steps_s")],
            max_accel_rad_s2=v[sec.given("max_accel_deg_s2", "max_accel_steps_s2")],
            time_constant_s=0.0 if tau is OMIT else tau,
            resolution_rad=0.0 if res is OMIT else res,
        )


def _plant(file: str, data: dict[str, Any]) -> EyePlant:
    root = _root(file, "plant", data)
    cam, axes = root.values["camera"], root.values["axes"]
    kw = cam.kwargs()
    focal, sensor = kw.pop("focal_length_mm", None), kw.pop("sensor_width_mm", None)
    if (focal is None) != (sensor is None):
        missing = "sensor_width_mm" if sensor is None else "focal_length_mm"
        raise ConfigError(
            "expected focal_length_mm and sensor_width_mm together (the field of view is "
            f"2 atan(sensor_width / (2 focal_length))), got no {missing}",
            file=file,
            key=f"camera.{missing}",
        )
    if focal is not None:
        kw["fov_h_rad"] = 2.0 * math.atan(sensor / (2.0 * focal))
    with _located(file, cam):
        camera = CameraSpec(**kw)
    pan, tilt = _axis(file, axes.values["pan"]), _axis(file, axes.values["tilt"])
    with _located(file, root):
        return EyePlant(
            name=root.values["plant"].values["name"], pan=pan, tilt=tilt, camera=camera, source=file
        )


def _tuning(file: str, sec: Section, cls: type[Any]) -> Any:
    kw = sec.kwargs()
    if "norm" in kw:
        kw["norm"] = Norm(kw["norm"])
    with _located(file, sec):
        return cls(**kw)


def _behavior(
    file: str,
    data: dict[str, Any],
    chain: tuple[str, ...] = (),
    overrides: tuple[Override, ...] = (),
) -> Behavior:
    # with a base, the file's tables are checked over the base's (itself checked first)
    data = apply_overrides(_with_base(file, data, "behavior", chain), overrides, file, "behavior")
    root = _root(file, "behavior", data)
    v = root.values
    pursuit = _tuning(file, v["pursuit"], PursuitTuning)
    saccade = _tuning(file, v["saccade"], SaccadeTuning)
    estimator = _tuning(file, v["estimator"], EstimatorTuning)
    scan = _tuning(file, v["scan"], POLICIES[v["scan"].values["policy"]])
    coordination = _tuning(file, v["coordination"], CoordinationTuning)
    extra = v["reacquire"].kwargs()
    timeout = v["saccade"].values["timeout_s"]
    if timeout is not OMIT:
        extra["saccade_timeout_s"] = timeout
    with _located(file, root):
        return Behavior(
            name=v["behavior"].values["name"],
            pursuit=pursuit,
            saccade=saccade,
            estimator=estimator,
            scan=scan,
            coordination=coordination,
            source=file,
            **extra,
        )


def _profile(file: str, sec: Section) -> Profile:
    with _located(file, sec):
        return PROFILES[sec.values["kind"]](**sec.kwargs())


def _eyes(file: str, head: Section) -> tuple[EyeSpec, ...]:
    eyes = []
    for sec in head.values["eyes"]:
        kw = sec.kwargs()
        if "start" in kw:
            kw["start"] = StartMode(kw["start"])
        with _located(file, sec):
            eyes.append(EyeSpec(**kw))
    return tuple(eyes)


def _expectations(file: str, sec: Section) -> tuple[Expectation, ...]:
    # cross-checks (min <= max) are the Scenario's own, as for an object built in Python
    with _located(file, sec):
        return tuple(Expectation(check=Check(n), limit=sec.values[n]) for n in sec.present)


def _scenario(
    file: str,
    data: dict[str, Any],
    chain: tuple[str, ...] = (),
    overrides: tuple[Override, ...] = (),
) -> Scenario:
    data = apply_overrides(_with_base(file, data, "scenario", chain), overrides, file, "scenario")
    root = _root(file, "scenario", data)
    meta, head, v = root.values["scenario"], root.values["head"], root.values
    plant_file = str(resolve_reference("plants", head.values["plant"], file))
    plant = _plant(plant_file, apply_overrides(_read(plant_file), overrides, plant_file, "plant"))
    behavior_file = str(resolve_reference("behaviors", head.values["behavior"], file))
    behavior = _behavior(behavior_file, _read(behavior_file), overrides=overrides)
    eyes = _eyes(file, head)
    cam = v["camera"].kwargs()
    if "kind" in cam:
        cam["kind"] = CameraKind(cam["kind"])
    with _located(file, v["camera"]):
        camera = CameraMode(**cam)
    with _located(file, v["actuator"]):
        actuator = ActuatorSpec(**v["actuator"].kwargs())
    targets = []
    for sec in v["targets"]:
        profiles = {k: _profile(file, sec.values[k]) for k in ("azimuth", "elevation")}
        with _located(file, sec):
            radius = sec.values["radius_m"]
            size: dict[str, float] = {} if radius is OMIT else {"radius_m": radius}
            targets.append(
                Target(
                    profiles["azimuth"],
                    profiles["elevation"],
                    range_m=sec.values["range_m"],
                    **size,
                )
            )
    with _located(file, root):
        return Scenario(
            name=meta.values["name"],
            duration_s=meta.values["duration_s"],
            seed=meta.values["seed"],
            plant=plant,
            behavior=behavior,
            eyes=eyes,
            targets=tuple(targets),
            camera=camera,
            actuator=actuator,
            expectations=_expectations(file, v["expect"]),
            description=meta.values["description"],
            source=file,
        )
