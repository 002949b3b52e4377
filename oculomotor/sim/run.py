"""``simulate``: the loop (:mod:`oculomotor.sim.loop`) with simulated parts.

The default parts are an ideal measurement source per eye (exact ``K_im`` plus the scenario's
noise), a simulated unit per eye, simulated time, and the trace and transition sinks the
result is made of. Any of them can be replaced from Python: ``sources`` (per eye), extra
``sinks``, a ``scan`` policy, the ``laws``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from oculomotor.arguments import (
    CheckedSource,
    described,
    expect_instance,
    expect_mapping,
    expect_methods,
    expect_sequence,
    expect_stream,
)
from oculomotor.automaton.chart import Mode
from oculomotor.automaton.eye import AxisState, ChartEngine, Eye, EyeState, SensorModel
from oculomotor.automaton.head import CoordinationTuning, HeadCoordinator
from oculomotor.automaton.head_scan import head_view
from oculomotor.automaton.scan import AnyScanPolicy, ScanPolicy, bind_policy
from oculomotor.control.cache import DiskCache
from oculomotor.control.law import UnitLaws
from oculomotor.control.laws import Backend, build_laws
from oculomotor.errors import ConfigError
from oculomotor.models import kinematics as kin
from oculomotor.models.geometry import unit_angles
from oculomotor.models.head import Head, HeadEye
from oculomotor.models.plant import AxisPlant
from oculomotor.progress import STDERR, Stream
from oculomotor.scenario.model import CameraKind, EyeSpec, Scenario, StartMode
from oculomotor.sim.actuator import simulated_unit
from oculomotor.sim.binocular import RangeSink
from oculomotor.sim.camera import with_effects
from oculomotor.sim.loop import EyeSlot, HeadLoop
from oculomotor.sim.parts import (
    Actuator,
    Clock,
    IdealSource,
    MeasurementSource,
    Scene,
    SimClock,
    Sink,
)
from oculomotor.sim.rendered import RenderedSource, place_distractors
from oculomotor.sim.result import SimResult
from oculomotor.sim.sinks import TraceSink, TransitionLog
from oculomotor.vision.render import Background

_RATE_DT_S = 1e-4  # half-width of the central difference that gives a target's start rate


def scenario_laws(
    scenario: Scenario,
    backend: Backend | str = Backend.EXPLICIT,
    cache: DiskCache | None = None,
    stream: Stream = STDERR,
) -> UnitLaws:
    """The laws of a scenario's plant and behaviour (:func:`oculomotor.control.laws.build_laws`)."""
    b = scenario.behavior
    return build_laws(
        scenario.plant, b.pursuit, b.saccade, backend=backend, cache=cache, stream=stream
    )


def ideal_sources(
    scenario: Scenario, rng: np.random.Generator | None = None
) -> dict[str, IdealSource]:
    """The default measurement source of every eye: exact image errors plus the scenario's
    camera noise, all drawing from one generator (default: the scenario's seed)."""
    cam = scenario.plant.camera
    pinhole = kin.Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
    rng = scenario.rng() if rng is None else rng
    return {e.name: IdealSource(pinhole, scenario.camera.noise_rad, rng) for e in scenario.eyes}


def rendered_sources(
    scenario: Scenario, rng: np.random.Generator | None = None
) -> dict[str, RenderedSource]:
    """Rendered frames and the detector for every eye (``[camera] kind = "rendered"``): the
    scenario's background, sensor noise and distractors (placed from the scenario's seed),
    each target drawn at its ``radius_m``."""
    cam = scenario.plant.camera
    pinhole = kin.Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
    m = scenario.camera
    rng = scenario.rng() if rng is None else rng
    background = Background(
        m.background, m.background_level, m.background_contrast, seed=scenario.seed
    )
    distractors = place_distractors(m.distractors, rng)
    radii = [t.radius_m for t in scenario.targets]
    return {
        e.name: RenderedSource(
            pinhole, radii, background, m.sensor_noise, rng, distractors, m.min_confidence
        )
        for e in scenario.eyes
    }


