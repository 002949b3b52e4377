"""Paper-style figures (matplotlib, Agg backend: no display needed).

As in the paper's Figs. 4 and 5: target (dashed) and camera (solid) angle against time, with
saccades drawn thicker and each saccade onset marked by a triangle below or above the line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.automaton.chart import Mode
from oculomotor.models.geometry import forward_component_array
from oculomotor.sim.result import SimResult

MODE_COLOURS = {
    Mode.SCAN: "#999999",
    Mode.SMOOTH_PURSUIT: "#1f77b4",
    Mode.SACCADE: "#d62728",
    Mode.REACQUIRE: "#ff7f0e",
}


FIG_WIDTH_IN = 9.0
DPI = 110


def _save(fig: Any, path: str | Path) -> Path:
    """Lay out, write at :data:`DPI` (the figure's size in pixels is its size in inches times
    DPI: no tight bounding box) and close."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return out


def figure_size_px(n_eyes: int, target_accel: bool) -> tuple[int, int]:
    """The pixel size of :func:`plot_run`'s PNG (width, height)."""
    return round(FIG_WIDTH_IN * DPI), round(_height_in(n_eyes, target_accel) * DPI)


def _height_in(n_eyes: int, target_accel: bool) -> float:
    return 3.2 * n_eyes + 0.8 + (1.6 if target_accel else 0.0)


def _mode_strip(strip: Any, t: np.ndarray, modes: np.ndarray, dt: float) -> None:
    """The mode of each tick as a coloured strip under an eye's angle plot, with its legend."""
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap([MODE_COLOURS[m] for m in Mode])
    strip.imshow(
        modes[None, :],
        aspect="auto",
        cmap=cmap,
        vmin=-0.5,
        vmax=len(Mode) - 0.5,
        extent=(t[0], t[-1] + dt, 0, 1),
        interpolation="nearest",
    )
    for m in Mode:
        strip.plot([], [], "s", color=MODE_COLOURS[m], label=m.label)
    strip.set_yticks([])
    strip.set_ylim(0, 1)
    strip.legend(loc="upper right", bbox_to_anchor=(1, -0.35), fontsize=7, ncol=4, frameon=False)


def plot_run(
    result: SimResult, path: str | Path, *, axis: str = "pan", target_accel: bool = False
) -> Path:
    """Write one PNG per run: angle traces per eye plus a mode strip (Fig. 4); with
    ``target_accel`` the primary target's acceleration above them (Fig. 5, from the recorded
    target angle of the first eye). Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if axis not in ("pan", "tilt"):
        raise ValueError(f"axis must be 'pan' or 'tilt', got {axis!r}")
    eyes = list(result.eyes)
    extra = 1 if target_accel else 0
    fig, axes = plt.subplots(
        2 * len(eyes) + extra,
        1,
        figsize=(FIG_WIDTH_IN, _height_in(len(eyes), target_accel)),
        sharex=True,
        gridspec_kw={"height_ratios": [1.6] * extra + [4, 0.6] * len(eyes)},
    )
    t = result.t
    if target_accel:
        tgt0 = np.degrees(getattr(result.eyes[eyes[0]], f"target_{axis}"))
        acc = np.gradient(np.gradient(tgt0, result.period_s), result.period_s)
        axes[0].plot(t, acc, color="#444444", lw=1.2)
        axes[0].set_ylabel("target accel.\n(deg/s$^2$)", fontsize=8)
        axes[0].grid(alpha=0.3)
        axes[0].set_title(f"{result.scenario}: target acceleration", fontsize=10)
    for k, name in enumerate(eyes):
        tr = result.eyes[name]
        ax, strip = axes[extra + 2 * k], axes[extra + 2 * k + 1]
        cam = np.degrees(getattr(tr, axis))
        tgt = np.degrees(getattr(tr, f"target_{axis}"))
        ax.plot(t, tgt, "k--", lw=1.2, label="target")
        ax.plot(t, cam, color="#1f77b4", lw=1.4, label="camera")
        sacc = tr.mode == Mode.SACCADE.value
        ax.plot(t, np.where(sacc, cam, np.nan), color="#d62728", lw=3.2, label="saccade")
        span = max(float(np.ptp(np.r_[cam, tgt])), 1.0)
        for tr_ in result.saccades(name):
            i = min(tr_.tick, len(t) - 1)
            below = tgt[i] >= cam[i]
            y = cam[i] - 0.06 * span if below else cam[i] + 0.06 * span
            ax.plot(t[i], y, "^" if below else "v", color="#d62728", ms=7)
        ax.set_ylabel(f"{axis} (deg)")
        ax.set_title(f"{result.scenario} - eye '{name}'", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        _mode_strip(strip, t, tr.mode, result.period_s)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


def forward_components(result: SimResult, mounts: dict[str, Any]) -> dict[str, np.ndarray]:
    """Each eye's forward/backward component per tick: the projection of its gaze on the
    head's forward axis (+1 forward, -1 backward). ``mounts``: eye name -> Mount."""
    out = {}
    for name, tr in result.eyes.items():
        out[name] = forward_component_array(mounts[name], tr.pan, tr.tilt)
    return out


def plot_forward_backward(result: SimResult, mounts: dict[str, Any], path: str | Path) -> Path:
    """Both eyes' forward/backward components against time, with their Pearson correlation
    (the chameleon's negative correlation shows as a value below zero)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    comps = forward_components(result, mounts)
    names = list(comps)
    fig, ax = plt.subplots(figsize=(FIG_WIDTH_IN, 3.0))
    for name in names:
        ax.plot(result.t, comps[name], lw=1.4, label=name)
    title = f"{result.scenario}: forward/backward components"
    if len(names) >= 2:
        a, b = comps[names[0]], comps[names[1]]
        if np.std(a) > 0 and np.std(b) > 0:
            title += f" (correlation {float(np.corrcoef(a, b)[0, 1]):+.2f})"
    ax.set_title(title, fontsize=10)
    ax.set_ylabel("gaze . forward")
    ax.set_xlabel("time (s)")
    ax.set_ylim(-1.05, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def saccade_metrics(result: SimResult) -> list[dict[str, Any]]:
    """Every saccade of a run (:func:`oculomotor.sim.metrics.saccade_table`)."""
    from oculomotor.sim.metrics import saccade_table

    return saccade_table(result)


def plot_main_sequence(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """The saccade main sequence of a set of runs (rows of :func:`saccade_metrics`): duration
    and peak speed against amplitude."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(FIG_WIDTH_IN, 3.4))
    amp = [r["amplitude_deg"] for r in rows]
    a1.plot(amp, [r["duration_s"] for r in rows], "o", color="#d62728", ms=4)
    a2.plot(amp, [r["peak_speed_deg_s"] for r in rows], "o", color="#1f77b4", ms=4)
    a1.set_xlabel("amplitude (deg)")
    a1.set_ylabel("duration (s)")
    a2.set_xlabel("amplitude (deg)")
    a2.set_ylabel("peak speed (deg/s)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.suptitle(f"saccade main sequence ({len(rows)} saccades)", fontsize=10)
    return _save(fig, path)
