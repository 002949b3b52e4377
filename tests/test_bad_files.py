"""Bad plant, behaviour and scenario files: each mistake names the file and the dotted key, and
says what was expected and what came."""

from __future__ import annotations

import math
import shutil
import tomllib
from collections.abc import Callable
from pathlib import Path

import pytest

from oculomotor.errors import ConfigError
from oculomotor.models.trajectory import Piecewise, Sinusoid, Still
from oculomotor.scenario import (
    check_file,
    load_behavior,
    load_plant,
    load_scenario,
    resolve_reference,
)
from oculomotor.scenario.model import Check, StartMode

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "plants" / "ptu-d46-17.5.toml"
EYE_PLANT = ROOT / "plants" / "chameleon-eye.toml"
BEHAVIOR = ROOT / "behaviors" / "paper.toml"

SCENARIO = """\
[scenario]
name = "test"
description = "a scenario written by the tests"
duration_s = 2.0
seed = 7

[head]
plant = "ptu"
behavior = "paper"

[[head.eyes]]
name = "left"
position_m = [0.0, 0.05, 0.0]
start = "scan"
pan_deg = 10.0
tilt_deg = -5.0

[[head.eyes]]
name = "right"

[camera]
kind = "ideal"
noise_deg = 0.1

[[targets]]
name = "dot"
range_m = 2.0
[targets.azimuth]
kind = "sinusoid"
center_deg = 0.0
amplitude_deg = 20.0
frequency_hz = 0.1

[[targets]]
range_m = 3.0
[targets.azimuth]
kind = "piecewise"
start_deg = 0.0
start_speed_deg_s = 10.0
segments = [[1.0, 5.0], [0.5, -5.0]]
[targets.elevation]
kind = "still"
value_deg = 4.0

[expect]
min_saccades = 1
max_saccades = 4
min_in_window_fraction = 0.9
final_mode = "smooth_pursuit"
lost = false
"""


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """tmp/plants/ptu.toml, tmp/plants/eye.toml, tmp/behaviors/paper.toml,
    tmp/scenarios/deep/s.toml (the scenario finds the others by bare name in a parent)."""
    (tmp_path / "plants").mkdir()
    (tmp_path / "behaviors").mkdir()
    (tmp_path / "scenarios" / "deep").mkdir(parents=True)
    shutil.copy(PLANT, tmp_path / "plants" / "ptu.toml")
    shutil.copy(EYE_PLANT, tmp_path / "plants" / "eye.toml")
    # the fixation-list policy (the shipped file covers the range instead): its keys are the
    # ones most of the mistakes below are made in
    text = BEHAVIOR.read_text()
    assert text.count("[scan]\n") == 1 and text.rstrip().endswith("dwell_s = 0.5")
    text = text[: text.index("[scan]\n")]
    text += "[scan]\nfixations_deg = [[-60, 0], [0, 0], [60, 0]]\ndwell_s = 0.5\n"
    (tmp_path / "behaviors" / "paper.toml").write_text(text)
    (tmp_path / "scenarios" / "deep" / "s.toml").write_text(SCENARIO)
    return tmp_path


FILES = {
    "plant": ("plants/ptu.toml", load_plant),
    "eye": ("plants/eye.toml", load_plant),
    "behavior": ("behaviors/paper.toml", load_behavior),
    "scenario": ("scenarios/deep/s.toml", load_scenario),
}


def edit(tree: Path, which: str, old: str, new: str) -> tuple[Path, Callable[[Path], object]]:
    """Replace ``old`` (which must occur exactly once) by ``new`` in one of the tree's files."""
    rel, load = FILES[which]
    path = tree / rel
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} not found once in {rel}"
    path.write_text(text.replace(old, new))
    return path, load