def _on_target_start(scene: Scene, head_eye: HeadEye) -> tuple[EyeState, tuple[float, float]]:
    """The unit state aligned with the primary target at t = 0, rates matched."""
    mount = head_eye.mount
    a0 = unit_angles(mount, scene.at(0.0).points[0])
    lo = unit_angles(mount, scene.at(-_RATE_DT_S).points[0])
    hi = unit_angles(mount, scene.at(_RATE_DT_S).points[0])
    if a0 is None or lo is None or hi is None:
        raise ConfigError(
            f"eye '{head_eye.name}' starts on a target that is at the eye",
            key="head.eyes.start",
        )
    rates = (
        kin.wrap_angle(hi[0] - lo[0]) / (2 * _RATE_DT_S),
        (hi[1] - lo[1]) / (2 * _RATE_DT_S),
    )
    state = EyeState(AxisState(a0[0], rates[0]), AxisState(a0[1], rates[1]))
    return state, rates


@dataclass
class Rig:
    """A scenario's loop parts, built (:func:`build_rig`): the eyes with their sources and
    units, the scene, the head and its coordinator (None for one eye)."""

    scenario: Scenario
    slots: list[EyeSlot]
    scene: Scene
    head: Head
    coordinator: HeadCoordinator | None
    period_s: float
    n_ticks: int

    def loop(self, sinks: Sequence[Sink]) -> HeadLoop:
        return HeadLoop(
            self.slots, self.scene, sinks=sinks, head=self.head, coordinator=self.coordinator
        )


def start_states(scenario: Scenario) -> dict[str, tuple[EyeState, tuple[float, float] | None]]:
    """Each eye's unit state at t = 0 and, for an eye that starts on its target, the target's
    unit-frame rates then (None for an eye that starts scanning)."""
    head = scenario.build_head()
    scene = Scene(scenario.targets)
    out: dict[str, tuple[EyeState, tuple[float, float] | None]] = {}
    for spec, head_eye in zip(scenario.eyes, head.eyes, strict=True):
        if spec.start is StartMode.ON_TARGET:
            out[spec.name] = _on_target_start(scene, head_eye)
        else:
            state = EyeState(AxisState(spec.pan_rad, 0.0), AxisState(spec.tilt_rad, 0.0))
            out[spec.name] = (state, None)
    return out


def _check_eye_names(scenario: Scenario, **given: object) -> None:
    """Every per-eye mapping (``laws``, ``sources``, ``actuators``) names eyes of the scenario."""
    names = [e.name for e in scenario.eyes]
    for what, value in given.items():
        if isinstance(value, Mapping):
            unknown = sorted(set(value) - set(names))
            if unknown:
                raise ConfigError(f"expected eye names {names}, got {unknown}", key=what)


_SCAN_METHODS = ("fixation", "for_unit", "for_head")  # an eye's, a unit's or a head's policy


def _check_arguments(
    scenario: object,
    laws: object,
    cache: object,
    sources: object,
    actuators: object,
    scan: object,
    engine: object,
    stream: object,
) -> tuple[ChartEngine, dict[str, MeasurementSource]]:
    """Every argument of :func:`build_rig` of the type or protocol it must have, checked
    before any work, each error naming its argument (:mod:`oculomotor.arguments`). Returns
    the chart engine and the caller's sources, each wrapped so its answers are checked."""
    expect_instance(scenario, Scenario, "scenario", "a Scenario (see oculomotor.load_scenario)")
    if laws is not None and not isinstance(laws, UnitLaws):
        expect_mapping(laws, "laws", "eye names to UnitLaws")
    if cache is not None:
        hint = f" (DiskCache({str(cache)!r}))" if isinstance(cache, str | os.PathLike) else ""
        expect_instance(cache, DiskCache, "cache", f"None or a DiskCache{hint}")
    given: dict[str, MeasurementSource] = {}
    if sources is not None:
        for name, src in expect_mapping(sources, "sources", "eye names to sources").items():
            given[name] = CheckedSource(src, f"sources[{name!r}]")
    if actuators is not None:
        for name, unit in expect_mapping(actuators, "actuators", "eye names to units").items():
            expect_methods(unit, ("state", "apply"), f"actuators[{name!r}]", "an actuator")
    if scan is not None and not any(callable(getattr(scan, m, None)) for m in _SCAN_METHODS):
        raise ConfigError(
            f"expected a scan policy (with fixation(), for_unit() or for_head()), got "
            f"{described(scan)}",
            key="scan",
        )
    try:
        chart_engine = ChartEngine(engine)
    except ValueError:
        raise ConfigError(
            f"expected one of {[e.value for e in ChartEngine]}, got {described(engine)}",
            key="engine",
        ) from None
    expect_stream(stream)
    return chart_engine, given


