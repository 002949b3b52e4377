"""``oculomotor report``: run scenarios on every core, write a figure and a recording each, and a
Markdown summary with a row per scenario.

Each scenario runs in its own worker process (``spawn``: no state of the parent is inherited)
with the explicit laws from the shared cache (builders of one law wait for one another, so a
tuning's laws are built once even when several workers start on an empty cache). A scenario
that fails (a bad file, a build error) is a row with its error, not a failed report.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from oculomotor.children import worker_pool
from oculomotor.errors import ConfigError


@dataclass(frozen=True)
class ReportRow:
    """One scenario's line of the summary."""

    scenario: str
    source: str
    status: str  # "passed", "FAILED" (an expectation), or "error: ..."
    eyes: dict[str, dict[str, Any]]
    failed_checks: list[str]
    figure: str | None
    recording: str | None
    wall_time_s: float
    saccades: tuple[dict[str, Any], ...] = ()
    extra_figures: tuple[str, ...] = ()


def _is_scenario(path: Path) -> bool:
    """Whether ``path`` is a regular file with a ``[scenario]`` table in its first MB (a FIFO
    or a device named ``*.toml`` is skipped, never opened: opening a FIFO waits for a
    writer)."""
    from oculomotor.scenario.loader import MAX_FILE_BYTES

    if not path.is_file():
        return False
    try:
        with path.open("rb") as f:
            head = f.read(MAX_FILE_BYTES)
    except OSError:
        return False
    return b"[scenario]" in head


def scenario_files(target: str | Path) -> list[Path]:
    """A scenario file, or every ``*.toml`` with a ``[scenario]`` table under a folder."""
    p = Path(target)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise ConfigError(f"expected a scenario file or folder, got {str(p)!r}", key="target")
    files = sorted(f for f in p.rglob("*.toml") if _is_scenario(f))
    if not files:
        raise ConfigError(f"expected scenario files under {str(p)!r}, found none", key="target")
    return files


def _run_one(path: str, out: str, cache: str | None) -> ReportRow:
    """Run one scenario in a worker: its recording, its figures, its row."""
    import oculomotor
    from oculomotor.control.cache import DiskCache
    from oculomotor.pipeline import Outputs, RunPlan
    from oculomotor.viz.figures import plot_forward_backward, plot_run, saccade_metrics

    t0 = time.perf_counter()
    stem = Path(path).stem
    try:
        sc = oculomotor.load_scenario(path)
        rrd = Path(out) / f"{stem}.rrd"
        plan = RunPlan(
            sc,
            cache=DiskCache(cache) if cache else None,
            outputs=Outputs(recording=rrd),
            stream=None,
        )
        report = plan.run()
        result = report.result
        png = plot_run(result, Path(out) / f"{stem}.png", scenario=sc)
        extra = []
        if len(sc.eyes) >= 2:
            mounts = {e.name: e.mount for e in sc.eyes}
            fb = plot_forward_backward(result, mounts, Path(out) / f"{stem}-forward.png")
            extra.append(fb.name)
        return ReportRow(
            scenario=sc.name,
            source=path,
            status="passed" if report.passed else "FAILED",
            eyes=report.summary["eyes"],
            failed_checks=[f"{c.check} ({c.eye})" for c in report.checks if not c.passed],
            figure=png.name,
            recording=rrd.name,
            wall_time_s=time.perf_counter() - t0,
            saccades=tuple(saccade_metrics(result)),
            extra_figures=tuple(extra),
        )
    except Exception as exc:  # a row with its error, never a crashed report
        return ReportRow(stem, path, f"error: {exc}", {}, [], None, None, time.perf_counter() - t0)