def fails(
    path: Path, load: Callable[[Path], object], key: str | None, *fragments: str
) -> ConfigError:
    """``load(path)`` raises a ConfigError naming ``path`` and ``key`` whose message holds every
    fragment; the same error comes from check_file."""
    for loader in (load, check_file):
        with pytest.raises(ConfigError) as info:
            loader(path)
        err = info.value
        msg = str(err)
        assert err.file == str(path) and msg.startswith(f"{path}: "), msg
        assert err.key == key, msg
        if key is not None:
            assert f"key '{key}'" in msg
        for fragment in fragments:
            assert fragment in msg, f"{fragment!r} not in {msg!r}"
    return err


# --- the good tree -------------------------------------------------------------------------


def test_good_tree_loads_with_units_converted(tree: Path) -> None:
    path = tree / "scenarios" / "deep" / "s.toml"
    sc = load_scenario(path)
    assert sc.source == str(path) and sc.name == "test" and sc.seed == 7
    assert sc.plant.source == str(tree / "plants" / "ptu.toml")
    assert sc.behavior.source == str(tree / "behaviors" / "paper.toml")
    step = math.radians(185.1428 / 3600.0)
    assert sc.plant.pan.angle_max_rad == pytest.approx(3090 * step)
    assert sc.plant.tilt.angle_min_rad == pytest.approx(-907 * step)
    assert sc.plant.pan.max_rate_rad_s == pytest.approx(2902 * step)
    assert sc.plant.pan.max_accel_rad_s2 == pytest.approx(2000 * step)
    assert sc.plant.pan.resolution_rad == pytest.approx(step)
    left, right = sc.eyes
    assert left.start is StartMode.SCAN and right.start is StartMode.ON_TARGET
    assert left.pan_rad == pytest.approx(math.radians(10.0))
    assert left.position_m == (0.0, 0.05, 0.0)
    assert sc.camera.noise_rad == pytest.approx(math.radians(0.1))
    t0, t1 = sc.targets
    assert isinstance(t0.azimuth, Sinusoid) and t0.elevation == Still(0.0)
    assert t0.azimuth.amplitude_rad == pytest.approx(math.radians(20.0))
    assert isinstance(t1.azimuth, Piecewise)
    (d0, a0), (d1, a1) = t1.azimuth.segments
    assert (d0, d1) == (1.0, 0.5)
    assert (a0, a1) == pytest.approx((math.radians(5.0), math.radians(-5.0)))
    assert t1.elevation == Still(math.radians(4.0))
    assert [(e.check, e.limit) for e in sc.expectations] == [
        (Check.MIN_SACCADES, 1),
        (Check.MAX_SACCADES, 4),
        (Check.MIN_IN_WINDOW_FRACTION, 0.9),
        (Check.FINAL_MODE, "smooth_pursuit"),
        (Check.LOST, False),
    ]
    b = sc.behavior
    assert b.pursuit.window_rad == pytest.approx(math.radians(3.0))
    assert b.pursuit.v_max_rad_s2 == pytest.approx(math.radians(20.0))
    assert b.saccade.landing_rate_rad_s == pytest.approx(math.radians(60.0))
    assert b.pursuit.max_accel_rad_s2 == pytest.approx(math.radians(90.0))
    assert b.scan.fixations[0] == pytest.approx((math.radians(-60.0), 0.0))
    assert b.reacquire_radius_rad == pytest.approx(math.radians(3.0))
    assert b.saccade_timeout_s == tomllib.loads(BEHAVIOR.read_text())["saccade"]["timeout_s"]


