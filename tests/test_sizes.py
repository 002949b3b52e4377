"""Issue 27, class 8: sizes are bounded before any work starts, and the bound is named.

Each case is refused at once (exit 2, or a ConfigError from Python) with the option or key
and the bound in the message; the largest accepted sizes still are.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pytest

from oculomotor import load_scenario
from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.research.sweep import MAX_RUNS, Param, plan_sweep
from oculomotor.scenario.model import MAX_EYE_FRAMES, EyeSpec

ROOT = Path(__file__).resolve().parents[1]
ONE = ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml"
PLANT = (ROOT / "plants" / "ptu-d46-17.5-lab.toml").read_text()

CLI_CASES = {
    "run --cache ''": (["run", str(ONE), "--cache", ""], "--cache"),
    "sweep --repeat 10000000": (["sweep", str(ONE), "--repeat", "10000000"], "--repeat"),
    "sweep --repeat 100000 over 2 values": (
        ["sweep", str(ONE), "--repeat", "100000", "--param", "targets[0].range_m=2,3"],
        "--repeat",
    ),
    "sweep of 400 x 400 values": (
        [
            "sweep",
            str(ONE),
            "--param",
            "targets[0].range_m=" + ",".join(str(2 + i / 1000) for i in range(400)),
            "--param",
            "scenario.duration_s=" + ",".join(str(1 + i / 1000) for i in range(400)),
        ],
        "--param",
    ),
    "compile --max-n 1000": (["compile", str(ONE), "--max-n", "1000"], "--max-n"),
    "compile --max-n 6 without --max-regions": (["compile", str(ONE), "--max-n", "6"], "--max-n"),
}


@pytest.mark.parametrize("case", list(CLI_CASES), ids=list(CLI_CASES))
def test_a_size_beyond_its_bound_is_exit_2_before_any_work(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a value wrongly accepted leaves nothing in the checkout
    argv, option = CLI_CASES[case]
    t0 = time.monotonic()
    assert main([*argv, "--cache", str(tmp_path / "c")] if "--cache" not in argv else argv) == 2
    assert time.monotonic() - t0 < 20  # refused, not started
    err = capsys.readouterr().err
    assert option in err and "expected" in err, err
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").rglob("*.npz"))


def _fast_camera(tmp_path: Path, hz: float) -> Path:
    plant = tmp_path / "fast.toml"
    text = PLANT
    assert "frame_rate_hz" in text
    lines = [
        f"frame_rate_hz = {hz}" if line.strip().startswith("frame_rate_hz") else line
        for line in text.splitlines()
    ]
    plant.write_text("\n".join(lines) + "\n")
    sc = tmp_path / "s.toml"
    sc.write_text(
        ONE.read_text()
        .replace('plant = "ptu-d46-17.5-lab"', 'plant = "fast.toml"')
        .replace("duration_s = 8.0", "duration_s = 14400.0")
    )
    return sc


def test_a_10khz_camera_for_4_hours_is_refused_naming_the_bound(tmp_path, capsys):
    sc = _fast_camera(tmp_path, 10000.0)
    assert main(["check", str(sc)]) == 2
    err = capsys.readouterr().err
    assert "scenario.duration_s" in err and f"{MAX_EYE_FRAMES:,}" in err and "GB" in err, err
    with pytest.raises(ConfigError) as info:
        load_scenario(sc)
    assert info.value.key == "scenario.duration_s"


def test_eight_eyes_at_30_hz_for_4_hours_are_accepted():
    sc = load_scenario(ONE)
    eyes = tuple(EyeSpec(f"e{i}", position_m=(0.0, 0.05 * (i - 3.5), 0.0)) for i in range(8))
    big = dataclasses.replace(sc, eyes=eyes, duration_s=4 * 3600.0, expectations=())
    assert len(big.eyes) == 8
    with pytest.raises(ConfigError, match="eye-frames"):
        more = (EyeSpec("e8", position_m=(0.0, 0.3, 0.0)), EyeSpec("e9", position_m=(0.0, -0.3, 0)))
        dataclasses.replace(big, eyes=(*eyes, *more))  # 10 eyes: 4.3 M eye-frames


def test_the_run_bound_of_a_sweep_is_its_plan():
    with pytest.raises(ConfigError) as info:
        plan_sweep(ONE, [Param("targets[0].range_m", (2.0, 3.0))], repeat=MAX_RUNS // 2 + 1)
    assert info.value.key == "--repeat" and f"{MAX_RUNS:,}" in str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("\nn_max = 3", "\nn_max = 12", "saccade.n_max"),
        ("horizon = 2", "horizon = 6", "pursuit.horizon"),
    ],
)
@pytest.mark.parametrize("command", ["run", "compile"])
def test_a_behaviour_whose_explicit_laws_would_not_finish_is_refused(
    old, new, key, command, tmp_path, capsys
):
    # a behaviour file's own horizons, not only compile --max-n: an explicit build of 12
    # saccade horizons (or a pursuit tree 6 deep) would not end
    behavior = tmp_path / "deep.toml"
    text = (ROOT / "behaviors" / "paper.toml").read_text()
    assert old in text
    behavior.write_text(text.replace(old, new))
    sc = tmp_path / "s.toml"
    sc.write_text(ONE.read_text().replace('behavior = "paper"', 'behavior = "deep.toml"'))
    t0 = time.monotonic()
    assert main([command, str(sc), "--cache", str(tmp_path / "c")]) == 2
    assert time.monotonic() - t0 < 20
    err = capsys.readouterr().err
    assert key in err and "--backend online" in err, err
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").rglob("*.npz"))
