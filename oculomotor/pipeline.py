"""One run of a scenario, from its parts to its summary: what ``run``, ``hw``, ``sweep``,
``study`` and ``report`` share.

A :class:`RunPlan` holds a scenario, its laws (built once, on first use), the extra sinks and
the files to write (:class:`Outputs`). It builds the rig (:func:`oculomotor.sim.run.build_rig`),
runs it on a clock (simulated time by default; a real-time runner builds the rig with its own
units and passes a :class:`~oculomotor.sim.parts.WallClock`), and turns what ran into a
:class:`RunReport`: the result, the ``[expect]`` checks, and the summary that ``oculomotor run
--json`` prints (its table is :meth:`RunReport.table`). Every front end keeps only what is its
own: the CLI its arguments, ``hw`` its ports and shutdown, the sweep its rows, the report its
folder's figures.

Files are written as the loop's sinks write them, to ``FILE.partial`` renamed when the run
completes: a run that fails or is interrupted leaves no file that looks complete.

This layer sits above ``sim/``, ``hw/`` and ``viz/`` and below the CLI and ``research/``; the
simulator and the figures are imported where they are used, so importing it costs nothing.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from oculomotor.errors import ConfigError
from oculomotor.outputs import completed as written_complete
from oculomotor.progress import STDERR, Stream, resolve

if TYPE_CHECKING:
    from oculomotor.control.cache import DiskCache
    from oculomotor.control.law import UnitLaws
    from oculomotor.scenario.model import Scenario
    from oculomotor.sim.metrics import CheckResult
    from oculomotor.sim.parts import Actuator, Clock, MeasurementSource, Sink
    from oculomotor.sim.result import SimResult
    from oculomotor.sim.run import Rig, RigRun

__all__ = ["Outputs", "RunPlan", "RunReport", "summary_table", "to_json"]


@dataclass(frozen=True)
class Outputs:
    """The files a run writes (None: not written): ``trace`` a per-tick Parquet table,
    ``recording`` a rerun recording (``spawn``: shown in a viewer, with or without a file),
    ``figure`` a paper-style figure (PNG, PDF or SVG by its suffix) at ``dpi``. The keys name
    the command-line options in errors."""

    trace: Path | None = None
    recording: Path | None = None
    spawn: bool = False
    figure: Path | None = None
    dpi: float = 150.0

    def check(self, scenario: Scenario | None = None) -> None:
        """The files checked by the one output rule (:mod:`oculomotor.outputs`), against
        each other and against ``scenario``'s own files, before any work."""
        from oculomotor.outputs import FIGURE_SUFFIXES, Output, check_outputs

        inputs: tuple[str, ...] = ()
        if scenario is not None:
            inputs = (scenario.source, scenario.plant.source, scenario.behavior.source)
        if self.spawn:
            check_display()
        check_outputs(
            (
                Output("--trace", self.trace, (".parquet",)),
                Output("--rrd", self.recording, (".rrd",)),
                Output("--figure/--png", self.figure, FIGURE_SUFFIXES, siblings=()),
            ),
            inputs,
        )


def check_display(environ: Mapping[str, str] | None = None, platform: str | None = None) -> None:
    """``--spawn`` needs a display to show its viewer: on Linux and the BSDs, ``$DISPLAY`` or
    ``$WAYLAND_DISPLAY``, with a server answering on it. Without one the viewer cannot start
    and the run used to end after its whole length in a gRPC timeout reported as a bug (exit
    4); a display set but dead (an X server gone, a stale ``$DISPLAY`` from another session)
    did the same. Both are refused before any work, as the environment they are (ConfigError,
    exit 2, one line)."""
    import sys

    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    if not plat.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return  # macOS and Windows always have their window server
    hint = "write the recording with --rrd FILE and open it with `rerun FILE` where there is one"
    if not (env.get("DISPLAY") or env.get("WAYLAND_DISPLAY")):
        raise ConfigError(
            f"expected a display to show the viewer in ($DISPLAY or $WAYLAND_DISPLAY), got "
            f"none; {hint}",
            key="--spawn",
        )
    dead = [why for why in (_x_display_dead(env), _wayland_display_dead(env)) if why]
    if len(dead) == bool(env.get("DISPLAY")) + bool(env.get("WAYLAND_DISPLAY")):
        raise ConfigError(
            f"expected a display server answering to show the viewer in, got {'; '.join(dead)}; "
            f"{hint}",
            key="--spawn",
        )


