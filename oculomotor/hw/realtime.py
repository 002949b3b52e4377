"""``oculomotor hw``: a scenario's statecharts and laws in real time on PTU-D46 units.

The run is every command's (:class:`oculomotor.pipeline.RunPlan`: the simulator's rig, its
checks, summary and files): the same eyes, laws, coordinator and sinks, with three parts
swapped: a :class:`~oculomotor.hw.unit.PtuUnit` per
eye (a driver on a serial port, a pseudo-terminal or the in-process emulator) instead of the
simulated unit, a :class:`~oculomotor.sim.parts.WallClock` at the camera's frame rate instead
of simulated time, and, for an eye given a camera, a :class:`CameraSource` (frames from a
device or a video file, the project's detector) instead of the ideal measurement of the
simulated scene. An eye without a camera is hardware-in-the-loop: the target is simulated,
the unit is real, and the unit's state is the driver's prediction from its commands.

Safety: before the loop each unit slews to the eye's start pose; after it, whatever ended
it (the last frame, Ctrl-C, a unit that does not recover, an error in the loop), every unit
is halted and its port closed. A unit's fault halts that unit and its eye while its driver
recovers; the other eyes go on (:mod:`.watch` records each fault and recovery as a
transition, and ends the run when a unit does not come back), and one unit's worker thread
never stalls another unit's commands.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import signal
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from oculomotor.automaton.eye import Observation
from oculomotor.errors import ConfigError, HardwareError, PtuDisconnected, PtuError
from oculomotor.hw.d46 import Axis
from oculomotor.hw.driver import PtuDriver
from oculomotor.hw.emulated import EMULATE, emulator_args, is_emulated
from oculomotor.hw.priority import realtime_priority
from oculomotor.hw.trace import add_columns, frame_columns
from oculomotor.hw.unit import PtuUnit
from oculomotor.hw.watch import GIVE_UP_S, UnitWatch
from oculomotor.models import kinematics as kin
from oculomotor.pipeline import Outputs, RunPlan, RunReport
from oculomotor.progress import STDERR, Stream, resolve
from oculomotor.sim.parts import EyePose, SceneAt, Sink, WallClock

if TYPE_CHECKING:
    from oculomotor.sim.run import RigRun

logger = logging.getLogger(__name__)

__all__ = [
    "EMULATE",
    "CameraSource",
    "HardwareError",
    "HwRun",
    "parse_assignments",
    "run_hw",
]

SLEW_GAIN_PER_S = 4.0  # the start-pose slew: commanded rate = gain x remaining error
SLEW_TOLERANCE_STEPS = 2.0
RUN_UP_S = 1.0  # the run-up along the start line before t = 0
RUN_UP_GAIN_PER_S = 6.0  # its correction toward the line: a ramp's lag decays by exp(-6)
POLL_INTERVAL_S = 0.2  # the pose polled five times a second, between the frames' commands
OPEN_TIMEOUT_S = 30.0  # a unit's first init: three tries, each may wait out lost replies


def parse_assignments(text: str | None, option: str, eyes: list[str]) -> dict[str, str]:
    """``"left=/dev/ttyUSB0,right=/dev/ttyUSB1"`` -> ``{eye: value}``, checked against the
    scenario's eye names (error names ``option``)."""
    if text is None:
        return {}
    out: dict[str, str] = {}
    for part in text.split(","):
        name, eq, value = part.partition("=")
        name, value = name.strip(), value.strip()
        if not eq or not name or not value:
            raise ConfigError(f"expected EYE=VALUE[,EYE=VALUE], got {text!r}", key=option)
        if name not in eyes:
            raise ConfigError(f"expected an eye of the scenario {eyes}, got {name!r}", key=option)
        if name in out:
            raise ConfigError(f"expected each eye once, got {name!r} twice", key=option)
        out[name] = value
    return out


class CameraSource:
    """Observations from a real camera or a video file: each tick reads the newest frame and
    runs the detector (a camera keeps producing frames whether the eye looks or not, so the
    frame is read every tick, never queued)."""

    def __init__(self, frames: Any, pinhole: kin.Pinhole, min_confidence: float = 0.5):
        from oculomotor.vision.detect import Detector

        self.frames = frames
        self.detector = Detector(pinhole, min_confidence=min_confidence)
        self.read = 0
        self.found = 0
        self.ended = False

    def observe(self, scene: SceneAt, pose: EyePose) -> Observation | None:
        frame = None if self.ended else self.frames.read()
        if frame is None:
            self.ended = True
            return None
        self.read += 1
        det = self.detector.detect(frame)
        if det is None:
            return None
        self.found += 1
        return Observation(det.d_psi_rad, det.d_theta_rad)

    def close(self) -> None:
        self.frames.close()