def test_estimator_and_inf_conversions(tree: Path) -> None:
    edit(tree, "behavior", "target_speed_time_constant_s = 4.0",
         'target_speed_time_constant_s = "inf"')
    path, load = edit(tree, "behavior", "[reacquire]",
                      "[estimator]\njerk_psd_deg2_s5 = 100.0\nmeas_std_deg = 0.01\n"
                      "init_rate_std_deg_s = 2.0\ninit_accel_std_deg_s2 = 3\n[reacquire]")
    b = load(path)
    assert b.pursuit.target_speed_time_constant_s == math.inf  # type: ignore[attr-defined]
    est = b.estimator  # type: ignore[attr-defined]
    assert est.jerk_psd == pytest.approx(100.0 * (math.pi / 180.0) ** 2)
    assert est.meas_var_rad2 == pytest.approx(math.radians(0.01) ** 2)
    assert est.init_rate_var == pytest.approx(math.radians(2.0) ** 2)
    assert est.init_accel_var == pytest.approx(math.radians(3.0) ** 2)


# --- syntax ----------------------------------------------------------------------------------


@pytest.mark.parametrize("which", ["plant", "behavior", "scenario"])
def test_syntax_error_gives_line_and_column(tree: Path, which: str) -> None:
    path = tree / FILES[which][0]
    lines = path.read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if line.startswith("name = "))
    lines[n] = 'name = "unterminated'
    path.write_text("\n".join(lines) + "\n")
    fails(path, FILES[which][1], None, "TOML syntax error", f"line {n + 1}, column")


# --- one edit of a good file, one error --------------------------------------------------------
# (which file, text replaced, replacement, dotted key, fragments of the message ...)