def _connects(family: int, address: Any) -> str | None:
    """None when a server accepts a connection at ``address``, else why not (at most 1 s)."""
    import socket

    try:
        with socket.socket(family, socket.SOCK_STREAM) as sock:
            sock.settimeout(1.0)
            sock.connect(address)
        return None
    except OSError as exc:
        return exc.strerror or type(exc).__name__


def _x_display_dead(env: Mapping[str, str]) -> str | None:
    """Why ``$DISPLAY`` has no X server answering (None: one answers, or it is not set).
    ``[host]:N[.screen]``: no host is the local socket ``/tmp/.X11-unix/XN`` (also in Linux's
    abstract namespace), a host its TCP port 6000 + N (an ssh-forwarded ``localhost:10``)."""
    import socket

    display = env.get("DISPLAY", "")
    if not display:
        return None
    host, sep, rest = display.rpartition(":")
    number = rest.split(".")[0]
    if not sep or not number.isdigit():
        return f"$DISPLAY={display!r}, which names no display (expected [host]:N[.screen])"
    if host.startswith("/"):  # a launchd-style socket path (XQuartz)
        why = _connects(socket.AF_UNIX, display.rsplit(":", 1)[0])
        return None if why is None else f"$DISPLAY={display!r} ({host}: {why})"
    if host in ("", "unix"):
        path = f"/tmp/.X11-unix/X{number}"
        if _connects(socket.AF_UNIX, "\0" + path) is None:
            return None
        why = _connects(socket.AF_UNIX, path)
        return None if why is None else f"$DISPLAY={display!r} ({path}: {why})"
    why = _connects(socket.AF_INET, (host, 6000 + int(number)))
    return None if why is None else f"$DISPLAY={display!r} ({host}:{6000 + int(number)}: {why})"


def _wayland_display_dead(env: Mapping[str, str]) -> str | None:
    """Why ``$WAYLAND_DISPLAY`` has no compositor answering (None: one answers, or it is not
    set): its socket, an absolute path or one in ``$XDG_RUNTIME_DIR``."""
    import socket

    name = env.get("WAYLAND_DISPLAY", "")
    if not name:
        return None
    if name.startswith("/"):
        path = name
    elif env.get("XDG_RUNTIME_DIR"):
        path = os.path.join(env["XDG_RUNTIME_DIR"], name)
    else:
        return f"$WAYLAND_DISPLAY={name!r} without $XDG_RUNTIME_DIR to find its socket in"
    why = _connects(socket.AF_UNIX, path)
    return None if why is None else f"$WAYLAND_DISPLAY={name!r} ({path}: {why})"


@dataclass(frozen=True)
class RunReport:
    """A run, checked and summarised: ``summary`` is the object ``oculomotor run --json``
    prints (``passed`` is False for a run that did not reach its end, whose ``[expect]`` is
    then not checked)."""

    result: SimResult
    checks: list[CheckResult]
    summary: dict[str, Any]
    ended: str

    @property
    def passed(self) -> bool:
        return bool(self.summary["passed"])

    @property
    def exit_code(self) -> int:
        """0 passed, 1 an expectation failed (or the run stopped before its end)."""
        return 0 if self.passed else 1

    def table(self) -> str:
        return summary_table(self.summary, self.checks)

    def json(self) -> str:
        return to_json(self.summary)


