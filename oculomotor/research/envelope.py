"""The tracking envelope (``oculomotor study envelope --out DIR``): where one eye keeps a
sinusoidal target, and where it stops, drawn against the physical limits that should say so.

Two sweeps of ``scenarios/studies/envelope-sinusoid.toml`` through the sweep engine
(:mod:`oculomotor.research.sweep`), each a Parquet table in ``DIR``:

- **motion**: frequency x amplitude of the sinusoid with an ideal camera;
- **sensor**: the camera's noise x latency at the file's own sinusoid (``repeat`` seeds each,
  the noise being random).

A heat map of the time in window per cell (``envelope.png``) marks the lost runs, and the
motion panel draws the curves where the target's peak acceleration ``A (2 pi f)^2`` reaches
the pursuit law's cap and the unit's acceleration bound, and where its peak rate
``A 2 pi f`` reaches the unit's rate: a loss left of the unit's curves is the eye's fault,
not physics'. ``envelope.md`` is the same as tables.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.progress import STDERR, Stream
from oculomotor.research.studies import _markdown, _out_dir, _rows, _scenario, _write
from oculomotor.research.sweep import Param, SweepReport, plan_sweep, run_sweep

__all__ = [
    "AMPLITUDES_DEG",
    "FREQUENCIES_HZ",
    "LATENCIES_FRAMES",
    "NOISES_DEG",
    "EnvelopeResult",
    "Limits",
    "envelope_study",
]

FREQUENCIES_HZ = (0.2, 0.3, 0.45, 0.6, 0.7, 0.78, 0.9, 1.0, 1.2)
AMPLITUDES_DEG = (2.0, 5.0, 10.0, 20.0)
NOISES_DEG = (0.0, 0.01, 0.02, 0.05)
LATENCIES_FRAMES = (0, 1, 2, 3)
SCENARIO = "envelope-sinusoid.toml"
FREQ, AMP = "targets[0].azimuth.frequency_hz", "targets[0].azimuth.amplitude_deg"
NOISE, LATENCY = "camera.noise_deg", "camera.latency_frames"
IN_WINDOW, LOST = "eyes.left.in_window_fraction", "eyes.left.lost"


@dataclass(frozen=True)
class Limits:
    """The physical limits drawn on the motion panel (deg/s^2, deg/s^2, deg/s)."""

    pursuit_accel_deg_s2: float
    unit_accel_deg_s2: float
    unit_rate_deg_s: float

    def amplitude_at(self, f_hz: float) -> dict[str, float]:
        """The amplitude (deg) at which a sinusoid of ``f_hz`` reaches each limit."""
        w = 2.0 * math.pi * f_hz
        return {
            "pursuit_accel": self.pursuit_accel_deg_s2 / (w * w),
            "unit_accel": self.unit_accel_deg_s2 / (w * w),
            "unit_rate": self.unit_rate_deg_s / w,
        }

    def within_unit(self, f_hz: float, amplitude_deg: float) -> bool:
        """Whether the unit can follow the sinusoid (its peak rate and acceleration)."""
        at = self.amplitude_at(f_hz)
        return amplitude_deg <= min(at["unit_accel"], at["unit_rate"])


@dataclass
class EnvelopeResult:
    motion: list[dict[str, Any]]  # one row per (frequency, amplitude)
    sensor: list[dict[str, Any]]  # one row per (noise, latency)
    limits: Limits
    markdown: str
    figure: Path
    parquets: tuple[Path, Path]
    reports: tuple[SweepReport, SweepReport]


def scenario_limits(path: Path) -> Limits:
    """The pursuit cap and the pan axis's bounds of the study scenario's plant and behaviour."""
    from oculomotor.scenario import load_scenario

    sc = load_scenario(path)
    pan = sc.plant.pan
    cap = sc.behavior.pursuit.max_accel_rad_s2
    return Limits(
        pursuit_accel_deg_s2=math.degrees(pan.max_accel_rad_s2 if cap is None else cap),
        unit_accel_deg_s2=math.degrees(pan.max_accel_rad_s2),
        unit_rate_deg_s=math.degrees(pan.max_rate_rad_s),
    )


def _cell(rows: Sequence[dict[str, Any]], **where: Any) -> dict[str, Any]:
    """The runs of one cell: median time in window, runs and lost runs (errors apart)."""
    mine = [r for r in rows if all(r[k] == v for k, v in where.items())]
    ok = [r for r in mine if r["status"] != "error"]
    iw = [float(r[IN_WINDOW]) for r in ok if r.get(IN_WINDOW) is not None]
    return {
        "runs": len(ok),
        "errors": len(mine) - len(ok),
        "in_window_median": float(np.median(iw)) if iw else None,
        "in_window_min": float(np.min(iw)) if iw else None,
        "lost": sum(bool(r[LOST]) for r in ok),
    }


def envelope_study(
    out: str | os.PathLike[str],
    *,
    frequencies_hz: Sequence[float] = FREQUENCIES_HZ,
    amplitudes_deg: Sequence[float] = AMPLITUDES_DEG,
    noises_deg: Sequence[float] = NOISES_DEG,
    latencies_frames: Sequence[int] = LATENCIES_FRAMES,
    repeat: int = 3,
    backend: str = "auto",
    cache: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    stream: Stream = STDERR,
) -> EnvelopeResult:
    """The envelope study (see the module): two sweeps, a heat map and the tables;
    ``repeat`` seeds per cell of the camera panel."""
    folder = _out_dir(out)
    path = _scenario(SCENARIO)
    kw: dict[str, Any] = {"workers": workers, "dask_local": dask_local, "scheduler": scheduler}
    freqs, amps = tuple(map(float, frequencies_hz)), tuple(map(float, amplitudes_deg))
    noises, lats = tuple(map(float, noises_deg)), tuple(map(int, latencies_frames))
    # the motion panel's camera is ideal (a run is its seed's for any seed): one run a cell
    motion_plan = plan_sweep(
        path, [Param(FREQ, freqs), Param(AMP, amps)], 1, backend=backend, cache=cache
    )
    sensor_plan = plan_sweep(
        path, [Param(NOISE, noises), Param(LATENCY, lats)], repeat, backend=backend, cache=cache
    )
    parquets = (folder / "envelope-motion.parquet", folder / "envelope-sensor.parquet")
    reports = (
        run_sweep(motion_plan, parquets[0], stream=stream, **kw),
        run_sweep(sensor_plan, parquets[1], stream=stream, **kw),
    )
    limits = scenario_limits(path)
    mrows, srows = _rows(parquets[0]), _rows(parquets[1])
    motion = []
    for f in freqs:
        for a in amps:
            w = 2.0 * math.pi * f
            motion.append(
                {
                    "frequency_hz": f,
                    "amplitude_deg": a,
                    "peak_accel_deg_s2": round(a * w * w, 1),
                    "peak_rate_deg_s": round(a * w, 1),
                    "within_unit": limits.within_unit(f, a),
                    **_cell(mrows, **{FREQ: f, AMP: a}),
                }
            )
    sensor = [
        {"noise_deg": n, "latency_frames": k, **_cell(srows, **{NOISE: n, LATENCY: k})}
        for n in noises
        for k in lats
    ]
    md = _tables(motion, sensor, limits)
    figure = folder / "envelope.png"
    plot_envelope(motion, sensor, limits, figure)
    _write(folder / "envelope.md", md, stream)
    return EnvelopeResult(motion, sensor, limits, md, figure, parquets, reports)


def _tables(motion: Sequence[dict[str, Any]], sensor: Sequence[dict[str, Any]], lim: Limits) -> str:
    head = (
        f"Limits: pursuit cap {lim.pursuit_accel_deg_s2:.0f} deg/s^2, unit "
        f"{lim.unit_accel_deg_s2:.0f} deg/s^2 and {lim.unit_rate_deg_s:.0f} deg/s.\n\n"
        "### Frequency x amplitude (ideal camera)\n\n"
    )
    m = _markdown(
        motion,
        [
            ("frequency_hz", "frequency (Hz)"),
            ("amplitude_deg", "amplitude (deg)"),
            ("peak_accel_deg_s2", "peak accel (deg/s^2)"),
            ("peak_rate_deg_s", "peak rate (deg/s)"),
            ("within_unit", "within the unit"),
            ("in_window_median", "in window"),
            ("lost", "lost runs"),
            ("errors", "errors"),
        ],
    )
    s = _markdown(
        sensor,
        [
            ("noise_deg", "noise (deg)"),
            ("latency_frames", "latency (frames)"),
            ("runs", "runs"),
            ("in_window_median", "in window (median)"),
            ("in_window_min", "in window (min)"),
            ("lost", "lost runs"),
            ("errors", "errors"),
        ],
    )
    return head + m + "\n\n### Camera noise x latency\n\n" + s


def _grid(rows: Sequence[dict[str, Any]], xs: Sequence[Any], ys: Sequence[Any], kx: str, ky: str):
    z = np.full((len(ys), len(xs)), np.nan)
    lost = np.zeros((len(ys), len(xs)), dtype=bool)
    for r in rows:
        i, j = ys.index(r[ky]), xs.index(r[kx])
        if r["in_window_median"] is not None:
            z[i, j] = r["in_window_median"]
        lost[i, j] = r["lost"] > 0
    return z, lost


def plot_envelope(
    motion: Sequence[dict[str, Any]], sensor: Sequence[dict[str, Any]], lim: Limits, path: Path
) -> None:
    """The two heat maps of time in window, lost cells crossed, limits drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fs = sorted({r["frequency_hz"] for r in motion})
    amps = sorted({r["amplitude_deg"] for r in motion})
    noises = sorted({r["noise_deg"] for r in sensor})
    lats = sorted({r["latency_frames"] for r in sensor})
    fig, axes = plt.subplots(
        1, 2, figsize=(11, 4.4), gridspec_kw={"width_ratios": [1.6, 1]}, layout="constrained"
    )
    z, lost = _grid(motion, fs, amps, "frequency_hz", "amplitude_deg")
    ax = axes[0]
    im = ax.imshow(z, origin="lower", cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for i, j in zip(*np.nonzero(lost), strict=True):
        ax.text(j, i, "lost", ha="center", va="center", color="red", fontsize=8, weight="bold")
    # the limits as curves over the cell indices: amplitude index interpolated in log space
    fine = np.linspace(fs[0], fs[-1], 200)
    fx = np.interp(fine, fs, range(len(fs)))
    la = np.log(amps)
    styles = {
        "pursuit_accel": ("pursuit cap", "black", "--"),
        "unit_accel": ("unit acceleration", "orange", "-"),
        "unit_rate": ("unit rate", "red", ":"),
    }
    for key, (label, colour, ls) in styles.items():
        at = np.array([lim.amplitude_at(f)[key] for f in fine])
        ay = np.interp(np.log(at), la, range(len(amps)), left=np.nan, right=np.nan)
        ax.plot(fx, ay, color=colour, ls=ls, lw=1.6, label=label)
    ax.set_xticks(range(len(fs)), [f"{f:g}" for f in fs])
    ax.set_yticks(range(len(amps)), [f"{a:g}" for a in amps])
    ax.set_xlabel("target frequency (Hz)")
    ax.set_ylabel("target amplitude (deg)")
    ax.set_title("ideal camera")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=8, frameon=False)
    z2, lost2 = _grid(sensor, lats, noises, "latency_frames", "noise_deg")
    ax = axes[1]
    ax.imshow(z2, origin="lower", cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for i, j in zip(*np.nonzero(lost2), strict=True):
        ax.text(j, i, "lost", ha="center", va="center", color="red", fontsize=8, weight="bold")
    ax.set_xticks(range(len(lats)), [str(k) for k in lats])
    ax.set_yticks(range(len(noises)), [f"{n:g}" for n in noises])
    ax.set_xlabel("camera latency (frames)")
    ax.set_ylabel("camera noise (deg)")
    ax.set_title("camera (median over seeds)")
    fig.colorbar(im, ax=axes, label="time in window (fraction)", shrink=0.9)
    fig.suptitle("Tracking envelope of one eye: a sinusoidal target")
    fig.savefig(path, dpi=120)
    plt.close(fig)
