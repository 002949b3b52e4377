"""Sinks shipped with the loop: the trace (the run's arrays), the transition log, progress.

A sink sees :meth:`on_start` once, then every transition as it happens and every tick after
its transitions, then :meth:`on_end` when the run completes (not after an interrupted or
failed run: a sink must not present partial results as complete).
"""

from __future__ import annotations

import contextlib
import math
import os
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from oculomotor.automaton.chart import Transition
from oculomotor.models.kinematics import wrap_angle
from oculomotor.outputs import completed
from oculomotor.sim.frames import COLUMNS as TRACE_COLUMNS
from oculomotor.sim.frames import degrees, region_label
from oculomotor.sim.parts import BaseSink, RunInfo, Tick
from oculomotor.sim.result import FLOAT_FIELDS, EyeTrace


class TraceSink(BaseSink):
    """The per-tick arrays of every eye (:class:`~oculomotor.sim.result.EyeTrace`) and the
    time axis, built from the ticks.

    Rows are kept as tuples for :data:`CHUNK` ticks, then packed into a float64 block (14
    columns, 112 bytes per eye and tick), so a long run's memory grows by what its arrays
    need, not by Python objects: a one-hour run of two eyes holds ~25 MB of trace.
    """

    CHUNK = 4096

    def __init__(self) -> None:
        self._t: list[float] = []
        self._coord: list[int] = []
        self._rows: dict[str, list[tuple[Any, ...]]] = {}
        self._blocks: dict[str, list[np.ndarray]] = {}

    def on_start(self, info: RunInfo) -> None:
        self._t = []
        self._coord = []
        self._rows = {name: [] for name in info.eyes}
        self._blocks = {name: [] for name in info.eyes}

    def on_tick(self, tick: Tick) -> None:
        self._t.append(tick.time_s)
        self._coord.append(tick.coordination)
        rows = self._rows
        for e in tick.eyes:
            (pan, pan_rate), (tilt, tilt_rate) = e.state
            tp, tt = e.truth
            c = e.command
            row = rows[e.name]
            row.append(
                (
                    pan,
                    tilt,
                    pan_rate,
                    tilt_rate,
                    tp,
                    tt,
                    wrap_angle(tp - pan),
                    tt - tilt,
                    e.applied[0],
                    e.applied[1],
                    int(c.mode),
                    e.observation is not None,
                    c.horizon_pan,
                    c.horizon_tilt,
                )
            )
            if len(row) >= self.CHUNK:
                self._blocks[e.name].append(np.array(row, dtype=float).reshape(-1, 14))
                row.clear()

    @property
    def t(self) -> np.ndarray:
        return np.array(self._t, dtype=float)

    @property
    def coordination(self) -> np.ndarray:
        """The coordinator's region per tick (:class:`~oculomotor.automaton.chart.Region`
        values; -1 without a coordinator)."""
        return np.array(self._coord, dtype=np.int8)

    def traces(self) -> dict[str, EyeTrace]:
        out = {}
        for name, rows in self._rows.items():
            blocks = [*self._blocks[name], np.array(rows, dtype=float).reshape(-1, 14)]
            cols = np.concatenate(blocks, axis=0).T
            f = {k: np.ascontiguousarray(cols[i]) for i, k in enumerate(FLOAT_FIELDS)}
            out[name] = EyeTrace(
                **f,
                mode=cols[10].astype(np.int8),
                visible=cols[11].astype(bool),
                horizon_pan=cols[12].astype(np.int16),
                horizon_tilt=cols[13].astype(np.int16),
            )
        return out


class TransitionLog(BaseSink):
    """Every transition of every eye, in the order they happened."""

    def __init__(self) -> None:
        self.transitions: list[Transition] = []

    def on_start(self, info: RunInfo) -> None:
        self.transitions = []

    def on_transition(self, transition: Transition) -> None:
        self.transitions.append(transition)


class ProgressSink(BaseSink):
    """A progress bar of simulated ticks on ``stream`` (stderr by default): tqdm's on a
    terminal, plain log lines elsewhere (:func:`oculomotor.progress.progress_bar`)."""

    def __init__(self, stream: TextIO | None = None, desc: str = "  simulating") -> None:
        self.stream = stream
        self.desc = desc
        self._bar: Any = None
        self._every = 1
        self._pending = 0

    def on_start(self, info: RunInfo) -> None:
        import sys

        from oculomotor.progress import progress_bar

        self._bar = progress_bar(
            self.stream if self.stream is not None else sys.stderr,
            total=info.n_ticks,
            desc=self.desc,
            unit=" ticks",
            mininterval=0.2,
        )
        # tqdm's update costs ~0.3 us when it does not redraw: batch a few ticks anyway
        self._every = max(1, math.ceil((info.n_ticks or 1000) / 1000))
        self._pending = 0

    def on_tick(self, tick: Tick) -> None:
        self._pending += 1
        if self._pending >= self._every:
            self._bar.update(self._pending)
            self._pending = 0

    def on_end(self) -> None:
        if self._bar is not None:
            self._bar.update(self._pending)
            self._bar.close()
            self._bar = None