def summary_table(summary: dict[str, Any], checks: Sequence[CheckResult]) -> str:
    """The text summary of a run: per eye saccades (made, and refused at onset), time in
    window, lost, time in each mode; every ``[expect]`` check; PASSED or FAILED."""
    lines = [
        f"scenario {summary['scenario']}  ({summary['source']})",
        f"  simulated {summary['sim_time_s']:.2f} s in {summary['wall_time_s']:.2f} s wall",
    ]
    lines.append(
        f"  {'eye':<8}{'saccades':>9}{'refused':>8}{'in window':>11}{'lost':>6}  time in mode (s)"
    )
    for name, e in summary["eyes"].items():
        modes = ", ".join(f"{k} {v:.2f}" for k, v in e["time_in_mode_s"].items())
        lines.append(
            f"  {name:<8}{e['saccades']:>9}{e['saccades_refused']:>8}"
            f"{e['in_window_fraction']:>11.3f}"
            f"{'yes' if e['lost'] else 'no':>6}  {modes}"
        )
    if checks:
        lines.append(f"  {'expectation':<36}{'eye':<8}{'value':>15}{'limit':>15}  result")
        for c in checks:
            lines.append(
                f"  {c.check:<36}{c.eye:<8}{c.value!s:>15}{c.limit!s:>15}  "
                f"{'ok' if c.passed else 'FAILED'}"
            )
    lines.append("PASSED" if summary["passed"] else "FAILED")
    return "\n".join(lines)


def to_json(summary: dict[str, Any]) -> str:
    """One JSON line of a summary (infinities as ``"inf"``, numpy scalars as numbers)."""
    return json.dumps(summary, default=_json_default)


def _json_default(obj: object) -> object:
    if isinstance(obj, float) and math.isinf(obj):
        return "inf"
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
    except ImportError:  # pragma: no cover
        pass
    return str(obj)


