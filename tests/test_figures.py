"""Figures fit for a paper: every shipped scenario's run figure and the study figures drawn
without overlapping text, at the size and DPI asked, in the format the suffix names; the
acceleration panel from the target's profile (accel-100: a step at 0.25 s); the main sequence
without refused saccades, with its fit in the legend."""

from __future__ import annotations

import dataclasses
import struct
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

import oculomotor
from oculomotor.cli import main
from oculomotor.viz.figures import (
    figure_size_px,
    main_sequence_figure,
    main_sequence_fit,
    plot_run,
    run_figure,
    saccade_metrics,
    text_overlaps,
)
from oculomotor.viz.study_figures import acceleration_figure, search_figure

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p for p in (ROOT / "scenarios").rglob("*.toml") if b"[scenario]" in p.read_bytes())
SHORT_S = 2.0  # every scenario's first seconds: its layout, not its whole run


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_scenario_figure_has_no_overlapping_text(path):
    sc = oculomotor.load_scenario(path)
    sc = dataclasses.replace(sc, duration_s=min(sc.duration_s, SHORT_S))
    res = oculomotor.simulate(sc, stream=None)
    fig = run_figure(res, sc, dpi=60)  # the layout is in inches: a low DPI draws it faster
    assert text_overlaps(fig) == []
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert all(labels), labels  # every strip and plot is labelled
    if len(sc.eyes) >= 2:
        assert "coordination" in labels
    legend = {t.get_text() for t in fig.legends[0].get_texts()}
    occurring = {oculomotor.Mode(int(m)).label for tr in res.eyes.values() for m in tr.mode}
    modes = {m.label for m in oculomotor.Mode}
    assert legend & modes == occurring  # only the modes that occur
    plt.close(fig)


def test_the_overlap_check_finds_overlapping_text():
    fig, ax = plt.subplots()
    ax.set_title("a title over a label")
    ax.text(0.5, 1.01, "in the way", transform=ax.transAxes, ha="center")
    assert text_overlaps(fig)
    plt.close(fig)


@pytest.fixture(scope="module")
def accel100():
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "accel-100.toml")
    return sc, oculomotor.simulate(sc, stream=None)


def test_the_acceleration_panel_is_the_profile_a_step_at_025_s(accel100):
    sc, res = accel100
    fig = run_figure(res, sc)
    (panel,) = [ax for ax in fig.axes if ax.get_gid() == "target-acceleration"]
    x, y = panel.lines[0].get_data()
    x, y = np.asarray(x), np.asarray(y)
    assert np.all(y[x < 0.25 - 1e-3] == 0.0)
    assert np.all(y[x >= 0.25] == pytest.approx(100.0))  # to the end, not halved there
    assert x[-1] >= res.t[-1]


@pytest.mark.parametrize("suffix,dpi", [(".png", 150), (".png", 300), (".pdf", 150), (".svg", 72)])
def test_the_figure_is_written_by_suffix_at_the_dpi_asked(tmp_path, accel100, suffix, dpi):
    sc, res = accel100
    out = plot_run(res, tmp_path / f"f{suffix}", scenario=sc, dpi=dpi)
    head = out.read_bytes()[:64]
    if suffix == ".png":
        assert png_size(out) == figure_size_px(1, True, dpi)
    elif suffix == ".pdf":
        assert head.startswith(b"%PDF")
    else:
        assert b"<?xml" in head or b"<svg" in head


def test_cli_figure_and_its_png_alias(tmp_path, capsys):
    path = ROOT / "scenarios" / "paper" / "accel-60.toml"
    for option, name in (("--figure", "a.svg"), ("--png", "b.png")):
        assert main(["run", str(path), "--json", option, str(tmp_path / name), "--dpi", "100"]) == 0
    assert png_size(tmp_path / "b.png") == figure_size_px(1, True, 100)
    assert (tmp_path / "a.svg").read_bytes()[:5] in (b"<?xml", b"<svg ")
    assert main(["run", str(path), "--figure", str(tmp_path / "c.jpg")]) == 2
    assert "--figure" in capsys.readouterr().err


