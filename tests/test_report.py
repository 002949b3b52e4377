"""``oculomotor report``: the paper scenarios on two workers give a summary row, a figure of the
expected size and a recording each; a broken scenario is a row with its error."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import oculomotor
from oculomotor.cli import main
from oculomotor.models.trajectory import Accelerate, Piecewise
from oculomotor.viz.figures import figure_size_px

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", path
    return struct.unpack(">II", data[16:24])


def test_report_of_the_paper_scenarios(tmp_path, capsys, default_law_cache):
    out = tmp_path / "report"
    assert main(["report", str(PAPER), "--out", str(out), "--workers", "2",
                 "--cache", str(default_law_cache)]) == 0  # fmt: skip
    summary = (out / "README.md").read_text()
    scenarios = sorted(PAPER.glob("*.toml"))
    assert f"{len(scenarios)} of {len(scenarios)} scenarios passed" in summary
    for path in scenarios:
        sc = oculomotor.load_scenario(path)
        assert f"| {sc.name} | left |" in summary
        png = out / f"{path.stem}.png"
        accel = any(isinstance(t.azimuth, Accelerate | Piecewise) for t in sc.targets)
        assert png_size(png) == figure_size_px(len(sc.eyes), accel), png
        assert f"[png]({png.name})" in summary
        rrd = out / f"{path.stem}.rrd"
        assert rrd.stat().st_size > 1000 and f"[rrd]({rrd.name})" in summary
    assert not list(out.glob("*.partial"))


def test_a_broken_scenario_is_a_row_with_its_error(tmp_path, capsys):
    folder = tmp_path / "s"
    folder.mkdir()
    good = (PAPER / "accel-60.toml").read_text()
    (folder / "good.toml").write_text(good)
    (folder / "bad.toml").write_text(good.replace("duration_s = 2.25", "duration_s = -1"))
    assert main(["report", str(folder), "--out", str(tmp_path / "r"), "--workers", "1"]) == 2
    summary = (tmp_path / "r" / "README.md").read_text()
    assert "error:" in summary and "duration_s" in summary and "| accel-60 | left |" in summary


def test_forward_components_and_main_sequence(tmp_path):
    import math

    import numpy as np

    from oculomotor.models.head import Mount
    from oculomotor.viz.figures import (
        forward_components,
        plot_forward_backward,
        plot_main_sequence,
        saccade_metrics,
    )

    sc = oculomotor.load_scenario(ROOT / "scenarios" / "head" / "binocular-sinusoid.toml")
    res = oculomotor.simulate(sc, stream=None)
    lateral = {
        "left": Mount(rest_rad=(math.pi / 2, 0.0)),
        "right": Mount(rest_rad=(-math.pi / 2, 0.0)),
    }
    comps = forward_components(res, lateral)
    # a lateral eye looking along its rest direction has no forward component; turning its
    # pan towards the front (right eye: +pan) brings it to sin(|pan|)
    pan_r = res.eyes["right"].pan
    np.testing.assert_allclose(comps["right"], np.cos(res.eyes["right"].tilt) * np.sin(pan_r))
    forward = forward_components(res, {e.name: e.mount for e in sc.eyes})
    assert np.all(forward["left"] > 0.9)
    rows = saccade_metrics(res)
    assert len(rows) == sum(len(res.saccades(e)) for e in res.eyes)
    assert all(r["duration_s"] > 0 and r["peak_speed_deg_s"] > 0 for r in rows)
    for png, size in (
        (plot_forward_backward(res, {e.name: e.mount for e in sc.eyes}, tmp_path / "f.png"), None),
        (plot_main_sequence(rows, tmp_path / "m.png"), None),
    ):
        assert png_size(png)[0] == figure_size_px(1, False)[0], size


def test_the_main_sequence_of_the_saccade_scenarios(tmp_path, capsys, default_law_cache):
    """`report scenarios/saccades`: a main-sequence PNG over every saccade of the folder,
    beside (not over) the figure of the scenario that is itself called main-sequence."""
    import shutil

    folder = tmp_path / "s"
    folder.mkdir()
    for stem in ("main-sequence", "step-10deg", "step-40deg"):
        shutil.copy(ROOT / "scenarios" / "saccades" / f"{stem}.toml", folder)
    out = tmp_path / "report"
    assert main(["report", str(folder), "--out", str(out), "--workers", "2",
                 "--cache", str(default_law_cache)]) == 0  # fmt: skip
    summary = (out / "README.md").read_text()
    assert "Saccade main sequence over the 8 saccades" in summary
    # the fit's parameters, in the summary and printed
    fit = re.search(r"V = ([0-9.]+) deg/s, C = ([0-9.]+) deg", summary)
    assert fit is not None and float(fit.group(1)) > 0 and float(fit.group(2)) > 0
    assert f"main sequence: peak speed = V (1 - exp(-A / C)) with {fit.group(0)}" in (
        capsys.readouterr().out
    )
    ms = next(p for p in out.glob("*main-sequence.png") if p.name != "main-sequence.png")
    assert f"]({ms.name})" in summary
    w, h = png_size(ms)
    assert w > 600 and h > 200
    # the scenario's own run figure is still its figure (the two lines of a run)
    assert png_size(out / "main-sequence.png") == figure_size_px(1, False)
