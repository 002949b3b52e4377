"""A run as a table: the per-tick trace's columns, their units, the file's metadata, and the
same table built from a :class:`~oculomotor.sim.result.SimResult` in memory.

Why one module: the Parquet trace (``oculomotor run --trace``, streamed tick by tick by
:class:`~oculomotor.sim.sinks.ParquetTraceSink`) and ``SimResult.to_arrow()`` /
``to_pandas()`` / ``to_polars()`` must be the same table, so a notebook reading a trace and one
holding the result compute on the same frame (``tests/test_frames.py``: ``pd.read_parquet`` of a
trace equals ``to_pandas()`` of its run). Both use :data:`COLUMNS` and :func:`degrees` here.

A trace carries metadata (the Parquet schema's key ``oculomotor``, one JSON object): the
scenario's name, its file and that file's SHA-256, the seed, the project's version and each
column's unit, so a table found later says what made it. Missing values are nulls, never empty
strings (``coordination`` without a head coordinator).

pyarrow is imported where a table is built (it is a dependency; pandas and polars are optional).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from oculomotor.automaton.chart import Mode, Region

if TYPE_CHECKING:
    from oculomotor.scenario.model import Scenario
    from oculomotor.sim.result import SimResult

__all__ = ["COLUMNS", "METADATA_KEY", "UNITS", "degrees", "metadata_of", "result_table", "schema"]

# (name, arrow type name, unit); one row per eye and tick, in tick order then eye order
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("tick", "int64", "1"),
    ("t_s", "float64", "s"),
    ("eye", "string", ""),
    ("mode", "string", ""),
    ("pan_deg", "float64", "deg"),
    ("tilt_deg", "float64", "deg"),
    ("pan_rate_deg_s", "float64", "deg/s"),
    ("tilt_rate_deg_s", "float64", "deg/s"),
    ("target_pan_deg", "float64", "deg"),
    ("target_tilt_deg", "float64", "deg"),
    ("err_pan_deg", "float64", "deg"),
    ("err_tilt_deg", "float64", "deg"),
    ("u_pan", "float64", "rad/s (velocity servo) or rad/s^2 (double integrator)"),
    ("u_tilt", "float64", "rad/s (velocity servo) or rad/s^2 (double integrator)"),
    ("visible", "bool", ""),
    ("horizon_pan", "int32", "frames (0 landed, -1 outside saccades)"),
    ("horizon_tilt", "int32", "frames (0 landed, -1 outside saccades)"),
    ("coordination", "string", ""),
)
UNITS = {name: unit for name, _, unit in COLUMNS}
METADATA_KEY = b"oculomotor"
_RAD_PER_DEG = math.pi / 180.0


def degrees(x: Any) -> Any:
    """Radians to degrees as ``math.degrees`` computes them (``x / (pi / 180)``), for an array
    too: the streamed trace and the in-memory table agree to the bit."""
    return x / _RAD_PER_DEG


def region_label(value: int) -> str | None:
    """A coordination value's label; None without a coordinator (a null, not '')."""
    return Region(int(value)).label if value >= 0 else None


def schema(metadata: dict[str, Any] | None = None) -> Any:
    """The trace's pyarrow schema, with ``metadata`` under :data:`METADATA_KEY`."""
    import pyarrow as pa

    types = {"int64": pa.int64(), "float64": pa.float64(), "string": pa.string()}
    types |= {"bool": pa.bool_(), "int32": pa.int32()}
    meta = None if metadata is None else {METADATA_KEY: json.dumps(metadata).encode()}
    return pa.schema([(n, types[t]) for n, t, _ in COLUMNS], metadata=meta)


def _sha256(path: str) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def metadata_of(scenario: Scenario) -> dict[str, Any]:
    """What a trace of ``scenario`` says about itself (the JSON under :data:`METADATA_KEY`)."""
    from oculomotor import __version__

    source = scenario.source or None
    return {
        "scenario": scenario.name,
        "scenario_file": source,
        "scenario_sha256": _sha256(source) if source else None,
        "seed": scenario.seed,
        "oculomotor_version": __version__,
        "period_s": scenario.plant.camera.period_s,
        "units": UNITS,
    }


def result_table(result: SimResult, metadata: dict[str, Any] | None = None) -> Any:
    """``result`` as the trace's pyarrow Table (:data:`COLUMNS`, rows in tick order, eyes in
    the result's order within a tick)."""
    import pyarrow as pa

    names = list(result.eyes)
    n, k = len(result.t), len(names)
    coord = result.coordination
    if coord is None or coord.size != n:
        coord = np.full(n, -1, dtype=np.int8)
    labels = {m.value: m.label for m in Mode}
    regions = [region_label(int(c)) for c in coord]

    def stack(get: Any) -> np.ndarray:
        """Per-eye arrays interleaved: row ``i * k + j`` is tick ``i`` of eye ``j``."""
        return np.column_stack([np.asarray(get(result.eyes[e])) for e in names]).reshape(-1)

    cols: dict[str, Any] = {
        "tick": np.repeat(np.arange(n, dtype=np.int64), k),
        "t_s": np.repeat(np.asarray(result.t, dtype=float), k),
        "eye": names * n,
        "mode": [labels[int(m)] for m in stack(lambda tr: tr.mode)],
    }
    for col, field in (
        ("pan_deg", "pan"),
        ("tilt_deg", "tilt"),
        ("pan_rate_deg_s", "pan_rate"),
        ("tilt_rate_deg_s", "tilt_rate"),
        ("target_pan_deg", "target_pan"),
        ("target_tilt_deg", "target_tilt"),
        ("err_pan_deg", "err_pan"),
        ("err_tilt_deg", "err_tilt"),
    ):
        cols[col] = degrees(stack(lambda tr, f=field: getattr(tr, f)).astype(float))
    cols["u_pan"] = stack(lambda tr: tr.u_pan).astype(float)
    cols["u_tilt"] = stack(lambda tr: tr.u_tilt).astype(float)
    cols["visible"] = stack(lambda tr: tr.visible).astype(bool)
    cols["horizon_pan"] = stack(lambda tr: tr.horizon_pan).astype(np.int32)
    cols["horizon_tilt"] = stack(lambda tr: tr.horizon_tilt).astype(np.int32)
    cols["coordination"] = [r for r in regions for _ in range(k)]
    return pa.Table.from_pydict(cols, schema=schema(metadata))
