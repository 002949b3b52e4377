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
from oculomotor.sim.result import EyeTrace

_FLOAT_FIELDS = (
    "pan",
    "tilt",
    "pan_rate",
    "tilt_rate",
    "target_pan",
    "target_tilt",
    "err_pan",
    "err_tilt",
    "u_pan",
    "u_tilt",
)


class TraceSink(BaseSink):
    """The per-tick arrays of every eye (:class:`~oculomotor.sim.result.EyeTrace`) and the
    time axis, built from the ticks."""

    def __init__(self) -> None:
        self._t: list[float] = []
        self._rows: dict[str, list[tuple[Any, ...]]] = {}

    def on_start(self, info: RunInfo) -> None:
        self._t = []
        self._rows = {name: [] for name in info.eyes}

    def on_tick(self, tick: Tick) -> None:
        self._t.append(tick.time_s)
        rows = self._rows
        for e in tick.eyes:
            (pan, pan_rate), (tilt, tilt_rate) = e.state
            tp, tt = e.truth
            c = e.command
            rows[e.name].append(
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

    @property
    def t(self) -> np.ndarray:
        return np.array(self._t, dtype=float)

    def traces(self) -> dict[str, EyeTrace]:
        out = {}
        for name, rows in self._rows.items():
            cols = list(zip(*rows, strict=True)) if rows else [()] * 14
            f = {k: np.array(cols[i], dtype=float) for i, k in enumerate(_FLOAT_FIELDS)}
            out[name] = EyeTrace(
                **f,
                mode=np.array(cols[10], dtype=np.int8),
                visible=np.array(cols[11], dtype=bool),
                horizon_pan=np.array(cols[12], dtype=np.int16),
                horizon_tilt=np.array(cols[13], dtype=np.int16),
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
