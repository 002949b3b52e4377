"""Paper-style figures (matplotlib, Agg backend: no display needed).

As in the paper's Figs. 4 and 5: target (dashed) and camera (solid) angle against time, with
saccades drawn thick and each saccade onset marked by a triangle below or above the line; a
labelled strip of each eye's modes under its plot, a coordination strip for a head, and (for a
target that accelerates) the target's acceleration above, read from its profile, never
differentiated from sampled positions (a double ``np.gradient`` turned the 0.25 s step of
``accel-100`` into a ramp from 0.17 s).

Why the layout is built this way: one legend for the whole figure, outside the plots, listing
only what occurs (modes, regions, refused saccades), so no legend covers a trace; constrained
layout, so labels and titles never overlap (``tests/test_figures.py`` checks every shipped
scenario's figure with :func:`text_overlaps`); the size in pixels is the size in inches times
the DPI (no tight bounding box), so ``--dpi`` gives the size asked. The file's suffix picks the
format (PNG, PDF or SVG: :data:`oculomotor.outputs.FIGURE_SUFFIXES`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from oculomotor.automaton.chart import Mode, Region
from oculomotor.models.geometry import forward_component_array
from oculomotor.sim.result import SimResult

if TYPE_CHECKING:
    from oculomotor.scenario.model import Scenario

__all__ = [
    "DPI",
    "MODE_COLOURS",
    "REGION_COLOURS",
    "figure_size_px",
    "forward_components",
    "main_sequence_figure",
    "main_sequence_fit",
    "plot_forward_backward",
    "plot_main_sequence",
    "plot_run",
    "run_figure",
    "saccade_metrics",
    "save_figure",
    "target_acceleration",
    "text_overlaps",
]

MODE_COLOURS = {
    Mode.SCAN: "#999999",
    Mode.SMOOTH_PURSUIT: "#1f77b4",
    Mode.SACCADE: "#d62728",
    Mode.REACQUIRE: "#ff7f0e",
}
REGION_COLOURS = {Region.INDEPENDENT: "#c7e9c0", Region.SYNCHRONOUS: "#238b45"}
SACCADE_COLOUR = MODE_COLOURS[Mode.SACCADE]

ACCELERATING = ("accelerate", "piecewise")  # the profiles whose figure shows the acceleration
FIG_WIDTH_IN = 7.0  # a two-column paper's full width
DPI = 150.0
# heights (inches) of the figure's rows
EYE_IN, STRIP_IN, ACCEL_IN, FRAME_IN = 2.0, 0.32, 1.2, 1.1


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | Path, dpi: float = DPI) -> Path:
    """Write ``fig`` at ``dpi`` (its size in pixels is its size in inches times ``dpi``; the
    format from the suffix) and close it. The folder must exist (the one output rule,
    :mod:`oculomotor.outputs`)."""
    plt = _pyplot()
    out = Path(path)
    try:
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def _height_in(n_eyes: int, target_accel: bool, head: bool = False) -> float:
    strips = n_eyes + (1 if head else 0)
    return FRAME_IN + n_eyes * EYE_IN + strips * STRIP_IN + (ACCEL_IN if target_accel else 0.0)


def figure_size_px(
    n_eyes: int, target_accel: bool, dpi: float = DPI, head: bool = False
) -> tuple[int, int]:
    """The pixel size of :func:`plot_run`'s raster figure (width, height)."""
    return round(FIG_WIDTH_IN * dpi), round(_height_in(n_eyes, target_accel, head) * dpi)


def target_acceleration(scenario: Scenario, t: np.ndarray) -> np.ndarray | None:
    """The primary target's azimuth acceleration (deg/s^2) at times ``t``, from its profile
    (exact, right-continuous at a switch); None for a target whose profile is not one of
    :data:`ACCELERATING` (the paper's Fig. 5 shows the acceleration of those only) or that
    never accelerates."""
    profile = scenario.targets[0].azimuth
    if getattr(profile, "kind", None) not in ACCELERATING:
        return None
    _, _, acc = profile.sample(t)
    acc = np.degrees(np.asarray(acc, dtype=float))
    return acc if np.any(acc != 0.0) else None


def _strip(ax: Any, t: np.ndarray, values: np.ndarray, colours: Sequence[str], label: str) -> None:
    """Per-tick categories (0..len(colours)-1; -1 none) as a coloured strip, labelled."""
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap(list(colours)).with_extremes(bad="white")
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    data = np.ma.masked_less(values.astype(float)[None, :], 0)
    ax.imshow(
        data,
        aspect="auto",
        cmap=cmap,
        vmin=-0.5,
        vmax=len(colours) - 0.5,
        extent=(t[0], t[-1] + dt, 0, 1),
        interpolation="nearest",
    )
    ax.set_yticks([])
    ax.set_ylim(0, 1)
    ax.set_ylabel(label, rotation=0, ha="right", va="center", fontsize=8)