class ParquetTraceSink(BaseSink):
    """A per-tick trace on disk: one row per eye and tick, streamed in row groups of
    ``rows_per_group`` ticks (memory stays flat however long the run). Written to
    ``path.partial`` and renamed to ``path`` when the run ends, so an interrupted run leaves
    nothing that looks complete.

    Columns: ``tick``, ``t_s``, ``eye``, ``mode``, ``pan_deg``, ``tilt_deg``,
    ``pan_rate_deg_s``, ``tilt_rate_deg_s``, ``target_pan_deg``, ``target_tilt_deg``,
    ``err_pan_deg``, ``err_tilt_deg``, ``u_pan``, ``u_tilt`` (the applied inputs: rad/s for a
    velocity servo, rad/s^2 for a double integrator), ``visible``, ``horizon_pan``,
    ``horizon_tilt`` (the saccade's frames left to landing, 0 landed, -1 outside saccades),
    ``coordination`` (the head coordinator's region, ``independent`` / ``synchronous``; null
    without a coordinator). The columns, their units and the file's ``metadata`` (the
    scenario, its file's hash, the seed, the version: :func:`oculomotor.sim.frames.metadata_of`)
    are :mod:`oculomotor.sim.frames`', the table ``SimResult.to_arrow()`` builds too.
    """

    COLUMNS = tuple(name for name, _, _ in TRACE_COLUMNS)

    def __init__(
        self, path: str | Path, rows_per_group: int = 4096, metadata: dict[str, Any] | None = None
    ) -> None:
        self.metadata = metadata
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + ".partial")
        self.rows_per_group = rows_per_group
        self._writer: Any = None
        self._buf: dict[str, list[Any]] = {}

    def on_start(self, info: RunInfo) -> None:
        import pyarrow.parquet as pq

        from oculomotor.sim.frames import schema

        self._schema = schema(self.metadata)
        self._writer = pq.ParquetWriter(self.partial, self._schema)
        self._buf = {c: [] for c in self.COLUMNS}

    def on_tick(self, tick: Tick) -> None:
        b = self._buf
        deg = degrees
        region = region_label(tick.coordination)
        for e in tick.eyes:
            (pan, pan_rate), (tilt, tilt_rate) = e.state
            tp, tt = e.truth
            c = e.command
            b["tick"].append(tick.tick)
            b["t_s"].append(tick.time_s)
            b["eye"].append(e.name)
            b["mode"].append(c.mode.label)
            b["pan_deg"].append(deg(pan))
            b["tilt_deg"].append(deg(tilt))
            b["pan_rate_deg_s"].append(deg(pan_rate))
            b["tilt_rate_deg_s"].append(deg(tilt_rate))
            b["target_pan_deg"].append(deg(tp))
            b["target_tilt_deg"].append(deg(tt))
            b["err_pan_deg"].append(deg(wrap_angle(tp - pan)))
            b["err_tilt_deg"].append(deg(tt - tilt))
            b["u_pan"].append(e.applied[0])
            b["u_tilt"].append(e.applied[1])
            b["visible"].append(e.observation is not None)
            b["horizon_pan"].append(c.horizon_pan)
            b["horizon_tilt"].append(c.horizon_tilt)
            b["coordination"].append(region)
        if len(b["tick"]) >= self.rows_per_group:
            self._flush()

    def _flush(self) -> None:
        import pyarrow as pa

        if self._buf["tick"]:
            self._writer.write_table(pa.Table.from_pydict(self._buf, schema=self._schema))
            self._buf = {c: [] for c in self.COLUMNS}

    def on_end(self) -> None:
        self._flush()
        self._writer.close()
        self._writer = None
        os.replace(self.partial, self.path)
        completed(self.path)

    def abort(self) -> None:
        """Close and remove the partial file (an interrupted or failed run)."""
        if self._writer is not None:
            with contextlib.suppress(Exception):
                self._writer.close()
            self._writer = None
        with contextlib.suppress(OSError):
            self.partial.unlink()
