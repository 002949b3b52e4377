"""The Python API checks what a file checks: the same rules live in the objects both build.

Each case builds a scenario (or one of its parts) from Python with one bad value and expects a
ConfigError naming the key a file would use; the file path is covered by test_bad_files.py.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from oculomotor.automaton.config import FixationCycle, RangeCover

import oculomotor
from oculomotor.errors import ConfigError
from oculomotor.models.head import CameraSpec, Mount
from oculomotor.scenario.model import Check, EyeSpec, Expectation, StartMode

ROOT = Path(__file__).resolve().parents[1]
SC = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml")
NAN, INF = math.nan, math.inf


def replace(obj, **kw):
    return dataclasses.replace(obj, **kw)


CASES = {
    "noise nan": (
        lambda: replace(SC, camera=replace(SC.camera, noise_rad=NAN)),
        "camera.noise_deg",
    ),
    "noise < 0": (
        lambda: replace(SC, camera=replace(SC.camera, noise_rad=-0.1)),
        "camera.noise_deg",
    ),
    "noise inf": (
        lambda: replace(SC, camera=replace(SC.camera, noise_rad=INF)),
        "camera.noise_deg",
    ),
    "seed -1": (lambda: replace(SC, seed=-1), "scenario.seed"),
    "seed 1.5": (lambda: replace(SC, seed=1.5), "scenario.seed"),
    "seed bool": (lambda: replace(SC, seed=True), "scenario.seed"),
    "no ticks": (lambda: replace(SC, duration_s=0.01), "scenario.duration_s"),
    "one tick": (lambda: replace(SC, duration_s=0.04), "scenario.duration_s"),
    "duration 0": (lambda: replace(SC, duration_s=0.0), "scenario.duration_s"),
    "duration huge": (lambda: replace(SC, duration_s=1e300), "scenario.duration_s"),
    "duration nan": (lambda: replace(SC, duration_s=NAN), "scenario.duration_s"),
    "pan nan": (lambda: replace(SC, eyes=(replace(SC.eyes[0], pan_rad=NAN),)), "pan_deg"),
    "pan out of range": (
        lambda: replace(SC, eyes=(replace(SC.eyes[0], pan_rad=math.radians(170)),)),
        "head.eyes[0].pan_deg",
    ),
    "position nan": (
        lambda: replace(SC, eyes=(replace(SC.eyes[0], position_m=(0.0, NAN, 0.0)),)),
        "position_m[1]",  # the element, as a file names it
    ),
    "rest straight up": (
        lambda: replace(SC, eyes=(replace(SC.eyes[0], rest_rad=(0.0, math.pi / 2)),)),
        "rest_deg",
    ),
    "two eyes one name": (lambda: replace(SC, eyes=(SC.eyes[0], SC.eyes[0])), "head.eyes[1].name"),
    "start not a mode": (lambda: replace(SC.eyes[0], start="scan"), "start"),
    "frame rate inf": (
        lambda: CameraSpec(frame_rate_hz=INF, width_px=640, height_px=480, fov_h_rad=0.8),
        "camera.frame_rate_hz",  # the plant file's key
    ),
    "min above max": (
        lambda: replace(
            SC,
            expectations=(Expectation(Check.MIN_SACCADES, 5), Expectation(Check.MAX_SACCADES, 2)),
        ),
        "expect.min_saccades",
    ),
    "limit of the wrong type": (lambda: Expectation(Check.LOST, 1), "expect.lost"),
    "fraction above 1": (
        lambda: Expectation(Check.MIN_IN_WINDOW_FRACTION, 1.5),
        "expect.min_in_window_fraction",
    ),
    "scan overlap": (lambda: RangeCover(overlap=1.5), "scan.overlap"),
    "scan fixation nan": (
        lambda: FixationCycle(((NAN, 0.0),)),
        "scan.fixations_deg[0][0]",  # the element, as a file names it
    ),
    "load None": (lambda: oculomotor.load_scenario(None), "path"),  # type: ignore[arg-type]
    "load 3": (lambda: oculomotor.load_scenario(3), "path"),  # type: ignore[arg-type]
    "simulate a path": (lambda: oculomotor.simulate("f.toml"), "scenario"),  # type: ignore[arg-type]
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_value_is_a_config_error_naming_the_key(case):
    build, key = CASES[case]
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.key == key, str(info.value)
    assert "expected" in str(info.value)


def test_good_values_still_build():
    sc = replace(SC, seed=0, duration_s=0.1, camera=replace(SC.camera, noise_rad=0.001))
    assert sc.duration_s == 0.1
    eye = EyeSpec("x", (0.0, 0.1, 0.0), StartMode.SCAN, 0.1, -0.1, (math.radians(90), 0.0))
    assert isinstance(eye.mount, Mount)


def test_file_and_api_report_the_same_key_for_a_duplicate_eye(tmp_path):
    text = (ROOT / "scenarios" / "head" / "binocular-sinusoid.toml").read_text()
    text = text.replace('name = "right"', 'name = "left"')
    for sub in ("plants", "behaviors"):
        (tmp_path / sub).mkdir()
        for f in (ROOT / sub).glob("*.toml"):
            (tmp_path / sub / f.name).write_text(f.read_text())
    (tmp_path / "s").mkdir()
    path = tmp_path / "s" / "dup.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as from_file:
        oculomotor.load_scenario(path)
    good = oculomotor.load_scenario(ROOT / "scenarios" / "head" / "binocular-sinusoid.toml")
    with pytest.raises(ConfigError) as from_api:
        replace(good, eyes=(good.eyes[0], replace(good.eyes[1], name="left")))
    assert from_file.value.key == from_api.value.key == "head.eyes[1].name"
    assert from_file.value.file == str(path)