class ModelFollowingUnit:
    """A unit that moves as the plant file says, from one frame to the next.

    The laws were built for the plant's axis model (for the PTU, a first-order lag from the
    commanded rate to the camera rate); the unit's own speed loop ramps to a commanded speed
    at its acceleration. Each frame this actuator turns the law's input ``u`` into the rate the
    plant model would reach at the end of the frame (:class:`~oculomotor.models.plant.AxisSim`,
    the simulator's own step, from the unit's predicted state) and commands that rate: the
    unit, ramping at the plant's acceleration bound (raised for the command's wire time, see
    :func:`unit_settings`), gets there within the frame, so at every frame the laws see the
    rate their model predicts, and an angle within a few tenths of a degree of it at the
    largest rate changes. ``apply`` returns the law's input as the model clipped it.
    """

    def __init__(self, unit: PtuUnit, plant: Any, period_s: float, clock: WallClock | None = None):
        from oculomotor.models.plant import AxisSim

        self.unit = unit
        self.clock = clock
        self._pan = AxisSim(plant.pan, period_s)
        self._tilt = AxisSim(plant.tilt, period_s)

    def state(self) -> Any:
        """The unit's pose at the frame's time (``clock.due``), however late the loop is to
        it: the target is where it is at the frame's time too."""
        return self.unit.state(None if self.clock is None else self.clock.due)

    def apply(self, command: Any) -> tuple[float, float]:
        if not self.unit.healthy:  # halted while it recovers: nothing is sent, nothing applied
            return 0.0, 0.0
        st = self.state()
        _, pan_rate, u_pan = self._pan.step(st.pan.angle_rad, st.pan.rate_rad_s, command.u_pan)
        _, tilt_rate, u_tilt = self._tilt.step(
            st.tilt.angle_rad, st.tilt.rate_rad_s, command.u_tilt
        )
        self.unit.apply(command._replace(u_pan=pan_rate, u_tilt=tilt_rate))
        return u_pan, u_tilt

    @property
    def healthy(self) -> bool:
        return self.unit.healthy

    @property
    def fault(self) -> Any:
        return self.unit.fault


@dataclass
class HwRun:
    """What a real-time run did: its report (result, checks and summary as ``oculomotor run``
    prints them, the summary's ``hardware`` entry: how it ended, frames, halts), each unit's
    link figures, and the frame timing."""

    report: RunReport
    units: dict[str, dict[str, Any]] = field(default_factory=dict)
    late_ticks: int = 0
    max_tick_s: float = 0.0

    @property
    def result(self) -> Any:
        return self.report.result

    @property
    def checks(self) -> list[Any]:
        return self.report.checks

    @property
    def summary(self) -> dict[str, Any]:
        return self.report.summary

    @property
    def ended(self) -> str:
        """``"completed"``, ``"interrupted"`` or ``"fault: ..."``."""
        return self.report.ended

    def table(self) -> str:
        """The run's table, then the frames' and each unit's link figures."""
        hw = self.summary["hardware"]
        lines = [
            self.report.table(),
            f"ended: {hw['ended']}; {hw['ticks']} frames, {hw['late_ticks']} late, "
            f"{hw['dropped_frames']} dropped, longest "
            f"tick {hw['max_tick_ms']} ms ({hw['scheduling']}); "
            f"halted: {hw['halted']}",
        ]
        for name, st in hw["units"].items():
            err = st["prediction_error_deg"]
            budget = st["line_budget_used"]
            lines.append(
                f"  unit {name} ({st['url']}): link {st['link_mean_ms']} ms mean, "
                f"{st['link_max_ms']} ms max per frame; {st['commands_sent']} commands, "
                f"{st['timeouts']} timeouts, {st['faults']} faults, {st['recoveries']} "
                f"recoveries, {st['fault_s']} s in fault; {st['late_replies']} late and "
                f"{st['lost_replies']} lost replies"
            )
            lines.append(
                f"    pose: {st['polls']} polls ({st['polls_untimed']} answered too late to "
                f"use), prediction error p50/p99/max pan "
                f"{err['pan']['p50']}/{err['pan']['p99']}/{err['pan']['max']} deg, tilt "
                f"{err['tilt']['p50']}/{err['tilt']['p99']}/{err['tilt']['max']} deg; line "
                f"budget per frame out {budget['out']['p50']}/{budget['out']['max']}, in "
                f"{budget['in']['p50']}/{budget['in']['max']} (p50/max)"
            )
        return "\n".join(lines)