def test_the_main_sequence_leaves_out_refused_saccades_and_shows_its_fit():
    rows = []
    for stem in ("step-5deg", "step-20deg", "step-40deg", "step-80deg"):
        sc = oculomotor.load_scenario(ROOT / "scenarios" / "saccades" / f"{stem}.toml")
        rows += saccade_metrics(oculomotor.simulate(sc, stream=None))
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "accel-400.toml")
    refused = oculomotor.simulate(sc, stream=None)
    assert refused.refused_saccades("left") and saccade_metrics(refused) == []
    assert all(r["duration_s"] > 0 and r["amplitude_deg"] > 0.5 for r in rows)
    v, c = main_sequence_fit(rows)
    assert v is not None and c is not None and v > 0 and c > 0
    fig = main_sequence_figure(rows)
    texts = [
        t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()
    ]
    assert any(f"V = {v:.0f} deg/s" in t and f"C = {c:.1f} deg" in t for t in texts)
    scenarios = {t.get_text() for t in fig.legends[0].get_texts()}
    assert scenarios == {r["scenario"] for r in rows}  # one marker per scenario
    markers = {line.get_marker() for line in fig.axes[0].lines}
    assert len(markers) == len(scenarios)
    assert text_overlaps(fig) == []


def test_study_figures_share_colours_show_spread_and_undetected_runs():
    table = [
        {"policy": "chameleon", "runs": 4, "found": 4, "_latencies": [1.0, 2.0, 2.5, 3.0],
         "_coverage": [0.2, 0.3, 0.25, 0.3], "_overlap": [0.1, 0.2, 0.1, 0.15]},
        {"policy": "human", "runs": 4, "found": 2, "_latencies": [4.0, 6.0],
         "_coverage": [0.1, 0.15, 0.1, 0.12], "_overlap": [0.5, 0.6, 0.55, 0.5]},
    ]  # fmt: skip
    fig = search_figure(table)
    assert text_overlaps(fig) == []
    for ax in fig.axes:
        assert "(" in ax.get_ylabel(), ax.get_ylabel()  # a unit
        colours = [p.get_facecolor()[:3] for p in ax.patches]
        assert colours == [p.get_facecolor()[:3] for p in fig.axes[0].patches]
    never = [t.get_text() for t in fig.axes[0].texts]
    assert never == ["2 never"]  # the human's two undetected runs, counted
    acc = [{"v_max_deg_s2": v, "unit_accel_deg_s2": u, "pursuit_alone_max_deg_s2": v * 2,
            "not_lost_max_deg_s2": None if v > 30 else v * 3}
           for v in (10.0, 30.0, 45.0) for u in (103.0, 200.0)]  # fmt: skip
    fig = acceleration_figure(acc)
    assert text_overlaps(fig) == []
    assert all(ax.get_xlabel().endswith("(deg/s²)") for ax in fig.axes)


def test_the_search_figure_of_two_heads_and_four_policies_has_no_overlapping_text():
    """The study as shipped: eight rows (two heads, four policies), slanted labels, runs never
    detected on two of them: the detection panel's title once ran into the next panel's axis
    label."""
    rng = np.random.default_rng(0)
    table = [
        {"head": head, "policy": policy, "runs": 48, "found": found,
         "_latencies": list(rng.uniform(0.5, 12.0, found)),
         "_coverage": list(rng.uniform(0.05, 0.25, 48)), "_overlap": list(rng.uniform(0, 1, 48))}
        for head in ("paper", "chameleon")
        for policy, found in (("chameleon", 48), ("human", 29), ("owl", 48), ("belief", 48))
    ]  # fmt: skip
    fig = search_figure(table)
    assert text_overlaps(fig) == []