UNKNOWN = [
    ("plant", 'name = "PTU-D46-17.5"', 'namee = "x"', "plant.namee", "'name'"),
    ("plant", "focal_length_mm = 6.0", "focal_mm = 6.0", "camera.focal_mm", "'focal_length_mm'"),
    ("plant", "max_speed_steps_s = 2902           #", "max_sped_steps_s = 2902 #",
     "axes.pan.max_sped_steps_s", "'max_speed_steps_s'"),
    ("plant", "[axes.tilt]", "[axes.tlit]", "axes.tlit", "'tilt'"),
    ("plant", "[camera]", "[camra]\n[camera]", "camra", "'camera'"),
    ("behavior", 'name = "paper"', 'nme = "paper"', "behavior.nme", "'name'"),
    ("behavior", "window_deg = 3.0", "windw_deg = 3.0", "pursuit.windw_deg", "'window_deg'"),
    ("behavior", "\nn_max = 3", "\nnmax = 3", "saccade.nmax", "'n_max'"),
    ("behavior", "[reacquire]", "[estimator]\nmeas_std = 1\n[reacquire]", "estimator.meas_std",
     "'meas_std_deg'"),
    ("behavior", "frames = 3", "frame = 3", "reacquire.frame", "'frames'"),
    ("behavior", "dwell_s = 0.5", "dwel_s = 0.5", "scan.dwel_s", "'dwell_s'"),
    ("scenario", "seed = 7", "sead = 7", "scenario.sead", "'seed'"),
    ("scenario", 'behavior = "paper"', 'behaviour = "paper"', "head.behaviour", "'behavior'"),
    ("scenario", 'start = "scan"', 'strat = "scan"', "head.eyes[0].strat", "'start'"),
    ("scenario", "noise_deg = 0.1", "noise = 0.1", "camera.noise", "'noise_deg'"),
    ("scenario", "range_m = 3.0", "range = 3.0", "targets[1].range", "'range_m'"),
    ("scenario", "frequency_hz = 0.1", "frequncy_hz = 0.1", "targets[0].azimuth.frequncy_hz",
     "'frequency_hz'"),
    ("scenario", "max_saccades = 4", "max_sacades = 4", "expect.max_sacades", "'max_saccades'"),
]
OTHER_KIND = [
    ("scenario", "value_deg = 4.0", "value_deg = 4.0\nphase_deg = 1.0",
     "targets[1].elevation.phase_deg", "not allowed when kind = 'still'", "kind = 'sinusoid'"),
    ("eye", "range_deg = [-90.0, 90.0]", "range_deg = [-90.0, 90.0]\ntime_constant_s = 0.1",
     "axes.pan.time_constant_s", "not allowed when kind = 'double_integrator'",
     "'velocity_servo'"),
    ("behavior", "fixations_deg = [[-60, 0], [0, 0], [60, 0]]",
     'policy = "cover"\nfixations_deg = [[-60, 0], [0, 0], [60, 0]]', "scan.fixations_deg",
     "not allowed when policy = 'cover'", "policy = 'fixations'"),
    ("behavior", "fixations_deg = [[-60, 0], [0, 0], [60, 0]]",
     "fixations_deg = [[-60, 0], [0, 0], [60, 0]]\noverlap = 0.2", "scan.overlap",
     "not allowed when policy = 'fixations'", "policy = 'cover'"),
]
WRONG_TYPE = [
    ("behavior", "window_deg = 3.0", 'window_deg = "abc"', "pursuit.window_deg",
     "expected a number > 0", "got str 'abc'"),
    ("plant", "frame_rate_hz = 30.0", "frame_rate_hz = true", "camera.frame_rate_hz",
     "expected a number", "got bool true"),
    ("behavior", "horizon = 2", "horizon = 2.0", "pursuit.horizon", "expected an integer",
     "got float 2.0"),
    ("plant", "width_px = 1024", 'width_px = "1024"', "camera.width_px", "expected an integer",
     "got str '1024'"),
    ("scenario", 'name = "right"', "name = 2", "head.eyes[1].name", "expected a string",
     "got int 2"),
    ("scenario", "lost = false", "lost = 0", "expect.lost", "expected true or false", "got int 0"),
    ("behavior", "q = [0.0, 0.0, 1.0, 0.05]", 'q = "big"', "pursuit.q",
     "expected an array of 4 numbers", "got str 'big'"),
    ("plant", "range_steps = [-3090, 3090]", 'range_steps = [-3090, "x"]',
     "axes.pan.range_steps[1]", "expected a number", "got str 'x'"),
    ("behavior", "fixations_deg = [[-60, 0],", "fixations_deg = [[-60, false],",
     "scan.fixations_deg[0][1]", "expected a number", "got bool false"),
    ("scenario", '[camera]\nkind = "ideal"\nnoise_deg = 0.1\n', "", "camera",
     "expected a table", "got int 3"),  # with "camera = 3" put at the top, see PREFIX
]
MISSING = [
    ("plant", 'name = "PTU-D46-17.5"\n', "", "plant.name", "missing required key",
     "expected a string"),
    ("behavior", "window_deg = 3.0\n", "", "pursuit.window_deg", "missing required key",
     "expected a number > 0"),
    ("behavior", "[scan]\nfixations_deg = [[-60, 0], [0, 0], [60, 0]]\ndwell_s = 0.5\n", "",
     "scan", "missing required table", "expected a table"),
    ("plant", "time_constant_s = 0.05\nresolution_arcsec = 185.1428    ",
     "resolution_arcsec = 185.1428    ", "axes.pan.time_constant_s", "missing required key",
     "expected a number > 0"),
    ("scenario", "seed = 7\n", "", "scenario.seed", "missing required key",
     "expected an integer"),
    ("scenario", 'plant = "ptu"\n', "", "head.plant", "missing required key",
     "expected a string"),
    ("scenario", 'kind = "sinusoid"\n', "", "targets[0].azimuth.kind", "missing required key",
     "'still', 'sinusoid', 'accelerate', 'piecewise'"),
    ("scenario", "frequency_hz = 0.1\n", "", "targets[0].azimuth.frequency_hz",
     "missing required key", "expected a number > 0"),
    ("scenario", '[[head.eyes]]\nname = "right"\n', "[[head.eyes]]\n", "head.eyes[1].name",
     "missing required key", "expected a string"),
    ("eye", "max_accel_deg_s2 = 3000.0          # assumption\n\n[axes.tilt]", "[axes.tilt]",
     "axes.pan.max_accel_deg_s2",
     "expected exactly one of 'max_accel_deg_s2', 'max_accel_steps_s2'", "got neither"),
]
BAD_VALUE = [
    ("behavior", "[reacquire]", "[estimator]\ncoast_frames = -1\n[reacquire]",
     "estimator.coast_frames", "expected a value >= 0", "got int -1"),
    ("behavior", "[reacquire]", "[estimator]\naccel_horizon_s = 0\n[reacquire]",
     "estimator.accel_horizon_s", "expected a value > 0", "got int 0"),
    ("behavior", "fixations_deg = [[-60, 0], [0, 0], [60, 0]]", 'policy = "cover"\noverlap = 0.95',
     "scan.overlap", "expected a value in [0, 0.9]", "got float 0.95"),
    ("scenario", "duration_s = 2.0", "duration_s = 0", "scenario.duration_s",
     "expected a value > 0", "got int 0"),
    ("behavior", "dwell_s = 0.5", "dwell_s = -0.5", "scan.dwell_s", "expected a value >= 0",
     "got float -0.5"),
    ("eye", "range_deg = [-90.0, 90.0]", "range_deg = [90.0, -90.0]", "axes.pan.range_deg",
     "min < max", "got array [90.0, -90.0]"),
    ("plant", "range_steps = [-907, 604]", "range_steps = [604, 604]", "axes.tilt.range_steps",
     "min < max", "got array [604, 604]"),
    ("behavior", "lqr_q = [0.1, 30.0, 0.1]", "lqr_q = [0.1, 30.0]", "pursuit.lqr_q",
     "expected an array of 3 numbers", "got array [0.1, 30.0]"),
    ("scenario", "position_m = [0.0, 0.05, 0.0]", "position_m = [0.0, 0.05]",
     "head.eyes[0].position_m", "expected an array of 3 numbers", "got array [0.0, 0.05]"),
    ("behavior", "fixations_deg = [[-60, 0], [0, 0],", "fixations_deg = [[-60, 0], [0],",
     "scan.fixations_deg[1]", "expected an array of 2 numbers", "got array [0]"),
    ("behavior", "fixations_deg = [[-60, 0], [0, 0], [60, 0]]", "fixations_deg = []",
     "scan.fixations_deg", "at least 1", "got an empty array"),
    ("scenario", "min_in_window_fraction = 0.9", "min_in_window_fraction = 1.5",
     "expect.min_in_window_fraction", "expected a value in [0, 1]", "got float 1.5"),
    ("behavior", "window_deg = 3.0", "window_deg = inf", "pursuit.window_deg",
     "expected a finite number", "got float inf"),
    ("plant", "focal_length_mm = 6.0", "focal_length_mm = -6.0", "camera.focal_length_mm",
     "expected a value", "got float -6.0"),
    ("scenario", "seed = 7", "seed = -1", "scenario.seed", "expected a value >= 0", "got int -1"),
    ("scenario", "min_saccades = 1", "min_saccades = 5", "expect.min_saccades",
     "expected min_saccades <= max_saccades (= 4)", "got 5"),
    ("scenario", "pan_deg = 10.0", "pan_deg = 170.0", "head.eyes[0].pan_deg",
     "inside the plant's pan range [-158.9, 158.9] deg", "got 170"),
    ("scenario", 'name = "right"', 'name = "left"', "head.eyes[1].name",
     "expected a unique eye name", "got 'left' twice"),
    # bounds the objects also check (one declaration, oculomotor.values)
    ("behavior", "horizon = 2", "horizon = 9", "pursuit.horizon",
     "in [1, 8] (2^N scenario leaves)", "got int 9"),
    ("behavior", "\nn_max = 3", "\nn_max = 61", "saccade.n_max", "in [1, 60]", "got int 61"),
    # checks made by the objects themselves, re-raised with the file's key
    ("scenario", "[[1.0, 5.0], [0.5, -5.0]]", "[[1.0, 5.0], [-0.5, -5.0]]",
     "targets[1].azimuth.segments[1]", "expected duration_s >= 0", "got -0.5"),
]
BAD_ENUM = [
    ("plant", 'kind = "velocity_servo"\ntime_constant_s = 0.05\nresolution_arcsec = 185.1428    ',
     'kind = "stepper"\nresolution_arcsec = 185.1428    ', "axes.pan.kind",
     "'velocity_servo', 'double_integrator'", "expected one of", "got str 'stepper'"),
    ("scenario", 'kind = "sinusoid"', 'kind = "sinusiod"', "targets[0].azimuth.kind",
     "one of 'still', 'sinusoid'", "got str 'sinusiod'; did you mean 'sinusoid'?"),
    ("behavior", 'norm = "1"', "norm = 1", "pursuit.norm", "one of '1', 'inf'", "got int 1"),
    ("behavior", "fixations_deg = [[-60, 0], [0, 0], [60, 0]]", 'policy = "covr"',
     "scan.policy", "one of 'fixations', 'cover'", "did you mean 'cover'?"),
    ("scenario", 'start = "scan"', 'start = "tracking"', "head.eyes[0].start",
     "one of 'on_target', 'scan'", "got str 'tracking'"),
    ("scenario", 'kind = "ideal"', 'kind = "fake"', "camera.kind", "one of 'ideal', 'rendered'",
     "got str 'fake'"),
    ("scenario", 'final_mode = "smooth_pursuit"', 'final_mode = "pursuit"', "expect.final_mode",
     "'scan', 'smooth_pursuit', 'saccade', 'reacquire'", "got str 'pursuit'"),
]
UNITS = [
    ("plant", "resolution_arcsec = 185.1428       # 0.0514286 deg", "#", "axes.pan.range_steps",
     "expected resolution_arcsec > 0", "got no resolution_arcsec"),
    ("plant", "resolution_arcsec = 185.1428\nrange_steps = [-907",
     "resolution_arcsec = 0\nrange_steps = [-907", "axes.tilt.range_steps",
     "expected resolution_arcsec > 0", "got resolution_arcsec = 0"),
    ("plant", "range_steps = [-3090, 3090]", "range_steps = [-3090, 3090]\nrange_deg = [-10, 10]",
     "axes.pan.range_steps", "expected exactly one of 'range_deg', 'range_steps'",
     "got both 'range_deg' and 'range_steps'"),
]
MISTAKES = {"unknown": UNKNOWN, "other-kind": OTHER_KIND, "type": WRONG_TYPE, "missing": MISSING,
            "value": BAD_VALUE, "enum": BAD_ENUM, "units": UNITS}


