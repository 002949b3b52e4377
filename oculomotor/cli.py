"""The ``oculomotor`` command.

Exit codes, one meaning each: 0 passed; 1 an expectation failed (or, for ``compile``, a build
stopped incomplete); 2 bad input (a file, an argument, a cache folder, controllers that cannot
be built from the given tuning); 3 the simulation could not go on (e.g. a Zeno loop); 4 an
internal error (a bug: one line, the traceback with ``--debug``); 130 interrupted (Ctrl-C:
one line, nothing half-written is presented as complete).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import sys
import traceback
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from oculomotor.errors import ConfigError, ControllerBuildError, SimulationError

log = logging.getLogger("oculomotor")


def _table(summary: dict, checks: list) -> str:
    lines = [
        f"scenario {summary['scenario']}  ({summary['source']})",
        f"  simulated {summary['sim_time_s']:.2f} s in {summary['wall_time_s']:.2f} s wall",
    ]
    lines.append(f"  {'eye':<8}{'saccades':>9}{'in window':>11}{'lost':>6}  time in mode (s)")
    for name, e in summary["eyes"].items():
        modes = ", ".join(f"{k} {v:.2f}" for k, v in e["time_in_mode_s"].items())
        lines.append(
            f"  {name:<8}{e['saccades']:>9}{e['in_window_fraction']:>11.3f}"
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


def cmd_run(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.scenario import load_scenario
    from oculomotor.sim.metrics import check_expectations, summary
    from oculomotor.sim.run import scenario_laws, simulate
    from oculomotor.sim.sinks import ProgressSink

    scenario = load_scenario(args.scenario)
    quiet = args.json
    backend = "online" if args.online else "explicit"
    cache = DiskCache(args.cache)
    if not quiet:
        where = "solved online" if args.online else f"explicit, cache {cache.folder}"
        print(
            f"building laws for {scenario.plant.name} / {scenario.behavior.name} ({where}) ...",
            file=sys.stderr,
        )
    laws = scenario_laws(scenario, backend, cache)
    sinks: list = [] if quiet else [ProgressSink()]
    trace = None
    if args.trace is not None:
        from oculomotor.sim.sinks import ParquetTraceSink

        if not Path(args.trace).parent.is_dir():
            raise ConfigError(
                f"expected an existing folder for the trace, got {str(Path(args.trace).parent)!r}",
                key="--trace",
            )
        trace = ParquetTraceSink(args.trace)
        sinks.append(trace)
    with _recorder(args, scenario) as recorder:
        if recorder is not None:
            sinks.append(recorder)
        try:
            result = simulate(scenario, laws=laws, sinks=sinks)
        except BaseException:
            if trace is not None:
                trace.abort()
            raise
    if trace is not None and not quiet:
        print(f"trace written to {args.trace}", file=sys.stderr)
    if args.rrd is not None and not quiet:
        print(f"recording written to {args.rrd}", file=sys.stderr)
    checks = check_expectations(scenario, result)
    summ = summary(scenario, result, checks)
    if args.rrd is not None:
        summ["recording"] = str(args.rrd)
    if trace is not None:
        summ["trace"] = str(args.trace)
    if args.png is not None:
        from oculomotor.viz.figures import plot_run

        summ["figure"] = str(plot_run(result, args.png))
        if not quiet:
            print(f"figure written to {args.png}", file=sys.stderr)
    if args.json:
        print(json.dumps(summ, default=_json_default))
    else:
        print(_table(summ, checks))
    return 0 if summ["passed"] else 1


@contextlib.contextmanager
def _recorder(args: argparse.Namespace, scenario: Any) -> Iterator[Any]:
    """A rerun sink for ``--rrd FILE`` / ``--spawn`` (None without them). The recording is
    written to ``FILE.partial`` and renamed only when the run completes, so an interrupted or
    failed run never leaves a file that looks complete."""
    if args.rrd is None and not args.spawn:
        yield None
        return
    from oculomotor.viz.rerun_sink import RerunSink, recording

    final = Path(args.rrd) if args.rrd is not None else None
    partial = final.with_name(final.name + ".partial") if final is not None else None
    if final is not None and not final.parent.is_dir():
        raise ConfigError(
            f"expected an existing folder for the recording, got {str(final.parent)!r}",
            key="--rrd",
        )
    eyes = tuple(e.name for e in scenario.eyes)
    try:
        rec = recording(
            scenario.name, eyes, path=None if partial is None else str(partial), spawn=args.spawn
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
            else:
                with contextlib.suppress(OSError):
                    partial.unlink()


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


def cmd_check(args: argparse.Namespace) -> int:
    from oculomotor.scenario import check_file

    bad = 0
    for f in args.files:
        try:
            obj = check_file(f)
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            bad += 1
            continue
        print(f"ok: {f} ({type(obj).__name__.lower()})")
    return 2 if bad else 0


def cmd_compile(args: argparse.Namespace) -> int:
    from oculomotor.automaton.config import Behavior
    from oculomotor.control.cache import DiskCache
    from oculomotor.control.laws import EYE_KINDS, LawKind, compile_explicit, format_reports
    from oculomotor.scenario import check_file, load_plant, resolve_reference
    from oculomotor.scenario.model import Scenario

    obj = check_file(args.file)
    if isinstance(obj, Scenario):
        head, behavior = obj.plant, obj.behavior
    elif isinstance(obj, Behavior):
        plant = resolve_reference("plants", args.plant, args.file)
        head, behavior = load_plant(plant), obj
    else:
        raise ConfigError(
            f"expected a scenario or behavior file, got a {type(obj).__name__} file",
            file=args.file,
        )
    max_n = behavior.saccade.n_max if args.max_n is None else args.max_n
    if max_n < 0:
        raise ConfigError(f"expected --max-n >= 0, got {max_n}", key="--max-n")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"expected --workers >= 1, got {args.workers}", key="--workers")
    cache = DiskCache(args.cache)
    kinds = EYE_KINDS if args.laws == "all" else (LawKind(args.laws),)
    print(
        f"compiling the explicit laws of {head.name} / {behavior.name} into {cache.folder}",
        file=sys.stderr,
    )
    reports = compile_explicit(
        head,
        behavior.pursuit,
        behavior.saccade,
        cache=cache,
        max_n=None if args.max_n is None else max_n,
        kinds=kinds,
        max_regions=args.max_regions,
        workers=args.workers,
    )
    print(format_reports(reports))
    return 0 if all(r.complete for r in reports) else 1


def cmd_report(args: argparse.Namespace) -> int:
    from oculomotor.viz.report import run_report

    def progress(k: int, n: int, row: Any) -> None:
        print(
            f"  [{k}/{n}] {row.scenario}: {row.status} ({row.wall_time_s:.1f} s)", file=sys.stderr
        )

    rows, path = run_report(args.target, args.out, workers=args.workers, cache=args.cache,
                            progress=progress)  # fmt: skip
    print(f"report written to {path}")
    if any(r.status.startswith("error") for r in rows):
        return EXIT_BAD_INPUT
    return 0 if all(r.status == "passed" for r in rows) else 1


def cmd_bench(args: argparse.Namespace) -> int:
    from oculomotor.bench import default_scenario_path, format_bench, run_bench
    from oculomotor.scenario import load_scenario

    scenario = load_scenario(args.scenario or default_scenario_path())
    if not args.json:
        print(f"benchmarking on {scenario.name} (laws are built first) ...", file=sys.stderr)
    from oculomotor.control.cache import DiskCache

    res = run_bench(scenario, max_calls=args.calls, cache=DiskCache(args.cache))
    print(json.dumps(res) if args.json else format_bench(res))
    return 0


def cmd_detect(args: argparse.Namespace) -> int:
    """The target detector on a video file or a live device, one line (or JSON object) per
    frame, through the camera model of a plant file: check a camera sees the target before a
    hardware run."""
    from oculomotor.models.kinematics import Pinhole
    from oculomotor.scenario import load_plant, resolve_reference
    from oculomotor.vision import Detector, open_source

    if args.max_frames is not None and args.max_frames < 1:
        raise ConfigError(
            f"expected a positive number of frames, got {args.max_frames}", key="--max-frames"
        )
    plant = load_plant(resolve_reference("plants", args.camera, Path.cwd() / "detect"))
    cam = plant.camera
    detector = None
    n = 0
    with open_source(args.source) as source:
        while args.max_frames is None or n < args.max_frames:
            frame = source.read()
            if frame is None:
                break
            h, w = frame.shape[:2]
            if detector is None:
                if (w, h) != (cam.width_px, cam.height_px):
                    print(
                        f"note: frames are {w}x{h}, the plant's camera {cam.width_px}x"
                        f"{cam.height_px}: its {math.degrees(cam.fov_h_rad):.1f} deg field of "
                        "view is kept across the frame's width",
                        file=sys.stderr,
                    )
                detector = Detector(Pinhole(w, h, cam.fov_h_rad))
            det = detector.detect(frame)
            row: dict[str, Any] = {"frame": n, "found": det is not None}
            if det is not None:
                row |= {
                    "u_px": round(det.u_px, 3),
                    "v_px": round(det.v_px, 3),
                    "confidence": round(det.confidence, 3),
                    "d_psi_deg": round(math.degrees(det.d_psi_rad), 4),
                    "d_theta_deg": round(math.degrees(det.d_theta_rad), 4),
                }
            if args.json:
                print(json.dumps(row), flush=True)
            elif det is None:
                print(f"frame {n:6d}  not found", flush=True)
            else:
                print(
                    f"frame {n:6d}  u {row['u_px']:9.3f} px  v {row['v_px']:9.3f} px  "
                    f"confidence {row['confidence']:.3f}  d_psi {row['d_psi_deg']:+8.3f} deg  "
                    f"d_theta {row['d_theta_deg']:+8.3f} deg",
                    flush=True,
                )
            n += 1
    if n == 0:
        raise ConfigError(f"expected frames from {args.source!r}, got none", key="SOURCE")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from oculomotor.research.sweep import parse_param, plan_sweep, run_sweep

    params = [parse_param(text) for text in args.param]
    out = args.out
    if out is None:
        out = Path(f"{Path(args.scenario).stem}-sweep.parquet")
    plan = plan_sweep(
        args.scenario,
        params,
        args.repeat,
        backend=args.backend,
        cache=args.cache,
        unique_seeds=args.unique_seeds,
    )
    combos = len(plan.runs) // plan.repeat
    print(
        f"sweep of {Path(args.scenario).name}: {combos} combination(s) x {plan.repeat} "
        f"repeat(s) = {len(plan.runs)} runs, {len(plan.tunings)} distinct tuning(s) of the laws",
        file=sys.stderr,
    )
    report = run_sweep(
        plan, out, workers=args.workers, scheduler=args.scheduler, dask_local=args.dask_local
    )
    summary = {
        "out": str(report.out),
        "planned": report.planned,
        "skipped (already done)": report.skipped,
        "ran": report.ran,
        "failed [expect]": report.failed,
        "errors": report.errors,
        "wall time (s)": round(report.wall_time_s, 2),
        "runs/s": round(report.runs_per_s, 3) if report.ran else None,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k:<24}{v}")
    return 0 if report.errors == 0 else 1


def cmd_study(args: argparse.Namespace) -> int:
    from oculomotor.research import studies

    kw = {"workers": args.workers, "dask_local": args.dask_local, "scheduler": args.scheduler}
    if args.study == "search":
        res = studies.search_study(args.out, directions=args.directions, **kw)
    else:
        res = studies.acceleration_study(args.out, **kw)
    print(res.markdown)
    print(
        f"\nfigure {res.figure}, rows {res.parquet} ({res.report.ran} runs in "
        f"{res.report.wall_time_s:.1f} s, {res.report.skipped} already done)",
        file=sys.stderr,
    )
    return 0


def cmd_hw(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.hw.realtime import parse_assignments, run_hw
    from oculomotor.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    eyes = [e.name for e in scenario.eyes]
    ptus = parse_assignments(args.ptu, "--ptu", eyes)
    cameras = parse_assignments(args.camera, "--camera", eyes)
    with _recorder(args, scenario) as recorder:
        run = run_hw(
            scenario,
            ptus,
            cameras,
            baud=args.baud,
            cache=DiskCache(args.cache),
            duration_s=args.duration,
            sinks=[] if recorder is None else [recorder],
        )
    summ = run.summary
    if args.rrd is not None:
        summ["recording"] = str(args.rrd)
    if args.json:
        print(json.dumps(summ, default=_json_default))
    else:
        print(_table(summ, run.checks))
        hw = summ["hardware"]
        print(
            f"ended: {hw['ended']}; {hw['ticks']} frames, {hw['late_ticks']} late, "
            f"{hw['dropped_frames']} dropped, longest "
            f"tick {hw['max_tick_ms']} ms; halted: {hw['halted']}"
        )
        for name, st in hw["units"].items():
            print(
                f"  unit {name} ({st['url']}): link {st['link_mean_ms']} ms mean, "
                f"{st['link_max_ms']} ms max per frame; {st['commands_sent']} commands, "
                f"{st['timeouts']} timeouts, {st['faults']} faults"
            )
    return 0 if summ["passed"] else 1


def cmd_chart(args: argparse.Namespace) -> int:
    """The eye statechart, or with ``--head`` the head statechart (both eyes in parallel with
    the coordination region), drawn from the chart class itself (python-statemachine's
    diagram renderers): Mermaid text, Graphviz dot text, or SVG (which needs Graphviz's
    ``dot``)."""
    from oculomotor.automaton.chart import EyeChart, head_chart

    chart: type = head_chart(("left", "right")) if args.head else EyeChart
    text: str | bytes
    if args.format == "mermaid":
        from statemachine.contrib.diagram import MermaidGraphMachine

        text = MermaidGraphMachine(chart).get_mermaid()
    else:
        from statemachine.contrib.diagram import DotGraphMachine

        graph = DotGraphMachine(chart).get_graph()
        if args.format == "dot":
            text = graph.to_string()
        else:
            try:
                text = graph.create_svg()
            except (FileNotFoundError, OSError, AssertionError) as exc:
                raise ConfigError(
                    "--format svg needs Graphviz's dot program on PATH (e.g. apt install "
                    f"graphviz); --format dot or mermaid need nothing more ({exc})",
                    key="--format",
                ) from None
    data = text if isinstance(text, bytes) else text.encode()
    if args.out is None:
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
        return 0
    out = Path(args.out)
    if not out.parent.is_dir():
        raise ConfigError(f"expected an existing folder for {str(out)!r}", key="--out")
    partial = out.with_name(out.name + ".partial")
    partial.write_bytes(data)
    partial.replace(out)
    print(f"chart written to {out}", file=sys.stderr)
    return 0


def _executor_args(p: argparse.ArgumentParser) -> None:
    """Where the runs of a sweep go: a process pool, or Dask (one of the three)."""
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--scheduler", default=None, help="run on the Dask scheduler at ADDRESS")
    p.add_argument(
        "--dask-local", type=int, default=None, metavar="N", help="run on a Dask LocalCluster of N"
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="oculomotor", description=__doc__.splitlines()[0])
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    p.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario, check its [expect] table")
    r.add_argument("scenario", type=Path)
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--png", type=Path, default=None, help="write a paper-style figure (PNG)")
    r.add_argument(
        "--online",
        action="store_true",
        help="solve the LPs online (HiGHS) instead of the explicit laws (the default)",
    )
    r.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    r.add_argument(
        "--rrd", type=Path, default=None, help="write a rerun recording (.rrd) of the run"
    )
    r.add_argument(
        "--spawn", action="store_true", help="show the run in a rerun viewer (needs a display)"
    )
    r.add_argument(
        "--trace", type=Path, default=None, help="write a per-tick trace (Parquet), a row per eye"
    )
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("check", help="validate plant, behavior or scenario files")
    c.add_argument("files", nargs="+", type=Path)
    c.set_defaults(func=cmd_check)
    k = sub.add_parser("compile", help="build and cache explicit laws, with progress")
    k.add_argument("file", type=Path, help="a scenario, or a behavior (with --plant)")
    k.add_argument("--plant", default="ptu-d46-17.5-lab", help="plant for a behavior file")
    k.add_argument("--max-n", type=int, default=None, help="saccade horizons 1..N (default n_max)")
    k.add_argument("--cache", type=Path, default=None, help="cache folder")
    k.add_argument(
        "--laws",
        choices=("all", "pursuit", "saccade", "fallback"),
        default="all",
        help="which laws: all (what an eye uses: pursuit and saccade horizons), or one kind "
        "(fallback: the paper's fallback LP, which the eye no longer needs)",
    )
    k.add_argument(
        "--workers",
        type=int,
        default=None,
        help="processes building missing laws at once (default: one per core)",
    )
    k.add_argument(
        "--max-regions",
        type=int,
        default=None,
        help="stop a build at this many regions (it is then reported incomplete)",
    )
    k.set_defaults(func=cmd_compile)
    rp = sub.add_parser("report", help="run scenarios on all cores; figures, recordings, summary")
    rp.add_argument("target", type=Path, help="a scenario file or a folder of them")
    rp.add_argument("--out", type=Path, required=True, help="folder for the report")
    rp.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    rp.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    rp.set_defaults(func=cmd_report)
    dt = sub.add_parser("detect", help="run the target detector on a video file or a camera")
    dt.add_argument("source", help="a video file, a device index (0, 1, ...) or /dev/videoN")
    dt.add_argument("--camera", default="ptu-d46-17.5", help="plant file whose camera model to use")
    dt.add_argument("--json", action="store_true", help="one JSON object per frame")
    dt.add_argument("--max-frames", type=int, default=None, help="stop after N frames")
    dt.set_defaults(func=cmd_detect)
    ch = sub.add_parser("chart", help="draw the eye or head statechart (mermaid, dot or svg)")
    ch.add_argument("--format", choices=("mermaid", "dot", "svg"), default="mermaid")
    ch.add_argument(
        "--head", action="store_true", help="the head chart: two eyes and the coordination"
    )
    ch.add_argument("--out", type=Path, default=None, help="write to FILE (default: stdout)")
    ch.set_defaults(func=cmd_chart)
    sw = sub.add_parser(
        "sweep", help="run a scenario over the Cartesian product of parameter values (Parquet)"
    )
    sw.add_argument("scenario", type=Path)
    sw.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a dotted key of the scenario file (targets[0].azimuth.frequency_hz), or of its "
        "behavior./plant. file (behavior.pursuit.v_max_deg_s2), and its values; repeatable",
    )
    sw.add_argument("--repeat", type=int, default=1, help="runs per combination (seeds derived)")
    sw.add_argument(
        "--unique-seeds",
        action="store_true",
        help="a different seed for every run (default: the same seeds across combinations)",
    )
    sw.add_argument(
        "--out", type=Path, default=None, help="Parquet file (default: NAME-sweep.parquet)"
    )
    _executor_args(sw)
    sw.add_argument(
        "--backend",
        choices=("explicit", "online", "auto"),
        default="auto",
        help="laws: explicit (built once per tuning), online, or auto (online for a tuning "
        "with few ticks to run, where building would cost more than it saves)",
    )
    sw.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    sw.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    sw.set_defaults(func=cmd_sweep)
    st = sub.add_parser("study", help="a behaviour study: a sweep, a table and a PNG")
    st.add_argument(
        "study",
        choices=("search", "acceleration"),
        help="search: chameleon vs human vs owl scanning; acceleration: the largest "
        "acceleration tracked vs v_max and the unit's acceleration bound",
    )
    st.add_argument("--out", type=Path, required=True, help="folder for the table, PNG, rows")
    st.add_argument("--directions", type=int, default=12, help="search: random target directions")
    _executor_args(st)
    st.set_defaults(func=cmd_study)
    hw = sub.add_parser(
        "hw", help="run a scenario in real time on PTU-D46 units (or emulated ones)"
    )
    hw.add_argument("scenario", type=Path)
    hw.add_argument(
        "--ptu",
        required=True,
        metavar="EYE=PORT[,EYE=PORT]",
        help="each eye's unit: a serial device (/dev/ttyUSB0), any pyserial URL, or 'emulate' "
        "(an emulated unit on a pseudo-terminal)",
    )
    hw.add_argument(
        "--camera",
        default=None,
        metavar="EYE=SOURCE[,...]",
        help="an eye's camera: device index, /dev/videoN or a video file (default: the "
        "scenario's simulated target, measured ideally: hardware in the loop)",
    )
    hw.add_argument("--baud", type=int, default=9600, help="serial rate (default 9600)")
    hw.add_argument(
        "--duration", type=float, default=None, help="seconds (default: the scenario's)"
    )
    hw.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    hw.add_argument("--json", action="store_true", help="print one JSON object")
    hw.add_argument("--rrd", type=Path, default=None, help="write a rerun recording (.rrd)")
    hw.add_argument("--spawn", action="store_true", help="show the run in a rerun viewer")
    hw.set_defaults(func=cmd_hw)
    from oculomotor.hw.cli import add_emulate_parser

    add_emulate_parser(sub)
    b = sub.add_parser("bench", help="law latencies per backend, control tick, throughput")
    b.add_argument("scenario", type=Path, nargs="?", default=None)
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.add_argument("--calls", type=int, default=400, help="recorded law calls replayed")
    b.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad arguments, 0 on --help
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ControllerBuildError as exc:
        print(f"error: cannot build the controllers: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as exc:
        print(f"error: the simulation cannot go on: {exc}", file=sys.stderr)
        return EXIT_SIMULATION
    except KeyboardInterrupt:
        print("interrupted; nothing was written as complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # stdout closed early (e.g. piped into head): not an error of ours
        return 0
    except Exception as exc:
        if args.debug:
            traceback.print_exc()
        print(
            f"internal error: {type(exc).__name__}: {exc} (a bug; run with --debug for the "
            "traceback and report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


EXIT_BAD_INPUT = 2
EXIT_SIMULATION = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