def _check_sinks(sinks: object) -> tuple[Sink, ...]:
    """``sinks``: a list or tuple of objects with the four methods of a sink."""
    out = expect_sequence(sinks, "sinks", "sinks")
    for i, sink in enumerate(out):
        expect_methods(
            sink, ("on_start", "on_tick", "on_transition", "on_end"), f"sinks[{i}]", "a sink"
        )
    return out


def _scan_per_eye(scenario: Scenario, head: Head, policy: AnyScanPolicy | None) -> dict:
    """A head scan policy's per-eye policies (:meth:`for_head`); empty for an eye policy."""
    for_head = getattr(policy, "for_head", None)
    if for_head is None:
        return {}
    plant = scenario.plant
    names = [e.name for e in scenario.eyes]
    axes = [(plant.pan, plant.tilt)] * len(head.eyes)
    mounts = [e.mount for e in head.eyes]
    view = head_view(names, mounts, axes, plant.camera.field_of_view_rad, plant.camera.period_s)
    return dict(for_head(view, scenario.seed))


def sensor_model(scenario: Scenario) -> SensorModel:
    """What an eye of ``scenario`` knows of its camera: its noise, latency, dropouts and
    false detections (the detector's own spread on rendered frames is not added: a filter
    told of it lags the target more than the spread costs, measured on the rendered 0.6 Hz
    sinusoid)."""
    cam = scenario.camera
    return SensorModel(
        noise_rad=cam.noise_rad,
        latency_frames=cam.latency_frames,
        dropout_probability=cam.dropout_probability,
        outlier_probability=cam.outlier_probability,
    )


def _eye(
    scenario: Scenario,
    spec: EyeSpec,
    laws: UnitLaws | Mapping[str, UnitLaws],
    scan: ScanPolicy | None,
    engine: ChartEngine,
    start: tuple[EyeState, tuple[float, float] | None],
) -> Eye:
    """One eye of the rig, with its laws, scan policy and start mode (on its target, rates
    matched, or scanning)."""
    eye_laws = laws[spec.name] if isinstance(laws, Mapping) else laws
    if isinstance(eye_laws, Mapping) or not isinstance(eye_laws, UnitLaws):
        raise ConfigError(
            f"expected UnitLaws for eye '{spec.name}', got {type(eye_laws).__name__}",
            key="laws",
        )
    on_target = spec.start is StartMode.ON_TARGET
    eye = Eye(
        spec.name,
        scenario.behavior,
        eye_laws,
        scan=scan,
        start=Mode.SMOOTH_PURSUIT if on_target else Mode.SCAN,
        engine=engine,
        field_of_view_rad=scenario.plant.camera.field_of_view_rad,
        sensor=sensor_model(scenario),
    )
    state, rates = start
    if rates is not None:
        eye.start_on_target((state.pan.angle_rad, state.tilt.angle_rad), rates)
    return eye


class _Axis(NamedTuple):
    """What :func:`~oculomotor.automaton.scan.bind_policy` reads of an axis' laws: its plant."""

    axis: AxisPlant


