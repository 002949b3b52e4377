"""The step saccades of ``scenarios/saccades/``, measured from ``oculomotor run --trace`` files.

For each step (pan 5-80 deg, tilt 30 deg): the frames the trace spends in ``saccade`` are
within one frame of the smallest horizon for which a directly solved LP (the reference of
``tests/test_mintime.py``) lands from the trace's state at onset, and the camera never passes
the target by more than the landing window. ``python -m tests.test_saccade_table`` prints the
table (move, frames, LP minimum, duration, rate/acceleration bound, overshoot, settle time).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import oculomotor
from oculomotor.cli import main
from oculomotor.models.plant import tracking_model
from tests.test_mintime import ReferenceLP

ROOT = Path(__file__).resolve().parents[1]
STEPS = [
    ("step-5deg", "pan"),
    ("step-10deg", "pan"),
    ("step-20deg", "pan"),
    ("step-40deg", "pan"),
    ("step-60deg", "pan"),
    ("step-80deg", "pan"),
    ("tilt-step-30deg", "tilt"),
]


def measure(stem: str, axis: str, folder: Path) -> dict[str, float]:
    path = ROOT / "scenarios" / "saccades" / f"{stem}.toml"
    trace = folder / f"{stem}.parquet"
    assert main(["run", str(path), "--trace", str(trace)]) == 0
    d = pq.read_table(trace).to_pydict()
    mode = np.array(d["mode"])
    sacc = np.flatnonzero(mode == "saccade")
    onset = int(sacc[0])
    frames = int(np.sum(mode == "saccade"))
    assert np.all(np.diff(sacc) == 1), "one saccade, in one piece"
    ang = np.radians(np.array(d[f"{axis}_deg"]))
    rate = np.radians(np.array(d[f"{axis}_rate_deg_s"]))
    tgt = np.radians(np.array(d[f"target_{axis}_deg"]))
    err = np.array(d[f"err_{axis}_deg"])
    sc = oculomotor.load_scenario(path)
    b = sc.behavior
    model = tracking_model(
        getattr(sc.plant, axis), sc.plant.camera.period_s, b.pursuit.target_speed_time_constant_s
    )
    ref = ReferenceLP(model, b.saccade)
    x0 = np.array([ang[onset], rate[onset], tgt[onset] - ang[onset], -rate[onset]])
    n_ref = next(N for N in range(1, 200) if ref.feasible(x0, 0.0, N))
    side = math.copysign(1.0, err[onset])
    after = onset + frames + round(0.5 / model.period_s)
    overshoot = max(0.0, -float(np.min(side * err[onset:after])))
    outside = np.flatnonzero(np.abs(err[onset:]) > 0.5)
    settle = (outside[-1] + 1) * model.period_s if outside.size else 0.0
    ax = model.axis
    amp = abs(float(tgt[onset] - ang[onset]))
    a, r = ax.max_accel_rad_s2, ax.max_rate_rad_s
    bound = 2 * math.sqrt(amp / a) if amp < r * r / a else amp / r + r / a
    return {
        "move_deg": math.degrees(amp),
        "frames": frames,
        "lp_minimum": n_ref,
        "duration_s": frames * model.period_s,
        "bound_s": bound,
        "overshoot_deg": overshoot,
        "settle_s": settle,
        "window_deg": math.degrees(b.saccade.landing_window_rad),
    }


@pytest.mark.parametrize(("stem", "axis"), STEPS, ids=[s for s, _ in STEPS])
def test_step_saccade_from_its_trace(tmp_path, stem, axis, default_law_cache):
    row = measure(stem, axis, tmp_path)
    assert abs(row["frames"] - row["lp_minimum"]) <= 1, row
    assert row["overshoot_deg"] <= row["window_deg"], row


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        rows = [(stem, measure(stem, axis, Path(tmp))) for stem, axis in STEPS]
    print(
        f"{'move':>16} {'frames':>6} {'LP min':>6} {'duration s':>10} {'bound s':>8} "
        f"{'overshoot deg':>13} {'within 0.5 deg after s':>22}",
        file=sys.stdout,
    )
    for stem, r in rows:
        print(
            f"{stem:>16} {r['frames']:>6} {r['lp_minimum']:>6} {r['duration_s']:>10.3f} "
            f"{r['bound_s']:>8.3f} {r['overshoot_deg']:>13.3f} {r['settle_s']:>22.3f}"
        )