class RunPlan:
    """One run of ``scenario``: its parts, how it runs, what it writes.

    ``laws``: one :class:`~oculomotor.control.law.UnitLaws` for every eye, or one per eye
    name; by default built on first use with ``backend`` (explicit laws from ``cache``, their
    build progress on ``stream``). ``sinks`` see every tick and transition, after the files'
    own. ``notes``: where the run says what it does (the laws it builds, a progress bar, the
    files it wrote); None for silence.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        laws: UnitLaws | Mapping[str, UnitLaws] | None = None,
        backend: str = "explicit",
        cache: DiskCache | None = None,
        outputs: Outputs = Outputs(),
        sinks: Sequence[Sink] = (),
        stream: Stream = STDERR,
        notes: Stream = None,
    ):
        self.scenario = scenario
        self.backend = backend
        self.cache = cache
        self.outputs = outputs
        self.sinks = tuple(sinks)
        self.stream = stream
        self.notes = notes
        self._laws = laws

    # ------------------------------------------------------------ the parts
    def laws(self) -> UnitLaws | Mapping[str, UnitLaws]:
        """The run's laws, built (or loaded from the cache) the first time they are asked for."""
        if self._laws is None:
            from oculomotor.sim.run import scenario_laws

            sc = self.scenario
            if self.backend == "online":
                where = "solved online"
            else:
                where = f"explicit, cache {getattr(self.cache, 'folder', None)}"
            self._note(f"building laws for {sc.plant.name} / {sc.behavior.name} ({where}) ...")
            self._laws = scenario_laws(sc, self.backend, self.cache, self.stream)
        return self._laws

    def rig(
        self,
        *,
        sources: Mapping[str, MeasurementSource] | None = None,
        actuators: Mapping[str, Actuator] | None = None,
    ) -> Rig:
        """The loop's parts with the run's laws; ``sources`` and ``actuators`` (per eye name)
        replace the simulated ones."""
        from oculomotor.sim.run import build_rig

        return build_rig(
            self.scenario, self.laws(), sources=sources, actuators=actuators, stream=None
        )

    # ------------------------------------------------------------ running
    def run(self) -> RunReport:
        """The run in simulated time, checked, summarised, its files written."""
        from oculomotor.sim.parts import SimClock
        from oculomotor.sim.run import preflight

        self.outputs.check(self.scenario)
        preflight(self.scenario)  # what check refuses, refused before the laws' build
        self.laws()
        with self.writing() as sinks:
            wall0 = time.perf_counter()
            rig = self.rig()
            ran = self.drive(rig, SimClock(rig.period_s, rig.n_ticks), sinks, wall0=wall0)
        return self.report(ran)

    def drive(
        self,
        rig: Rig,
        clock: Clock,
        sinks: Sequence[Sink] = (),
        *,
        stop: Callable[[], str | None] | None = None,
        interrupts: tuple[type[BaseException], ...] = (),
        wall0: float | None = None,
    ) -> RigRun:
        """Run ``rig`` on ``clock`` with ``sinks`` (from :meth:`writing`) and the plan's own
        (:func:`oculomotor.sim.run.run_rig` says what ``stop`` and ``interrupts`` do)."""
        from oculomotor.sim.run import run_rig

        return run_rig(
            rig, clock, (*sinks, *self.sinks), stop=stop, interrupts=interrupts, wall0=wall0
        )

    @contextlib.contextmanager
    def writing(self) -> Iterator[list[Sink]]:
        """The sinks that write the run's files (and its progress bar, with ``notes``): each
        file is renamed from its ``.partial`` when the block completes, removed when it
        raises."""
        self.outputs.check(self.scenario)
        sinks: list[Sink] = []
        notes = resolve(self.notes)
        if notes is not None:
            from oculomotor.sim.sinks import ProgressSink

            sinks.append(ProgressSink(notes))
        trace = None
        if self.outputs.trace is not None:
            from oculomotor.sim.frames import metadata_of
            from oculomotor.sim.sinks import ParquetTraceSink

            trace = ParquetTraceSink(self.outputs.trace, metadata=metadata_of(self.scenario))
            sinks.append(trace)
        with _recorder(self.outputs, self.scenario) as recorder:
            if recorder is not None:
                sinks.append(recorder)
            try:
                yield sinks
            except BaseException:
                if trace is not None:
                    trace.abort()
                raise
        if trace is not None:
            self._note(f"trace written to {self.outputs.trace}")
        if self.outputs.recording is not None:
            self._note(f"recording written to {self.outputs.recording}")

    # ------------------------------------------------------------ the report
    def report(self, ran: RigRun, extra: Mapping[str, Any] | None = None) -> RunReport:
        """What ran, checked (only a run that reached its end) and summarised; ``extra`` keys
        (a runner's own figures) follow the summary's, then the files written and the figure,
        drawn here."""
        from oculomotor.sim.metrics import check_expectations, summary

        completed = ran.ended.startswith("completed")
        checks = check_expectations(self.scenario, ran.result) if completed else []
        summ = summary(self.scenario, ran.result, checks)
        if not completed:
            summ["passed"] = False
        summ.update(extra or {})
        out = self.outputs
        if out.recording is not None:
            summ["recording"] = str(out.recording)
        if out.trace is not None:
            summ["trace"] = str(out.trace)
        if out.figure is not None:
            from oculomotor.viz.figures import plot_run

            summ["figure"] = str(
                plot_run(ran.result, out.figure, scenario=self.scenario, dpi=out.dpi)
            )
            written_complete(out.figure)
            self._note(f"figure written to {out.figure}")
        return RunReport(ran.result, checks, summ, ran.ended)

    def _note(self, text: str) -> None:
        notes = resolve(self.notes)
        if notes is not None:
            print(text, file=notes)


@contextlib.contextmanager
def _recorder(outputs: Outputs, scenario: Scenario) -> Iterator[Any]:
    """A rerun sink for ``recording`` / ``spawn`` (None without them). The recording is
    written to ``FILE.partial`` and renamed only when the run completes, so an interrupted or
    failed run never leaves a file that looks complete."""
    if outputs.recording is None and not outputs.spawn:
        yield None
        return
    from oculomotor.viz.rerun_sink import RerunSink, recording

    final = Path(outputs.recording) if outputs.recording is not None else None
    partial = final.with_name(final.name + ".partial") if final is not None else None
    eyes = tuple(e.name for e in scenario.eyes)
    try:
        rec = recording(
            scenario.name, eyes, path=None if partial is None else str(partial), spawn=outputs.spawn
        )
    except Exception as exc:  # the viewer binary, a display or the file: the user's setup
        raise ConfigError(f"cannot start the recording: {exc}", key="--spawn") from exc
    ok = False
    try:
        yield RerunSink(rec)
        ok = True
    finally:
        rec.flush()
        rec.disconnect()
        if partial is not None and final is not None:
            if ok:
                os.replace(partial, final)
                written_complete(final)
            else:
                with contextlib.suppress(OSError):
                    partial.unlink()
