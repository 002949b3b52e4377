"""The hardware's columns in a run's Parquet trace (``oculomotor hw --trace``): for each eye
and frame, the share of the frame's line time its unit's bytes took, each way, and the pose's
prediction error at a position poll read during the frame.

The trace is written by the run pipeline's sink, as every run's is
(:mod:`oculomotor.sim.frames`); what a unit's driver measured is its own, known after the
loop (a poll is read between frames, by the unit's worker), so :func:`frame_columns` gathers
it per frame before the units close and :func:`add_columns` joins it to the finished file,
written again whole (through a ``.partial`` file, renamed), with the columns' units in the
metadata beside the others'.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

# (name, arrow type name, unit), after the trace's own columns; a frame without a poll has a
# null error, a frame whose bytes were not counted (the first) null budgets
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("line_out_fraction", "float64", "1"),  # the frame's bytes out: wire time over the frame
    ("line_in_fraction", "float64", "1"),  # and in
    ("pose_error_pan_deg", "float64", "deg"),  # measured less predicted, the unit's direction
    ("pose_error_tilt_deg", "float64", "deg"),
)

Row = dict[str, float]


def frame_columns(
    units: Mapping[str, Any],
    frame_ticks: Mapping[str, Sequence[int]],
    frame_bytes: Mapping[str, Sequence[tuple[int, int]]],
    t0: float | None,
    baud: int,
    period_s: float,
) -> dict[tuple[str, int], Row]:
    """``(eye, tick) -> {column: value}`` from each eye's unit (a
    :class:`~oculomotor.hw.unit.PtuUnit`), the bytes each frame put on its line (from the
    run's :class:`~oculomotor.hw.watch.UnitWatch`) and ``t0``, the monotonic time of the
    run's t = 0 (a poll read at ``t`` is frame ``floor((t - t0) / period_s)``'s; the last
    poll of a frame is its)."""
    capacity = period_s * baud / 10.0  # characters a frame's time holds, each way
    out: dict[tuple[str, int], Row] = {}
    for name, unit in units.items():
        for k, (b_out, b_in) in zip(frame_ticks[name], frame_bytes[name], strict=True):
            row = out.setdefault((name, k), {})
            row["line_out_fraction"] = b_out / capacity
            row["line_in_fraction"] = b_in / capacity
        if t0 is None:
            continue
        d = unit.driver
        times = d.prediction_error_times()
        for axis, errors in d.prediction_errors().items():
            deg = math.degrees(d.resolution(axis).to_rad(1))
            column = f"pose_error_{axis.label.lower()}_deg"
            for t, e in zip(times[axis], errors, strict=True):
                k = math.floor((t - t0) / period_s)
                out.setdefault((name, k), {})[column] = e * deg
    return out


def add_columns(path: str | Path, rows: Mapping[tuple[str, int], Row]) -> None:
    """Join :data:`COLUMNS` from ``rows`` to the trace at ``path`` (by its ``eye`` and
    ``tick``), their units into its metadata's ``units``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from oculomotor.sim.frames import METADATA_KEY

    path = Path(path)
    table = pq.read_table(path)
    keys = list(zip(table.column("eye").to_pylist(), table.column("tick").to_pylist(), strict=True))
    for name, _, _ in COLUMNS:
        values = [rows.get(key, {}).get(name) for key in keys]
        table = table.append_column(name, pa.array(values, type=pa.float64()))
    meta = dict(table.schema.metadata or {})
    if METADATA_KEY in meta:
        info = json.loads(meta[METADATA_KEY])
        info.setdefault("units", {}).update({n: unit for n, _, unit in COLUMNS})
        meta[METADATA_KEY] = json.dumps(info).encode()
    table = table.replace_schema_metadata(meta)
    partial = path.with_name(path.name + ".partial")
    pq.write_table(table, partial)
    os.replace(partial, path)
