"""The search belief drawn: snapshots over a run, a figure of them, and a rerun image layer.

Why: a belief scan's decisions are only as good as its belief (:mod:`oculomotor.automaton.
belief`), and a reader judges that by looking at it: where the mass is, where the eyes just
emptied it, how it grows back. :class:`BeliefSink` is a sink of the loop that copies the
belief every ``every_s`` seconds with each eye's head-frame gaze; :func:`belief_figure` draws
the copies side by side (azimuth x elevation, +azimuth to the left as in the head frame);
:func:`log_belief` sends them to a rerun recording as the image entity ``belief/image`` on the
``sim_time`` timeline, with each eye's gaze as points on top (``belief/gaze``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.automaton.belief import SearchBelief
from oculomotor.models.geometry import gaze
from oculomotor.models.head import Mount
from oculomotor.sim.parts import BaseSink, Tick
from oculomotor.viz.figures import DPI, FIG_WIDTH_IN, _pyplot, save_figure

__all__ = ["BeliefSink", "belief_figure", "log_belief", "plot_belief"]


@dataclass
class BeliefSink(BaseSink):
    """Copies of ``belief`` every ``every_s`` seconds of a run.

    ``times`` : (k,) s; ``images`` : (k, n_el, n_az) mass per cell (NaN outside the field of
    regard); ``gazes`` : per copy, each eye's head-frame (azimuth, elevation) in degrees;
    ``present`` : (k,) the probability that a target is present.
    """

    belief: SearchBelief
    mounts: tuple[Mount, ...]
    every_s: float = 1.0
    times: list[float] = field(default_factory=list)
    images: list[np.ndarray] = field(default_factory=list)
    gazes: list[list[tuple[float, float]]] = field(default_factory=list)
    present: list[float] = field(default_factory=list)

    def on_tick(self, tick: Tick) -> None:
        if self.times and tick.time_s < self.times[-1] + self.every_s - 1e-9:
            return
        self.times.append(tick.time_s)
        self.images.append(self.belief.image())
        self.present.append(self.belief.present())
        row = []
        for mount, eye in zip(self.mounts, tick.eyes, strict=True):
            g = gaze(mount, eye.state[0][0], eye.state[1][0])
            row.append((math.degrees(math.atan2(g[1], g[0])), math.degrees(math.asin(g[2]))))
        self.gazes.append(row)


def belief_figure(sink: BeliefSink, title: str = "", panels: int = 6, dpi: float = DPI) -> Any:
    """Up to ``panels`` of the sink's copies, evenly spread over the run, each the belief's
    mass per cell over the panel's largest (brighter: more likely) with each eye's gaze
    marked."""
    plt = _pyplot()
    k = len(sink.times)
    picks: list[int] = (
        [int(i) for i in np.unique(np.linspace(0, k - 1, min(panels, k)).round())] if k else []
    )
    cols = 3
    rows = max(1, math.ceil(len(picks) / cols))
    fig, axes = plt.subplots(
        rows, cols, figsize=(FIG_WIDTH_IN, 1.9 * rows + 0.5), dpi=dpi, layout="constrained"
    )
    axes = np.atleast_1d(axes).ravel()
    im = None
    for ax, i in zip(axes, picks, strict=False):
        # each panel on its own scale: once found, the target's cells hold all the mass and
        # would leave the search's panels black on a common one
        top = float(np.nanmax(sink.images[i])) or 1.0
        im = ax.imshow(sink.images[i] / top, origin="lower", extent=(-180, 180, -90, 90),
                       aspect="auto", cmap="magma", vmin=0.0, vmax=1.0)  # fmt: skip
        ax.invert_xaxis()  # +azimuth is left in the head frame: +180 (left) drawn on the left
        for j, (az, el) in enumerate(sink.gazes[i]):
            ax.plot(az, el, "o", ms=5, mfc="none", mew=1.5, color=("#41b6c4", "#a1dab4")[j % 2])
        ax.set_title(f"t = {sink.times[i]:.1f} s, present {sink.present[i]:.2f}", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("azimuth (deg, left +)", fontsize=6)
        ax.set_ylabel("elevation (deg)", fontsize=6)
    for ax in axes[len(picks) :]:
        ax.axis("off")
    if im is not None:
        fig.colorbar(im, ax=list(axes), shrink=0.8, label="mass per cell / the panel's largest")
    fig.suptitle(title or "Search belief over time (circles: each eye's gaze)", fontsize=9)
    return fig


def plot_belief(sink: BeliefSink, path: str | Path, title: str = "", dpi: float = DPI) -> Path:
    return save_figure(belief_figure(sink, title, dpi=dpi), path, dpi)


def log_belief(recording: Any, sink: BeliefSink) -> None:
    """The sink's copies as the rerun image ``belief/image`` (a colour map of the mass,
    north up, +azimuth left) and each eye's gaze as ``belief/gaze`` points in its pixels."""
    import rerun as rr
    from matplotlib import colormaps

    cmap = colormaps["magma"]
    top = max((float(np.nanmax(im)) for im in sink.images), default=1.0) or 1.0
    for t, im, gz in zip(sink.times, sink.images, sink.gazes, strict=True):
        recording.set_time("sim_time", duration=t)
        n_el, n_az = im.shape
        rgb = (cmap(np.nan_to_num(im[::-1, ::-1] / top))[..., :3] * 255).astype(np.uint8)
        recording.log("belief/image", rr.Image(rgb))
        px = [((180 - az) / 360 * n_az, (90 - el) / 180 * n_el) for az, el in gz]
        recording.log("belief/gaze", rr.Points2D(px, radii=1.0, colors=[(65, 182, 196)]))
