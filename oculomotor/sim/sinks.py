"""Sinks shipped with the loop: the trace (the run's arrays), the transition log, progress.

A sink sees :meth:`on_start` once, then every transition as it happens and every tick after
its transitions, then :meth:`on_end` when the run completes (not after an interrupted or
failed run: a sink must not present partial results as complete).
"""

from __future__ import annotations

import math
from typing import Any, TextIO

import numpy as np

from oculomotor.automaton.chart import Transition
from oculomotor.models.kinematics import wrap_angle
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
        self._rows: dict[str, list[tuple[Any, ...]]] = {}
        self._blocks: dict[str, list[np.ndarray]] = {}

    def on_start(self, info: RunInfo) -> None:
        self._t = []
        self._rows = {name: [] for name in info.eyes}
        self._blocks = {name: [] for name in info.eyes}

    def on_tick(self, tick: Tick) -> None:
        self._t.append(tick.time_s)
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
    """A tqdm progress bar of simulated ticks on ``stream`` (stderr by default)."""

    def __init__(self, stream: TextIO | None = None, desc: str = "  simulating") -> None:
        self.stream = stream
        self.desc = desc
        self._bar: Any = None
        self._every = 1
        self._pending = 0

    def on_start(self, info: RunInfo) -> None:
        import sys

        from tqdm import tqdm

        self._bar = tqdm(
            total=info.n_ticks,
            desc=self.desc,
            unit=" ticks",
            file=self.stream if self.stream is not None else sys.stderr,
            mininterval=0.2,
            dynamic_ncols=True,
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

    def close(self) -> None:
        """Close the bar without completing it (an interrupted run)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