def _saccade_mask(mode: np.ndarray) -> np.ndarray:
    """The ticks drawn thick: those in the saccade mode and the one after each stretch (the
    move a one-tick saccade makes is from its tick to the next, so it shows as a segment)."""
    sacc = mode == Mode.SACCADE.value
    after = np.r_[False, sacc[:-1]] if sacc.size else sacc
    return sacc | after


def _first_seen(result: SimResult) -> int:
    """The first tick on which any eye sees the target (the end: never)."""
    seen = np.zeros(len(result.t), dtype=bool)
    for tr in result.eyes.values():
        seen |= tr.visible
    hits = np.flatnonzero(seen)
    return int(hits[0]) if hits.size else len(result.t)


def _eye_panel(ax: Any, result: SimResult, name: str, axis: str, appear: int) -> set[str]:
    """One eye's angle plot; returns the legend entries it drew (beyond target and camera)."""
    t = result.t
    tr = result.eyes[name]
    cam = np.degrees(getattr(tr, axis))
    tgt = np.degrees(getattr(tr, f"target_{axis}"))
    shown = np.where(np.arange(len(t)) >= appear, tgt, np.nan)
    ax.plot(t, shown, "k--", lw=1.1)
    ax.plot(t, cam, color="#1f77b4", lw=1.2)
    ax.plot(t, np.where(_saccade_mask(tr.mode), cam, np.nan), color=SACCADE_COLOUR, lw=2.8)
    drawn = set()
    if appear > 0:
        ax.axvspan(t[0], t[min(appear, len(t) - 1)], color="#eeeeee", lw=0)
        drawn.add("unseen")
    seen = tgt[appear:] if appear < len(t) else cam
    span = max(float(np.ptp(np.r_[cam, seen])), 1.0)
    for onset in result.saccades(name):
        i = min(onset.tick, len(t) - 1)
        below = tgt[i] >= cam[i]
        y = cam[i] - 0.07 * span if below else cam[i] + 0.07 * span
        ax.plot(t[i], y, "^" if below else "v", color=SACCADE_COLOUR, ms=6)
    for refused in result.refused_saccades(name):
        i = min(refused.tick, len(t) - 1)
        ax.plot(t[i], cam[i], "x", color="k", ms=7, mew=1.6)
        drawn.add("refused")
    ax.set_ylabel(f"{name}: {axis} (deg)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8)
    return drawn


def _legend(fig: Any, result: SimResult, extras: set[str], head: bool) -> None:
    """One legend for the figure, above the plots: line styles, then only the modes (and
    coordination regions) that occur."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles: list[Any] = [
        Line2D([], [], color="k", ls="--", lw=1.1, label="target"),
        Line2D([], [], color="#1f77b4", lw=1.2, label="camera"),
    ]
    if any(result.saccades(name) for name in result.eyes) or any(
        np.any(tr.mode == Mode.SACCADE.value) for tr in result.eyes.values()
    ):
        handles.append(
            Line2D([], [], color=SACCADE_COLOUR, lw=2.8, marker="^", ms=6, label="saccade, onset")
        )
    if "refused" in extras:
        handles.append(
            Line2D([], [], color="k", ls="", marker="x", ms=7, mew=1.6, label="refused saccade")
        )
    if "unseen" in extras:
        handles.append(Patch(color="#eeeeee", label="target not yet seen"))
    occurring = set()
    for tr in result.eyes.values():
        occurring |= {int(m) for m in np.unique(tr.mode)}
    handles += [Patch(color=MODE_COLOURS[m], label=m.label) for m in Mode if m.value in occurring]
    if head and result.coordination is not None:
        regions = {int(r) for r in np.unique(result.coordination)}
        handles += [
            Patch(color=REGION_COLOURS[r], label=r.label) for r in Region if r.value in regions
        ]
    ncol = min(len(handles), 5)
    fig.legend(handles=handles, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)


def run_figure(
    result: SimResult, scenario: Scenario | None = None, *, axis: str = "pan", dpi: float = DPI
) -> Any:
    """The figure of one run (a matplotlib Figure, not saved): per eye its angle plot and
    mode strip; a coordination strip for a head; with ``scenario`` and a target that
    accelerates, the target's acceleration from its profile above."""
    plt = _pyplot()
    if axis not in ("pan", "tilt"):
        raise ValueError(f"axis must be 'pan' or 'tilt', got {axis!r}")
    eyes = list(result.eyes)
    t = result.t
    acc = target_acceleration(scenario, t) if scenario is not None else None
    head = (
        len(eyes) >= 2
        and result.coordination is not None
        and bool(np.any(result.coordination >= 0))
    )
    rows: list[tuple[str, Any, float]] = []
    if acc is not None:
        rows.append(("accel", None, ACCEL_IN))
    for name in eyes:
        rows += [("eye", name, EYE_IN), ("mode", name, STRIP_IN)]
    if head:
        rows.append(("coord", None, STRIP_IN))
    fig = plt.figure(
        figsize=(FIG_WIDTH_IN, _height_in(len(eyes), acc is not None, head)),
        dpi=dpi,
        layout="constrained",
    )
    axes = fig.subplots(
        len(rows), 1, sharex=True, gridspec_kw={"height_ratios": [r[2] for r in rows]}
    )
    axes = np.atleast_1d(axes)
    appear = _first_seen(result)
    extras: set[str] = set()
    for ax, (kind, name, _) in zip(axes, rows, strict=True):
        if kind == "accel":
            fine, fine_acc = _fine_acceleration(scenario, t, result.period_s)
            ax.plot(fine, fine_acc, color="#444444", lw=1.2)
            ax.set_ylabel("target accel.\n(deg/s²)", fontsize=9)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=8)
            ax.set_gid("target-acceleration")
        elif kind == "eye":
            extras |= _eye_panel(ax, result, name, axis, appear)
        elif kind == "mode":
            colours = [MODE_COLOURS[m] for m in Mode]
            _strip(ax, t, result.eyes[name].mode, colours, f"{name}: mode")
        else:
            coord = np.asarray(result.coordination)
            _strip(ax, t, coord, [REGION_COLOURS[r] for r in Region], "coordination")
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("time (s)", fontsize=9)
    axes[-1].tick_params(labelsize=8)
    axes[-1].set_xlim(t[0], t[-1] + (result.period_s if len(t) else 0.0))
    _legend(fig, result, extras, head)
    axes[0].set_title(f"{result.scenario}", fontsize=10)
    return fig