def _slew(
    units: Mapping[str, PtuUnit],
    poses: Mapping[str, tuple[float, float]],
    period_s: float,
    timeout_s: float,
) -> None:
    """Bring every unit to its start pose (velocity commands, a proportional law on the
    predicted position), then stop them there. A unit is there when a position read at rest
    says so, not the prediction: until a poll has told the model how the unit changes
    speed, a unit that does so at once (no ramp) ends a 40 deg slew up to 13 deg past the
    predicted pose (2902 steps/s from rest: the ramped hypothesis lags it by v^2 / 2a, 361
    steps), and no periodic poll fits between the slew's commands; on a line with late
    replies the run's own polls wait out each late value (1.5 s), and the run started, and
    pursued, on a pose off by 12.5 deg."""
    from oculomotor.automaton.chart import Mode
    from oculomotor.automaton.eye import Command

    deadline = time.monotonic() + timeout_s
    step, tol = _slew_bands(units)
    faulted: dict[str, float] = {}
    measured: set[str] = set()  # read at rest, at its start pose, since it last moved
    reads: dict[str, Any] = {}  # the reads asked for and not yet looked at
    while True:
        done = True
        for name, unit in units.items():
            if not unit.healthy:  # halted: wait for its recovery, as the run does
                since = faulted.setdefault(name, time.monotonic())
                if time.monotonic() - since > GIVE_UP_S:
                    raise HardwareError(f"unit '{name}' failed while slewing: {unit.fault}")
                done = False
                continue
            faulted.pop(name, None)
            st = unit.state()
            ep = poses[name][0] - st.pan.angle_rad
            et = poses[name][1] - st.tilt.angle_rad
            near = max(abs(ep), abs(et)) <= tol[name] * step[name]
            slow = max(abs(st.pan.rate_rad_s), abs(st.tilt.rate_rad_s)) < 5 * step[name]
            if near and slow:
                unit.apply(Command(Mode.SCAN, 0.0, 0.0, -1, -1))
                if name not in measured:  # the read corrects the prediction: looked at again
                    done = False
                    if _measured_at_rest(unit, reads, name):
                        measured.add(name)
                continue
            measured.discard(name)
            reads.pop(name, None)  # a read asked for before it moved again says nothing
            done = False
            unit.apply(Command(Mode.SCAN, SLEW_GAIN_PER_S * ep, SLEW_GAIN_PER_S * et, -1, -1))
        if done:
            return
        if time.monotonic() > deadline:
            raise HardwareError(f"the units did not reach their start poses within {timeout_s:g} s")
        time.sleep(period_s)


def _slew_bands(units: Mapping[str, PtuUnit]) -> tuple[dict[str, float], dict[str, float]]:
    """Each unit's step (rad) and how many steps from its start pose a slew may stop: a
    unit that cannot go slower than its lower speed bound stops in the bound's dead band (the
    proportional law's rate is under half the bound within lower / (2 gain) steps)."""
    step = {
        n: max(u.driver.resolution(a).to_rad(1) for a in u.driver.info) for n, u in units.items()
    }
    tol = {
        n: max(
            SLEW_TOLERANCE_STEPS,
            max(i.lower_speed for i in u.driver.info.values()) / (2 * SLEW_GAIN_PER_S) + 1,
        )
        for n, u in units.items()
    }
    return step, tol


def _measured_at_rest(unit: PtuUnit, reads: dict[str, Any], name: str) -> bool:
    """Whether ``unit``'s position has been read (the prediction corrected by it) since its
    last commands stopped it: the read is asked for once the unit is still and looked at on
    the slew's later passes, so the other units' slews go on meanwhile; a reply that did not
    come clean is asked for again (a fault is the unit's health, which the slew watches)."""
    fut = reads.get(name)
    if fut is None:
        time.sleep(2 * command_latency_s(unit.driver.baudrate))  # the stop reaches the unit
        reads[name] = unit.driver.request_position()
        return False
    if not fut.done():
        return False
    del reads[name]
    try:
        return fut.result() is not None
    except PtuError:
        return False