@pytest.mark.parametrize(
    "case", [pytest.param(c, id=f"{cat}:{c[3]}") for cat, cs in MISTAKES.items() for c in cs]
)
def test_mistake(tree: Path, case: tuple[str, ...]) -> None:
    which, old, new, key, *fragments = case
    path, load = edit(tree, which, old, new)
    if key == "camera":
        path.write_text("camera = 3\n" + path.read_text())
    if case in UNKNOWN:
        name = key.rsplit(".", 1)[-1]
        fragments = [f"unknown key '{name}'", "expected one of [", f"did you mean {fragments[0]}?"]
    fails(path, load, key, *fragments)


def test_a_table_where_an_array_of_tables_belongs(tree: Path) -> None:
    path, load = edit(tree, "scenario", "[[targets]]\nname", "[targets]\nname")
    text = path.read_text()
    path.write_text(text[: text.index("[[targets]]")] + text[text.index("[expect]"):])
    fails(path, load, "targets", "expected an array of tables [[targets]]", "got table")


def test_no_eyes(tree: Path) -> None:
    path = tree / FILES["scenario"][0]
    text = path.read_text()
    path.write_text(text[: text.index("[[head.eyes]]")] + text[text.index("[camera]"):])
    fails(path, load_scenario, "head.eyes", "missing required table",
          "expected an array of tables")
    path.write_text(path.read_text().replace('plant = "ptu"', 'plant = "ptu"\neyes = []'))
    fails(path, load_scenario, "head.eyes", "expected at least 1 [[head.eyes]] table")