def preflight(
    scenario: Scenario, scan: ScanPolicy | None = None
) -> tuple[Head, dict[str, ScanPolicy], dict[str, tuple[EyeState, tuple[float, float] | None]]]:
    """What a run checks of its scenario before any law is built, and builds the rig from:
    the head, each eye's scan policy made concrete for its head (and unit) and each eye's
    start. ``oculomotor check`` calls it too, so it refuses exactly what a run refuses (the
    laws aside: their build is the run's). ``scan``: a policy for every eye (default: the
    behaviour's)."""
    head = scenario.build_head()
    policy = scenario.behavior.scan if scan is None else scan
    per_eye = _scan_per_eye(scenario, head, policy)
    plant = scenario.plant
    axes = (_Axis(plant.pan), _Axis(plant.tilt))
    fov = plant.camera.field_of_view_rad
    for spec in scenario.eyes:  # as each Eye binds its policy to its unit, and starts it
        bind_policy(per_eye.get(spec.name, policy), axes, fov, spec.name).fixation(spec.name, 0)
    return head, per_eye, start_states(scenario)


def build_rig(
    scenario: Scenario,
    laws: UnitLaws | Mapping[str, UnitLaws] | None = None,
    *,
    backend: Backend | str = Backend.EXPLICIT,
    cache: DiskCache | None = None,
    sources: Mapping[str, MeasurementSource] | None = None,
    actuators: Mapping[str, Actuator] | None = None,
    scan: ScanPolicy | None = None,
    engine: ChartEngine | str = ChartEngine.TABLE,
    stream: Stream = STDERR,
) -> Rig:
    """The parts :func:`simulate` runs, for any loop: ``actuators`` (per eye name) replace the
    simulated units (a real-time runner passes serial units), ``sources`` the measurement
    sources; the rest as :func:`simulate` says."""
    chart_engine, given = _check_arguments(
        scenario, laws, cache, sources, actuators, scan, engine, stream
    )
    _check_eye_names(scenario, laws=laws, sources=sources, actuators=actuators)
    policy = scenario.behavior.scan if scan is None else scan
    head, per_eye, starts = preflight(scenario, scan)  # before the laws' build
    if laws is None:
        laws = scenario_laws(scenario, backend, cache, stream)
    plant = scenario.plant
    Ts = plant.camera.period_s
    scene = Scene(scenario.targets)
    chosen: dict[str, MeasurementSource] = dict(
        rendered_sources(scenario)
        if scenario.camera.kind is CameraKind.RENDERED
        else ideal_sources(scenario)
    )
    chosen.update(given)
    names = [e.name for e in scenario.eyes]
    # what a real camera does, over whichever source each eye has (oculomotor.sim.camera)
    chosen = with_effects(chosen, names, scenario.camera, scenario.seed, scene.at, Ts)
    slots = []
    for spec, head_eye in zip(scenario.eyes, head.eyes, strict=True):
        start = starts[spec.name]
        eye = _eye(scenario, spec, laws, per_eye.get(spec.name, scan), chart_engine, start)
        unit = (actuators or {}).get(spec.name) or simulated_unit(
            plant, scenario.actuator, Ts, start[0]
        )
        slots.append(EyeSlot(eye, head_eye.mount, chosen[spec.name], unit))
    coordinator = None
    if len(slots) >= 2:
        coordinator = HeadCoordinator(
            [s.eye for s in slots],
            [s.mount for s in slots],
            scenario.behavior.coordination or CoordinationTuning(),
            yoked=bool(getattr(policy, "yoked", False)),
            mirror_chart=chart_engine is ChartEngine.LIBRARY,
        )
    n = round(scenario.duration_s / Ts)
    return Rig(scenario, slots, scene, head, coordinator, Ts, n)


def result_of(
    rig: Rig, trace: TraceSink, log: TransitionLog, ranges: RangeSink, wall_time_s: float
) -> SimResult:
    """The result of a rig's run (complete or stopped early) from its recording sinks."""
    return SimResult(
        scenario=rig.scenario.name,
        period_s=rig.period_s,
        window_rad=rig.scenario.behavior.pursuit.window_rad,
        t=trace.t,
        eyes=trace.traces(),
        transitions=log.transitions,
        wall_time_s=wall_time_s,
        coordination=trace.coordination,
        frames_processed={s.name: dict(s.eye.frames_processed) for s in rig.slots},
        range_ticks=np.asarray(ranges.ticks, dtype=int),
        range_estimate_m=np.asarray(ranges.estimate_m, dtype=float),
        range_truth_m=np.asarray(ranges.truth_m, dtype=float),
    )