def run_report(
    target: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    cache: str | Path | None = None,
    progress: Any = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
) -> tuple[list[ReportRow], Path]:
    """Run every scenario of ``target`` into ``out`` (created) on ``workers`` processes
    (default: every core), or on Dask (``scheduler``: its address; ``dask_local``: a local
    cluster of that many workers; the workers must see ``out``); returns the rows and the
    summary's path (``out/README.md``)."""
    from oculomotor.outputs import Output, check_outputs

    files = scenario_files(target)
    check_outputs([Output("--out", out, folder=True)], files)
    out = Path(out)
    try:
        out.mkdir(exist_ok=True)  # in an existing folder: the one output rule
    except OSError as exc:
        raise ConfigError(f"cannot create the report folder: {exc}", key="--out") from exc
    if scheduler is not None and dask_local is not None:
        raise ConfigError("expected --scheduler or --dask-local, got both", key="--scheduler")
    args = [(str(f), str(out), None if cache is None else str(cache)) for f in files]
    rows: list[ReportRow] = []
    for row in _rows(args, workers, scheduler, dask_local):
        rows.append(row)
        if progress is not None:
            progress(len(rows), len(files), row)
    rows.sort(key=lambda r: r.source)
    from oculomotor.viz.figures import plot_main_sequence

    metrics = [m for r in rows for m in r.saccades]
    # a name no scenario's own figure takes (those are <scenario>.png)
    taken = {f"{r.scenario}.png" for r in rows}
    name = "main-sequence.png"
    while name in taken:
        name = "_" + name
    main_sequence = plot_main_sequence(metrics, out / name) if metrics else None
    summary = out / "README.md"
    summary.write_text(markdown(rows, target, main_sequence))
    return rows, summary


def fit_text(rows: list[ReportRow]) -> str:
    """The main sequence's fit over every row's saccades, in words."""
    from oculomotor.viz.figures import main_sequence_fit

    saccades = [m for r in rows for m in r.saccades]
    v, c = main_sequence_fit(saccades)
    if v is None or c is None:
        return f"peak speed = V (1 - exp(-A / C)) cannot be fitted to {len(saccades)} saccades"
    return f"peak speed = V (1 - exp(-A / C)) with V = {v:.1f} deg/s, C = {c:.2f} deg"


def _rows(
    args: list[tuple[str, str, str | None]],
    workers: int | None,
    scheduler: str | None,
    dask_local: int | None,
) -> Any:
    """Each scenario's row as it finishes, from a process pool or from Dask."""
    if scheduler is not None or dask_local is not None:
        from oculomotor.research.sweep import dask_client

        with dask_client(scheduler, dask_local) as client:
            from dask.distributed import as_completed as dask_completed

            futures = [client.submit(_run_one, *a, pure=False) for a in args]
            for f in dask_completed(futures):
                yield f.result()
        return
    n = min(workers or os.cpu_count() or 1, len(args))
    with worker_pool(n) as pool:  # its workers end with this process
        futures = [pool.submit(_run_one, *a) for a in args]
        for fut in cf.as_completed(futures):
            yield fut.result()


def markdown(rows: list[ReportRow], target: str | Path, main_sequence: Path | None = None) -> str:
    """The summary table: a row per scenario (per eye: saccades, time in window, lost)."""
    lines = [
        f"# oculomotor report: {target}",
        "",
        f"{sum(r.status == 'passed' for r in rows)} of {len(rows)} scenarios passed.",
        "",
        "| scenario | eye | saccades | refused | in window | lost | expectations | figure | "
        "recording |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        status = r.status if not r.failed_checks else f"FAILED: {', '.join(r.failed_checks)}"
        fig = " ".join(f"[png]({f})" for f in (r.figure, *r.extra_figures) if f)
        rrd = f"[rrd]({r.recording})" if r.recording else ""
        if not r.eyes:
            lines.append(f"| {r.scenario} | | | | | | {status} | {fig} | {rrd} |")
        for i, (eye, e) in enumerate(r.eyes.items()):
            first = i == 0
            lines.append(
                f"| {r.scenario if first else ''} | {eye} | {e['saccades']} | "
                f"{e['saccades_refused']} | "
                f"{e['in_window_fraction']:.3f} | {'yes' if e['lost'] else 'no'} | "
                f"{status if first else ''} | {fig if first else ''} | {rrd if first else ''} |"
            )
    if main_sequence is not None:
        n = sum(len(r.saccades) for r in rows)
        lines += ["", f"Saccade main sequence over the {n} saccades (those refused at onset "
                  f"or cut by the end of a run left out): {fit_text(rows)}. "
                  f"![main sequence]({main_sequence.name})"]  # fmt: skip
    lines += ["", "Figures: target dashed, camera solid, saccades thick with their onsets marked, "
              "a strip of each eye's modes; acceleration scenarios add the target's acceleration "
              "above. Recordings open in the rerun viewer (`rerun FILE.rrd`).", ""]  # fmt: skip
    return "\n".join(lines)