def test_missing_axis_table(tree: Path) -> None:
    path = tree / FILES["plant"][0]
    text = path.read_text()
    path.write_text(text[: text.index("[axes.tilt]")])
    fails(path, load_plant, "axes.tilt", "missing required table", "expected a table")


# --- references ------------------------------------------------------------------------------


def test_missing_plant_by_bare_name_lists_the_paths_tried(tree: Path) -> None:
    path, load = edit(tree, "scenario", 'plant = "ptu"', 'plant = "nope"')
    tried = [tree / "scenarios" / "deep" / "plants" / "nope.toml",
             tree / "scenarios" / "plants" / "nope.toml",
             tree / "plants" / "nope.toml"]
    fails(path, load, "head.plant", "plant file 'nope' not found; tried: ",
          *(str(p) for p in tried))


def test_missing_behavior_by_relative_path(tree: Path) -> None:
    path, load = edit(tree, "scenario", 'behavior = "paper"', 'behavior = "../gone.toml"')
    fails(path, load, "head.behavior", "behavior file '../gone.toml' not found",
          str(tree / "scenarios" / "deep" / "../gone.toml"))


def test_resolve_reference(tree: Path) -> None:
    scen = tree / "scenarios" / "deep" / "s.toml"
    assert resolve_reference("plants", "ptu", scen) == tree / "plants" / "ptu.toml"
    assert resolve_reference("behaviors", "../../behaviors/paper.toml", scen).resolve() == (
        tree / "behaviors" / "paper.toml"
    )
    near = tree / "scenarios" / "plants"
    near.mkdir()
    shutil.copy(PLANT, near / "ptu.toml")
    assert resolve_reference("plants", "ptu", scen) == near / "ptu.toml"  # nearest first
    assert resolve_reference("plants", "ptu.toml", tree / "plants" / "x.toml") == (
        tree / "plants" / "ptu.toml"
    )