COMPLETED = "completed"  # how a run that reached its last frame ended (RigRun.ended)


@dataclass(frozen=True)
class RigRun:
    """What running a rig gave: the result (every tick that ran), how the run ended
    (:data:`COMPLETED`, ``"interrupted"``, or what ``stop`` said; an ending that starts with
    "completed" reached its end), and the longest tick's wall time (None when the ticks were
    not watched)."""

    result: SimResult
    ended: str = COMPLETED
    max_tick_s: float | None = None


def run_rig(
    rig: Rig,
    clock: Clock,
    sinks: Sequence[Sink] = (),
    *,
    stop: Callable[[], str | None] | None = None,
    interrupts: tuple[type[BaseException], ...] = (),
    wall0: float | None = None,
) -> RigRun:
    """Run a rig's loop over ``clock`` with the recording sinks the result is made of, then
    ``sinks``. Watched (``stop`` or ``interrupts`` given), each tick is timed, ``stop()`` after
    each tick may end the run (its text is the ending), and an exception of ``interrupts``
    ends it as "interrupted"; the sinks are told the run ended in either case. ``wall0``: the
    ``perf_counter`` the result's wall time counts from (default: now)."""
    wall0 = time.perf_counter() if wall0 is None else wall0
    trace, log, ranges = TraceSink(), TransitionLog(), RangeSink()
    loop = rig.loop((trace, log, ranges, *sinks))
    if stop is None and not interrupts:
        loop.run(clock, rig.scenario.name)
        return RigRun(result_of(rig, trace, log, ranges, time.perf_counter() - wall0))
    ended, longest = COMPLETED, 0.0
    loop.begin(clock, rig.scenario.name)
    try:
        for k, t in clock:
            start = time.monotonic()
            loop.step(k, t)
            longest = max(longest, time.monotonic() - start)
            why = None if stop is None else stop()
            if why is not None:
                ended = why
                break
    except interrupts:
        ended = "interrupted"
    loop.finish()
    return RigRun(result_of(rig, trace, log, ranges, time.perf_counter() - wall0), ended, longest)


def simulate(
    scenario: Scenario,
    laws: UnitLaws | Mapping[str, UnitLaws] | None = None,
    *,
    backend: Backend | str = Backend.EXPLICIT,
    cache: DiskCache | None = None,
    sources: Mapping[str, MeasurementSource] | None = None,
    sinks: Sequence[Sink] = (),
    scan: ScanPolicy | None = None,
    engine: ChartEngine | str = ChartEngine.TABLE,
    stream: Stream = STDERR,
) -> SimResult:
    """Run a scenario in simulated time and return its arrays and transitions.

    ``laws``: one :class:`UnitLaws` for every eye, or one per eye name; by default
    :func:`scenario_laws` with ``backend`` (explicit laws, compiled and cached on first use
    with progress on ``stream``, or ``"online"``). ``sources``: a measurement source per eye
    name (default: ideal). ``sinks`` see every tick and transition besides the trace.
    ``scan``: a scan policy for every eye (default: the behaviour's). ``engine``: how the
    eyes take their charts' transitions (:class:`~oculomotor.automaton.eye.ChartEngine`).
    """
    wall0 = time.perf_counter()
    sinks = _check_sinks(sinks)
    rig = build_rig(
        scenario,
        laws,
        backend=backend,
        cache=cache,
        sources=sources,
        scan=scan,
        engine=engine,
        stream=stream,
    )
    return run_rig(rig, SimClock(rig.period_s, rig.n_ticks), sinks, wall0=wall0).result


def realtime_factor(result: SimResult) -> float:
    """Simulated seconds per wall second of a result."""
    return result.sim_time_s / result.wall_time_s if result.wall_time_s > 0 else math.inf