@dataclass(frozen=True)
class _RunUp:
    """Where a unit waits before the run, and the rates it runs up to so that it passes the
    start pose at the start rates at t = 0 (an eye that starts on a moving target)."""

    pre_pose: tuple[float, float]
    rates: tuple[float, float]
    ramp_s: float


def _flying_starts(units: Mapping[str, PtuUnit], starts: Mapping[str, Any]) -> dict[str, _RunUp]:
    """Each moving unit's run-up: ``RUN_UP_S`` along the start pose's line at the start
    rates, from where that line was ``RUN_UP_S`` before t = 0."""
    out = {}
    for name, (state, rates) in starts.items():
        pose = (state.pan.angle_rad, state.tilt.angle_rad)
        if rates is None or not any(rates):
            out[name] = _RunUp(pose, (0.0, 0.0), 0.0)
            continue
        pre = (pose[0] - rates[0] * RUN_UP_S, pose[1] - rates[1] * RUN_UP_S)
        out[name] = _RunUp(pre, (rates[0], rates[1]), RUN_UP_S)
    return out


def _run_up(units: Mapping[str, PtuUnit], ramps: Mapping[str, _RunUp], period_s: float) -> float:
    """Run each moving unit up along its start line: the line's rate plus a proportional
    correction toward it (on the pose the observer sees), so that at t = 0, the monotonic
    time this returns, every unit is on its start pose at its start rates whether its speed
    changes ramp or are instant (the lag of a ramp decays by ``exp(-gain x RUN_UP_S)``). The
    units go on along the line at those rates until the run's first command. It is the
    clock's lead-in (:class:`~oculomotor.sim.parts.WallClock`): run after the loop and its
    sinks have started (a trace file's first import of pyarrow took 70 ms, the units 2.6 deg
    past their start poses by the first frame, and the eye lost its target), it ends right
    before the first frame. The run's prediction errors start at its end (not the slew's
    nor the run-up's)."""
    from oculomotor.automaton.chart import Mode
    from oculomotor.automaton.eye import Command

    moving = {n: r for n, r in ramps.items() if r.ramp_s > 0}
    t0 = time.monotonic()
    end = t0 + (RUN_UP_S if moving else 0.0)
    while (now := time.monotonic()) < end:
        for name, r in moving.items():
            unit = units[name]
            if not unit.healthy:
                continue
            st = unit.state()
            k = now - t0
            ep = r.pre_pose[0] + r.rates[0] * k - st.pan.angle_rad
            et = r.pre_pose[1] + r.rates[1] * k - st.tilt.angle_rad
            g = RUN_UP_GAIN_PER_S
            unit.apply(
                Command(Mode.SMOOTH_PURSUIT, r.rates[0] + g * ep, r.rates[1] + g * et, -1, -1)
            )
        time.sleep(max(0.0, min(period_s, end - time.monotonic())))
    for unit in units.values():
        unit.driver.clear_prediction_errors()
    return end


