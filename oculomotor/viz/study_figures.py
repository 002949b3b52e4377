"""The behaviour studies' figures (``oculomotor study``), from their aggregated rows.

Why a module of their own: the studies (:mod:`oculomotor.research.studies`) sit above the
figures in the layers; the figures take plain rows, so they can be drawn again from a saved
table. What a reader needs to compare policies: one colour per policy in every panel (the
colours used to swap between panels), the spread of the runs (box plots over the runs, every
run drawn as a point on top), the runs in which the target was never detected drawn as such
(above the plot, counted: they used to be dropped), and every axis labelled with its unit.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.viz.figures import DPI, FIG_WIDTH_IN, _pyplot, save_figure

__all__ = ["POLICY_COLOURS", "acceleration_figure", "search_figure"]

POLICY_COLOURS = {
    "chameleon": "#238b45",
    "human": "#2171b5",
    "owl": "#d94801",
    "belief": "#e7298a",
}
_OTHER = ("#6a51a3", "#969696", "#8c6d31")


def _colour(policy: str, k: int) -> str:
    return POLICY_COLOURS.get(policy, _OTHER[k % len(_OTHER)])


def _boxes(ax: Any, groups: Sequence[Sequence[float]], colours: Sequence[str]) -> None:
    """A box per group (median, quartiles, whiskers at 1.5 IQR) with its runs as points."""
    x = np.arange(len(groups))
    filled = [list(g) if len(g) else [np.nan] for g in groups]
    box = ax.boxplot(filled, positions=x, widths=0.5, patch_artist=True, showfliers=False)
    for patch, c in zip(box["boxes"], colours, strict=True):
        patch.set_facecolor(c)
        patch.set_alpha(0.35)
        patch.set_edgecolor(c)
    for med in box["medians"]:
        med.set_color("k")
    rng = np.random.default_rng(0)  # a fixed jitter: the figure is the same every time
    for i, (g, c) in enumerate(zip(groups, colours, strict=True)):
        jitter = rng.uniform(-0.12, 0.12, len(g))
        ax.plot(i + jitter, g, "o", color=c, ms=3.5, alpha=0.8)


def search_figure(table: Sequence[dict[str, Any]], dpi: float = DPI) -> Any:
    """Study (a): per policy, time to detection (box plot over the directions, the runs that
    never detected the target counted above), the field of regard covered per second and the
    binocular overlap while scanning (box plots over the runs); a row of the three per head
    when the table has several. ``table``: the study's rows with their per-run lists
    (``_latencies``, ``_coverage``, ``_overlap``)."""
    plt = _pyplot()
    heads: list[Any] = []
    for r in table:
        if r.get("head") not in heads:
            heads.append(r.get("head"))
    fig, axes = plt.subplots(
        len(heads), 3, figsize=(FIG_WIDTH_IN, 0.4 + 2.6 * len(heads)), dpi=dpi,
        layout="constrained", squeeze=False,
    )  # fmt: skip
    order = list(dict.fromkeys(str(r["policy"]) for r in table))
    for row, head in zip(axes, heads, strict=True):
        rows = [r for r in table if r.get("head") == head]
        _search_row(
            row, rows, [_colour(str(r["policy"]), order.index(str(r["policy"]))) for r in rows]
        )
        if len(heads) > 1:
            row[0].annotate(
                f"{head} head", (0, 0.5), xytext=(-row[0].yaxis.labelpad - 26, 0),
                xycoords="axes fraction", textcoords="offset points", rotation=90,
                ha="right", va="center", fontsize=8, fontweight="bold",
            )  # fmt: skip
    fig.suptitle("Scanning policies on one search task (random target directions)", fontsize=9)
    return fig


def _search_row(axes: Sequence[Any], table: Sequence[dict[str, Any]], colours: list[str]) -> None:
    """One head's three panels (see :func:`search_figure`)."""
    names = [str(r["policy"]) for r in table]
    x = np.arange(len(names))
    ax = axes[0]
    lat = [list(r.get("_latencies", [])) for r in table]
    _boxes(ax, lat, colours)
    top = max([v for g in lat for v in g] + [1.0])
    for i, r in enumerate(table):
        missed = int(r.get("runs", 0)) - int(r.get("found", 0))
        if missed:
            ax.plot(i, top * 1.12, "x", color=colours[i], ms=7, mew=1.8)
            ax.annotate(f"{missed} never", (i, top * 1.12), xytext=(6, -3),
                        textcoords="offset points", fontsize=7)  # fmt: skip
    ax.axhline(top * 1.06, color="#bbbbbb", lw=0.8)
    ax.set_ylim(0, top * 1.25)
    ax.set_ylabel("time to detection (s)", fontsize=8)
    ax.set_title("detection (×: never)", fontsize=8)
    for ax, key, label, title in (
        (axes[1], "_coverage", "covered per second (fraction/s)", "coverage"),
        (axes[2], "_overlap", "overlap, scanning (fraction)", "binocular overlap"),
    ):
        _boxes(ax, [list(r.get(key, [])) for r in table], colours)
        ax.set_ylabel(label, fontsize=8)
        ax.set_title(title, fontsize=8)
        ax.set_ylim(bottom=0)
    for ax in axes:
        ax.set_xticks(x, names)
        ax.tick_params(axis="x", labelsize=6)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(alpha=0.3, axis="y")


def acceleration_figure(table: Sequence[dict[str, Any]], dpi: float = DPI) -> Any:
    """Study (b): the largest constant acceleration tracked, against the pursuit law's
    ``v_max``, a line per unit acceleration bound (the same colour in both panels; no point
    where the laws cannot be built)."""
    plt = _pyplot()
    fig, axes = plt.subplots(
        1, 2, figsize=(FIG_WIDTH_IN, 3.0), dpi=dpi, sharey=True, layout="constrained"
    )
    units = sorted({r["unit_accel_deg_s2"] for r in table})
    cmap = plt.get_cmap("viridis")
    for ax, key, title in (
        (axes[0], "pursuit_alone_max_deg_s2", "by pursuit alone"),
        (axes[1], "not_lost_max_deg_s2", "not lost (saccades allowed)"),
    ):
        for k, u in enumerate(units):
            mine = [r for r in table if r["unit_accel_deg_s2"] == u]
            xs = [r["v_max_deg_s2"] for r in mine]
            ys = [np.nan if r[key] is None else r[key] for r in mine]
            colour = cmap(0.15 + 0.7 * k / max(len(units) - 1, 1))
            label = f"unit bound {u:g} deg/s²" if ax is axes[0] else None
            ax.plot(xs, ys, marker="o", color=colour, label=label)
        ax.set_xlabel("pursuit v_max (deg/s²)", fontsize=8)
        ax.set_title(title, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[0].set_ylabel("largest acceleration tracked (deg/s²)", fontsize=8)
    fig.legend(loc="outside lower center", ncol=len(units), fontsize=7, frameon=False)
    fig.suptitle(
        "Largest constant target acceleration tracked (no point: the laws cannot be built)",
        fontsize=9,
    )
    return fig


def plot_search(table: Sequence[dict[str, Any]], path: str | Path, dpi: float = DPI) -> Path:
    return save_figure(search_figure(table, dpi), path, dpi)


def plot_acceleration(table: Sequence[dict[str, Any]], path: str | Path, dpi: float = DPI) -> Path:
    return save_figure(acceleration_figure(table, dpi), path, dpi)