def _fine_acceleration(
    scenario: Any, t: np.ndarray, period_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The target's acceleration (deg/s^2) on a grid 20 times finer than the ticks, to the
    end of the last tick: a switch shows where the profile has it, not at the next tick."""
    end = float(t[-1]) + period_s if len(t) else period_s
    n = max(2, 20 * len(t) + 1)
    fine = np.linspace(float(t[0]) if len(t) else 0.0, end, n)
    acc = target_acceleration(scenario, fine)
    return fine, acc if acc is not None else np.zeros_like(fine)


def plot_run(
    result: SimResult,
    path: str | Path,
    *,
    scenario: Scenario | None = None,
    axis: str = "pan",
    dpi: float = DPI,
) -> Path:
    """Write :func:`run_figure` to ``path`` (PNG, PDF or SVG by its suffix) at ``dpi``."""
    return save_figure(run_figure(result, scenario, axis=axis, dpi=dpi), path, dpi)


def forward_components(result: SimResult, mounts: dict[str, Any]) -> dict[str, np.ndarray]:
    """Each eye's forward/backward component per tick: the projection of its gaze on the
    head's forward axis (+1 forward, -1 backward). ``mounts``: eye name -> Mount."""
    out = {}
    for name, tr in result.eyes.items():
        out[name] = forward_component_array(mounts[name], tr.pan, tr.tilt)
    return out


def plot_forward_backward(
    result: SimResult, mounts: dict[str, Any], path: str | Path, dpi: float = DPI
) -> Path:
    """Both eyes' forward/backward components against time, with their Pearson correlation
    (the chameleon's negative correlation shows as a value below zero)."""
    plt = _pyplot()
    comps = forward_components(result, mounts)
    names = list(comps)
    fig, ax = plt.subplots(figsize=(FIG_WIDTH_IN, 2.8), dpi=dpi, layout="constrained")
    for name in names:
        ax.plot(result.t, comps[name], lw=1.3, label=name)
    title = f"{result.scenario}: forward/backward components"
    if len(names) >= 2:
        a, b = comps[names[0]], comps[names[1]]
        if np.std(a) > 0 and np.std(b) > 0:
            title += f" (correlation {float(np.corrcoef(a, b)[0, 1]):+.2f})"
    ax.set_title(title, fontsize=10)
    ax.set_ylabel("gaze · forward axis (1)", fontsize=9)
    ax.set_xlabel("time (s)", fontsize=9)
    ax.set_ylim(-1.05, 1.05)
    ax.grid(alpha=0.3)
    fig.legend(loc="outside right upper", fontsize=8, frameon=False)
    return save_figure(fig, path, dpi)


def saccade_metrics(result: SimResult) -> list[dict[str, Any]]:
    """Every finished saccade of a run (:func:`oculomotor.sim.metrics.finished_saccade_table`:
    none refused at onset, none cut by the end of the run), each row with its scenario."""
    from oculomotor.sim.metrics import finished_saccade_table

    return [{"scenario": result.scenario, **r} for r in finished_saccade_table(result)]


def main_sequence_fit(rows: Sequence[dict[str, Any]]) -> tuple[float | None, float | None]:
    """``V`` (deg/s) and ``C`` (deg) of ``peak = V (1 - exp(-A / C))`` over ``rows``
    (:func:`oculomotor.sim.metrics.fit_peak_speed`; None, None when it cannot be fitted)."""
    from oculomotor.sim.metrics import fit_peak_speed

    amp = np.array([r["amplitude_deg"] for r in rows], dtype=float)
    peak = np.array([r["peak_speed_deg_s"] for r in rows], dtype=float)
    return fit_peak_speed(amp, peak)


_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "*", "h", "p")