def test_error_in_a_referenced_file_names_that_file(tree: Path) -> None:
    edit(tree, "plant", "width_px = 1024", "width_px = 0")
    with pytest.raises(ConfigError) as info:
        load_scenario(tree / FILES["scenario"][0])
    assert info.value.file == str(tree / "plants" / "ptu.toml")
    assert info.value.key == "camera.width_px"
    assert "expected a value >= 1, got int 0" in str(info.value)


# --- file kinds ------------------------------------------------------------------------------


def test_check_file_needs_one_kind_table(tmp_path: Path) -> None:
    none = tmp_path / "none.toml"
    none.write_text("[stuff]\na = 1\n")
    with pytest.raises(ConfigError) as info:
        check_file(none)
    msg = str(info.value)
    assert msg.startswith(f"{none}: ") and "[plant], [behavior] or [scenario]" in msg
    assert "got top-level keys ['stuff']" in msg
    both = tmp_path / "both.toml"
    both.write_text("[plant]\nname = 'a'\n[behavior]\nname = 'b'\n")
    with pytest.raises(ConfigError, match=r"got \[plant\], \[behavior\]"):
        check_file(both)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_plant(tmp_path / "absent.toml")
    assert str(info.value).startswith(f"{tmp_path / 'absent.toml'}: cannot read the file")


# --- command line ----------------------------------------------------------------------------


def test_cli_check_reports_a_bad_file(tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cli = pytest.importorskip("oculomotor.cli")
    path, _ = edit(tree, "behavior", "window_deg = 3.0", "windw_deg = 3.0")
    assert cli.main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "pursuit.windw_deg" in err and "did you mean 'window_deg'" in err