@dataclass
class EmulatorProcess:
    """An emulated unit served by its own ``oculomotor emulate-ptu`` process (its own
    interpreter: the emulator's timing does not share a GIL with the loop it emulates for)."""

    process: Any
    device_path: str
    final: dict[str, Any] | None = None

    @classmethod
    def start(
        cls,
        baud: int,
        profile: str = "manual",
        timeout_s: float = 30.0,
        extra: Sequence[str] = (),
    ) -> EmulatorProcess:
        import subprocess
        import sys

        code = "import sys; from oculomotor.cli import main; sys.exit(main(sys.argv[1:]))"
        args = ["emulate-ptu", "--baud", str(baud), "--profile", profile, *extra]
        proc = subprocess.Popen(
            [sys.executable, "-c", code, *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        import selectors

        sel = selectors.DefaultSelector()
        assert proc.stdout is not None
        sel.register(proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout_s):
            proc.kill()
            raise HardwareError(f"the emulator did not start within {timeout_s:g} s")
        line = proc.stdout.readline().strip()
        if not line.startswith("/dev/"):
            proc.kill()
            err = proc.stderr.read() if proc.stderr else ""
            raise HardwareError(f"the emulator did not print its device path: {line!r} {err}")
        return cls(proc, line)

    def stop(self, timeout_s: float = 10.0) -> dict[str, Any] | None:
        """Stop the emulator; its last line is the unit's final state (JSON)."""
        import json
        import subprocess

        self.process.terminate()
        try:
            out, _ = self.process.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            out, _ = self.process.communicate()
        lines = [ln for ln in (out or "").splitlines() if ln.startswith("{")]
        self.final = json.loads(lines[-1]) if lines else None
        return self.final


@contextlib.contextmanager
def _emulators(
    ptus: Mapping[str, str], baud: int, finals: dict[str, Any]
) -> Iterator[dict[str, str]]:
    """An emulator process for every eye given ``emulate``; their final states go to
    ``finals`` when they stop."""
    procs: dict[str, EmulatorProcess] = {}
    urls = dict(ptus)
    try:
        for name, url in ptus.items():
            if is_emulated(url):
                profile, extra = emulator_args(url, name)
                procs[name] = EmulatorProcess.start(baud, profile, extra=extra)
                urls[name] = procs[name].device_path
        yield urls
    finally:
        for name, proc in procs.items():
            with contextlib.suppress(Exception):
                finals[name] = proc.stop()


def command_latency_s(baud: float, chars: int = 16) -> float:
    """When a frame's velocity command takes effect on the unit, after the frame: the wire
    time of ``chars`` characters of 10 bits (``PS-2902 `` is 8; a full pair
    ``PS-2902 TS-2902 `` 16, and the tilt speed is the later of the two)."""
    return chars * 10.0 / baud


def unit_settings(plant: Any, period_s: float | None = None, baud: float = 9600) -> dict:
    """The speed and acceleration a unit is set to before a run (in its steps), so that it
    moves as the plant file the laws were built for says: ``{"accel_steps_s2": {...},
    "upper_speed_steps_s": {...}}``. A continuous axis (no resolution) sets nothing.

    With ``period_s``, the acceleration is raised by ``Ts / (Ts - latency)``
    (:func:`command_latency_s`): a frame's command reaches the unit that late, and the
    rate change the plant model makes in a whole frame must then be made in what is left of
    it (the speed bound stays the plant's)."""
    accel: dict[Axis, int] = {}
    speed: dict[Axis, int] = {}
    factor = 1.0
    if period_s is not None:
        latency = command_latency_s(baud)
        if latency >= 0.75 * period_s:
            raise ConfigError(
                f"expected a serial line fast enough for {1 / period_s:g} Hz frames: a velocity "
                f"command takes {latency * 1e3:.1f} ms at {baud:g} baud",
                key="--baud",
            )
        factor = period_s / (period_s - latency)
    for axis, ax in ((Axis.PAN, plant.pan), (Axis.TILT, plant.tilt)):
        if ax.resolution_rad > 0:
            accel[axis] = max(1, round(factor * ax.max_accel_rad_s2 / ax.resolution_rad))
            speed[axis] = max(1, round(ax.max_rate_rad_s / ax.resolution_rad))
    return {"accel_steps_s2": accel, "upper_speed_steps_s": speed}


def _open_units(urls: Mapping[str, str], baud: int, plant: Any) -> dict[str, PtuUnit]:
    units: dict[str, PtuUnit] = {}
    settings = unit_settings(plant, plant.camera.period_s, baud)
    try:
        for name, url in urls.items():
            try:
                driver = PtuDriver(
                    url,
                    baudrate=baud,
                    mode="velocity",
                    name=name,
                    accel_steps_s2=settings["accel_steps_s2"],
                    upper_speed_steps_s=settings["upper_speed_steps_s"],
                    open_timeout_s=OPEN_TIMEOUT_S,
                    poll_interval_s=POLL_INTERVAL_S,
                )
            except PtuError as exc:
                if not isinstance(exc, PtuDisconnected):  # it opened: the unit is at fault
                    raise HardwareError(f"the unit of eye '{name}' at {url!r}: {exc}") from exc
                raise ConfigError(
                    f"cannot open the unit of eye '{name}' at {url!r}: {exc}", key="--ptu"
                ) from exc
            except (OSError, ValueError) as exc:
                raise ConfigError(
                    f"cannot open the unit of eye '{name}' at {url!r}: {exc}", key="--ptu"
                ) from exc
            units[name] = PtuUnit(driver)
    except BaseException:
        for unit in units.values():
            with contextlib.suppress(Exception):
                unit.close()
        raise
    return units


class _TerminatedError(Exception):
    pass


_NO_OUTPUTS = Outputs()
_INTERRUPTS = (KeyboardInterrupt, _TerminatedError)  # they end the run as "interrupted"


class _LeadInInterruptedError(Exception):
    """Ctrl-C or SIGTERM during the run-up, carried past the loop (which would take it for
    the run's end, with no frame run) as its cause: it leaves ``run_hw`` as it came."""


def _lead_in(units: Mapping[str, PtuUnit], ramps: Mapping[str, _RunUp], period_s: float) -> float:
    """The clock's lead-in: the run-up (:func:`_run_up`), its t = 0."""
    try:
        return _run_up(units, ramps, period_s)
    except _INTERRUPTS as exc:
        raise _LeadInInterruptedError() from exc


def _check_units(scenario: Any, ptus: Mapping[str, str], duration_s: float | None) -> None:
    names = [e.name for e in scenario.eyes]
    missing = [n for n in names if n not in ptus]
    if missing:
        raise ConfigError(
            f"expected a unit for every eye {names}, got none for {missing}", key="--ptu"
        )
    for name, url in ptus.items():
        if is_emulated(url):
            emulator_args(url, name)  # refused here, before any port is opened
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError(f"expected a duration > 0 s, got {duration_s!r}", key="--duration")


def _open_cameras(
    stack: contextlib.ExitStack, cameras: Mapping[str, str], scenario: Any
) -> dict[str, CameraSource]:
    """A :class:`CameraSource` per eye given a camera, closed when ``stack`` closes."""
    from oculomotor.vision.sources import open_source

    cam = scenario.plant.camera
    pinhole = kin.Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
    sources = {}
    for name, spec in cameras.items():
        try:
            src = CameraSource(open_source(spec), pinhole)
        except ConfigError as exc:
            raise ConfigError(f"eye '{name}', {spec!r}: {exc.detail}", key="--camera") from exc
        stack.callback(src.close)
        sources[name] = src
    return sources


def _shutdown(units: Mapping[str, PtuUnit], halted: dict[str, bool]) -> None:
    """Halt every unit first (each has its own worker: none waits for another), then confirm
    each halt (into ``halted``), wait for the units to be at rest and close the ports."""
    for unit in units.values():
        with contextlib.suppress(Exception):
            unit.halt()
    for name, unit in units.items():
        try:
            unit.driver.halt(wait=True, timeout_s=1.0)
            halted[name] = True
        except Exception as exc:
            halted[name] = False
            logger.warning("unit '%s' did not confirm its halt: %s", name, exc)
    # a halted unit decelerates at its acceleration: close once it is at rest
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        moving = False
        for unit in units.values():
            with contextlib.suppress(Exception):
                moving |= any(abs(v) > 0 for _, v in unit.driver.predicted().values())
        if not moving:
            break
        time.sleep(0.01)
    for unit in units.values():
        with contextlib.suppress(Exception):
            unit.close()


def _trap_sigterm(stack: contextlib.ExitStack) -> None:
    """SIGTERM stops the run as Ctrl-C does (until ``stack`` closes)."""

    def _on_term(signum: int, frame: Any) -> None:
        raise _TerminatedError()

    previous = signal.getsignal(signal.SIGTERM)
    with contextlib.suppress(ValueError):  # not the main thread: Ctrl-C only
        signal.signal(signal.SIGTERM, _on_term)
    stack.callback(lambda: _restore(previous))


def _to_start(
    units: Mapping[str, PtuUnit], scenario: Any, timeout_s: float, out: Any
) -> dict[str, _RunUp]:
    """Slew every unit to where its run-up starts (the run-up itself is the clock's lead-in,
    :func:`_run_up`)."""
    from oculomotor.sim.run import start_states

    if out is not None:
        print("slewing the units to their start poses ...", file=out, flush=True)
    ramps = _flying_starts(units, start_states(scenario))
    period = scenario.plant.camera.period_s
    _slew(units, {n: r.pre_pose for n, r in ramps.items()}, period, timeout_s)
    return ramps


def _stopped(watch: UnitWatch, sources: Mapping[str, CameraSource]) -> str | None:
    """Why the run stops after this frame: a unit's fault it did not recover from in time
    (the watch records each fault and recovery), or a camera's video ended."""
    why = watch.check()
    if why is not None:
        return why
    if any(s.ended for s in sources.values()):
        return "completed (a camera's video ended)"
    return None


def _percentiles(values: Sequence[float], scale: float = 1.0) -> dict[str, Any]:
    """p50 / p99 / max of ``|values|`` times ``scale`` (4 decimals) and their count."""
    import numpy as np

    if not values:
        return {"n": 0, "p50": None, "p99": None, "max": None}
    a = np.abs(np.asarray(values, dtype=float)) * scale
    p50, p99 = np.percentile(a, [50, 99])
    return {
        "n": len(values),
        "p50": round(float(p50), 4),
        "p99": round(float(p99), 4),
        "max": round(float(a.max()), 4),
    }


def _pose_figures(unit: PtuUnit, frame_bytes: Sequence[tuple[int, int]], baud: int, period: float
) -> dict[str, Any]:  # fmt: skip
    """A unit's closed-loop pose figures: the prediction error at each poll of the run
    (measured less predicted, deg, per axis), the hypothesis the pose followed, and the line
    budget each frame used (its bytes' wire time over the frame, out and in)."""
    d = unit.driver
    errors = d.prediction_errors()
    capacity = period * baud / 10.0  # characters a frame's time holds, each way
    return {
        "prediction_error_deg": {
            a.label.lower(): _percentiles(errors[a], d.resolution(a).to_rad(1) * 180 / math.pi)
            for a in errors
        },
        "instant_speed_changes": {a.label.lower(): v for a, v in d.instant_seen.items()},
        "line_budget_used": {
            "out": _percentiles([o / capacity for o, _ in frame_bytes]),
            "in": _percentiles([i / capacity for _, i in frame_bytes]),
        },
    }


def _unit_stats(
    units: Mapping[str, PtuUnit], watch: UnitWatch, baud: int, period: float
) -> dict[str, dict[str, Any]]:
    stats = {}
    for name, unit in units.items():
        s = unit.driver.stats
        stats[name] = {
            **_pose_figures(unit, watch.frame_bytes[name], baud, period),
            "fault_s": round(watch.fault_s[name], 3),
            "recoveries": s.recoveries,
            "reconnects": s.reconnects,
            "late_replies": s.late_replies,
            "lost_replies": s.lost_replies,
            "stale_lines": s.stale_lines,
            "polls": s.polls,
            "polls_missed": s.polls_missed,
            "polls_untimed": s.polls_untimed,
            "url": unit.driver.url,
            "link_mean_ms": round(s.mean_link_s * 1e3, 2),
            "link_max_ms": round(s.max_link_s * 1e3, 2),
            "commands_sent": s.commands_sent,
            "timeouts": s.timeouts,
            "retries": s.retries,
            "faults": s.faults,
            "superseded": s.superseded,
            "clamps": s.clamps,
        }
    return stats


def run_hw(
    scenario: Any,
    ptus: Mapping[str, str],
    cameras: Mapping[str, str] | None = None,
    *,
    baud: int = 9600,
    cache: Any = None,
    duration_s: float | None = None,
    slew_timeout_s: float = 15.0,
    sinks: Sequence[Sink] = (),
    outputs: Outputs = _NO_OUTPUTS,
    stream: Stream = STDERR,
) -> HwRun:
    """Run ``scenario`` in real time with a unit per eye (``ptus``: eye -> serial address, or
    :data:`EMULATE`) and optional cameras (eye -> device index, /dev/videoN or video file).
    Every eye of the scenario needs a unit. Returns when the scenario's duration (or
    ``duration_s``) has passed, on Ctrl-C, or on a unit's fault; the units are halted and
    closed in every case. ``sinks`` see every tick and transition; ``outputs`` are written as
    ``oculomotor run`` writes them (a recording is kept whatever ended the run)."""
    _check_units(scenario, ptus, duration_s)
    plan = RunPlan(scenario, cache=cache, outputs=outputs, sinks=sinks, stream=stream)
    out = resolve(stream)
    period = scenario.plant.camera.period_s
    halted: dict[str, bool] = {}
    emulated: dict[str, Any] = {}
    with contextlib.ExitStack() as stack:
        files = stack.enter_context(plan.writing())
        laws = plan.laws()
        _warm_up(scenario, laws)  # at the caller's priority: no thread it starts keeps ours
        scheduling = _prioritised(stack, out)
        wall0 = time.perf_counter()
        sources = _open_cameras(stack, cameras or {}, scenario)
        urls = stack.enter_context(_emulators(ptus, baud, emulated))
        units = _open_units({e.name: urls[e.name] for e in scenario.eyes}, baud, scenario.plant)
        stack.callback(_shutdown, units, halted)
        _trap_sigterm(stack)
        ramps = _to_start(units, scenario, slew_timeout_s, out)
        rig, clock = _rig_and_clock(plan, units, ramps, sources, duration_s)
        if out is not None:
            print(_running(scenario, clock), file=out, flush=True)
        watch = UnitWatch(units, [*files, *plan.sinks])
        stop = functools.partial(_stopped, watch, sources)
        # the loop's start drops the warm-up's saccade plans
        try:
            ran = plan.drive(rig, clock, [*files, watch], stop=stop, interrupts=_INTERRUPTS)
        except _LeadInInterruptedError as exc:
            assert exc.__cause__ is not None
            raise exc.__cause__ from None
        watch.finish(ran.result)
        stats = _unit_stats(units, watch, baud, period)
        rows = frame_columns(units, watch.frame_ticks, watch.frame_bytes, clock.t0, baud, period)
    # the ExitStack has halted and closed every unit here, whatever happened above; the
    # run's wall time counts the halts too
    if outputs.trace is not None:  # written: the hardware's columns joined to it
        add_columns(outputs.trace, rows)
    ran.result.wall_time_s = time.perf_counter() - wall0
    hardware = _hardware(ran, clock, stats, halted, emulated, scheduling)
    return HwRun(plan.report(ran, {"hardware": hardware}), stats, clock.late, ran.max_tick_s or 0.0)


def _prioritised(stack: contextlib.ExitStack, out: Any) -> str:
    """Real-time priority until ``stack`` closes, what was granted (a note when nothing
    was). Asked after the laws' build (its worker processes would inherit it), before the
    emulators and the units' worker threads, which do."""
    scheduling = stack.enter_context(realtime_priority())
    if out is not None and scheduling.startswith("normal"):
        print(
            "note: the run's frames share the cores with other work (ask for real-time "
            "priority as root, with CAP_SYS_NICE or an rtprio limit: oculomotor.hw.priority): "
            + scheduling,
            file=out,
            flush=True,
        )
    return scheduling


def _running(scenario: Any, clock: WallClock) -> str:
    return (
        f"running {scenario.name} in real time: {clock.n_ticks} frames at "
        f"{1 / clock.period_s:g} Hz (Ctrl-C stops and halts the units)"
    )


def _rig_and_clock(
    plan: RunPlan,
    units: Mapping[str, PtuUnit],
    ramps: Mapping[str, _RunUp],
    sources: Mapping[str, CameraSource],
    duration_s: float | None,
) -> tuple[Any, WallClock]:
    """The loop's parts on the units, and its clock: t = 0 is the run-up's end, run by the
    clock once the loop has started (its lead-in); each unit's pose is taken at its frame's
    time."""
    scenario = plan.scenario
    period = scenario.plant.camera.period_s
    clock = WallClock(period, lead_in=functools.partial(_lead_in, units, ramps, period))
    following = {n: ModelFollowingUnit(u, scenario.plant, period, clock) for n, u in units.items()}
    rig = plan.rig(sources=sources or None, actuators=following)
    clock.n_ticks = rig.n_ticks if duration_s is None else round(duration_s / period)
    return rig, clock


def _hardware(
    ran: RigRun,
    clock: WallClock,
    stats: dict[str, dict[str, Any]],
    halted: dict[str, bool],
    emulated: dict[str, Any],
    scheduling: str,
) -> dict[str, Any]:
    """The summary's ``hardware`` entry: how the run ended, its frames, each unit's link
    figures and halt, the emulators' final states, the scheduling the run was granted."""
    return {
        "ended": ran.ended,
        "ticks": len(ran.result.t),
        "late_ticks": clock.late,
        "dropped_frames": clock.dropped,
        "max_tick_ms": round((ran.max_tick_s or 0.0) * 1e3, 2),
        "units": stats,
        "halted": halted,
        "emulated_units_final": emulated or None,
        "scheduling": scheduling,
    }


def _warm_up(scenario: Any, laws: Any) -> None:
    """A few simulated frames with the same laws and charts, so the first real frame does not
    pay for first calls (lazy loads, compiled kernels), then every law warmed (each saccade
    length's solvers and the planner's kernels, which those frames need not reach: the
    first saccade of a run paid 30 ms for them, a frame's whole time)."""
    import dataclasses

    from oculomotor.control.law import warm_laws
    from oculomotor.sim.run import simulate

    period = scenario.plant.camera.period_s
    short = dataclasses.replace(scenario, duration_s=10 * period, expectations=())
    simulate(short, laws=laws, stream=None)
    warm_laws(laws.values() if isinstance(laws, Mapping) else (laws,))


def _restore(previous: Any) -> None:
    with contextlib.suppress(ValueError, TypeError):
        signal.signal(signal.SIGTERM, previous)