def main_sequence_figure(rows: Sequence[dict[str, Any]], dpi: float = DPI) -> Any:
    """The saccade main sequence of a set of runs (rows of :func:`saccade_metrics`): duration
    and peak speed against amplitude, one marker and colour per scenario, and the fitted
    ``V (1 - exp(-A / C))`` with its parameters in the legend."""
    from oculomotor.sim.metrics import peak_speed_model

    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(FIG_WIDTH_IN, 3.4), dpi=dpi, layout="constrained")
    names = list(dict.fromkeys(str(r.get("scenario", "")) for r in rows))
    colours = plt.get_cmap("tab10")
    handles = []
    for k, name in enumerate(names):
        mine = [r for r in rows if str(r.get("scenario", "")) == name]
        amp = [r["amplitude_deg"] for r in mine]
        style = {"ls": "", "marker": _MARKERS[k % len(_MARKERS)], "ms": 5, "alpha": 0.85}
        style["color"] = colours(k % 10)
        handles += a1.plot(amp, [r["duration_s"] * 1e3 for r in mine], **style, label=name or "run")
        a2.plot(amp, [r["peak_speed_deg_s"] for r in mine], **style)
    v, c = main_sequence_fit(rows)
    if v is not None and c is not None:
        top = max(r["amplitude_deg"] for r in rows)
        a = np.linspace(0.0, top * 1.05, 200)
        a2.plot(a, peak_speed_model(a, v, c), "k-", lw=1.2,
                label=f"V(1 − exp(−A/C)): V = {v:.0f} deg/s, C = {c:.1f} deg")  # fmt: skip
        a2.legend(loc="upper left", fontsize=7, frameon=False)
    a1.set_xlabel("amplitude (deg)", fontsize=9)
    a1.set_ylabel("duration (ms)", fontsize=9)
    a2.set_xlabel("amplitude (deg)", fontsize=9)
    a2.set_ylabel("peak speed (deg/s)", fontsize=9)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=min(len(names), 4),
        fontsize=7,
        frameon=False,
    )
    fig.suptitle(f"saccade main sequence ({len(rows)} saccades)", fontsize=10)
    return fig


def plot_main_sequence(rows: Sequence[dict[str, Any]], path: str | Path, dpi: float = DPI) -> Path:
    """Write :func:`main_sequence_figure` to ``path``."""
    return save_figure(main_sequence_figure(rows, dpi), path, dpi)


def text_overlaps(fig: Any) -> list[tuple[str, str]]:
    """The pairs of drawn texts of ``fig`` (titles, axis labels, the tick labels in view,
    legend entries, free texts) whose boxes overlap by more than a pixel, by their window
    extents after a draw; a figure fit to print has none."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in _drawn_texts(fig)]
    boxes = [(s, b) for s, b in boxes if b.width > 0 and b.height > 0]
    out = []
    for i, (sa, ba) in enumerate(boxes):
        for sb, bb in boxes[i + 1 :]:
            if _area(ba, bb) > 1.0:
                out.append((sa, sb))
    return out


def _drawn_texts(fig: Any) -> list[Any]:
    """Every visible, non-empty text ``fig`` draws, each once."""
    texts: list[Any] = [*fig.texts]
    if getattr(fig, "_suptitle", None) is not None:
        texts.append(fig._suptitle)
    for legend in fig.legends:
        texts += [*legend.get_texts(), legend.get_title()]
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        texts += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        texts += ax.texts
        if ax.get_legend() is not None:
            texts += ax.get_legend().get_texts()
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks():
                if lo - 1e-9 * (hi - lo) <= tick.get_loc() <= hi + 1e-9 * (hi - lo):
                    texts += [tick.label1, tick.label2]
    seen: set[int] = set()
    out = []
    for t in texts:
        if id(t) in seen or not t.get_visible() or not t.get_text().strip():
            continue
        seen.add(id(t))
        out.append(t)
    return out


def _area(a: Any, b: Any) -> float:
    """The area (px^2) two boxes share."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0.0) * max(h, 0.0)
