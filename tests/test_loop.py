"""The loop of pluggable parts: sinks see every tick and transition in order, the default
trace equals the recorded regression trace on every paper scenario, and a source, a sink or a scan
policy of the user's plugs in from Python."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor import BaseSink, Mode, Observation
from oculomotor.models.geometry import unit_angles
from oculomotor.models.head import Mount
from oculomotor.models.kinematics import Pinhole
from oculomotor.sim.parts import IdealSource, RunInfo, SceneAt
from tests.golden import transitions_as_dicts

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = sorted((ROOT / "tests" / "data" / "golden").glob("*.npz"))
PAPER = ROOT / "scenarios" / "paper"


class Recorder(BaseSink):
    """Keeps everything it is told, in one ordered list."""

    def __init__(self) -> None:
        self.events: list[tuple[str, object]] = []

    def on_start(self, info: RunInfo) -> None:
        self.events.append(("start", info))

    def on_tick(self, tick) -> None:
        self.events.append(("tick", tick))

    def on_transition(self, transition) -> None:
        self.events.append(("transition", transition))

    def on_end(self) -> None:
        self.events.append(("end", None))


def test_golden_files_cover_every_paper_scenario():
    assert {g.stem for g in GOLDEN} == {p.stem for p in PAPER.glob("*.toml")}


@pytest.mark.parametrize("golden", GOLDEN, ids=lambda p: p.stem)
def test_trace_equals_the_recorded_regression_trace(golden):
    """Regression traces (``tests/golden.py`` says when and why they were recorded; same
    seeds): transitions identical (ticks, causes, numbers), modes, visibility and horizons
    identical, floats to 1e-9 rad."""
    sc = oculomotor.load_scenario(PAPER / f"{golden.stem}.toml")
    res = oculomotor.simulate(sc, stream=None)
    ref = np.load(golden)
    want = json.loads(bytes(ref["transitions_json"]).decode())
    got = transitions_as_dicts(res)
    assert got == want
    np.testing.assert_allclose(res.t, ref["t"], rtol=0, atol=1e-12)
    for eye, trace in res.eyes.items():
        for name, arr in trace.arrays().items():
            expected = ref[f"{eye}.{name}"]
            if arr.dtype.kind == "f":
                np.testing.assert_allclose(arr, expected, rtol=0, atol=1e-9, err_msg=name)
            else:
                np.testing.assert_array_equal(arr, expected, err_msg=name)


def test_a_sink_sees_every_tick_and_transition_in_order():
    sc = oculomotor.load_scenario(PAPER / "sinusoid-0.60hz.toml")
    rec = Recorder()
    res = oculomotor.simulate(sc, backend="explicit", sinks=(rec,), stream=None)
    kinds = [k for k, _ in rec.events]
    assert kinds[0] == "start" and kinds[-1] == "end"
    info = rec.events[0][1]
    assert isinstance(info, RunInfo) and info.n_ticks == len(res.t) and info.eyes == ("left",)
    ticks = [v for k, v in rec.events if k == "tick"]
    assert [t.tick for t in ticks] == list(range(len(res.t)))
    transitions = [v for k, v in rec.events if k == "transition"]
    assert transitions == res.transitions and len(transitions) >= 4
    # a transition of tick k arrives after tick k-1 and before tick k
    for i, (kind, value) in enumerate(rec.events):
        if kind == "transition":
            before = [v.tick for k, v in rec.events[:i] if k == "tick"]
            after = next(v.tick for k, v in rec.events[i:] if k == "tick")
            assert (before[-1] if before else -1) == value.tick - 1 and after == value.tick
    # what the sink saw is what the trace holds
    left = res.eyes["left"]
    np.testing.assert_array_equal([t.eyes[0].state.pan.angle_rad for t in ticks], left.pan)
    np.testing.assert_array_equal([int(t.eyes[0].command.mode) for t in ticks], left.mode)


def test_a_custom_source_plugs_in():
    """A source that sees through a camera turned 2 deg off its encoder reading: the eye
    tracks the biased image, so the camera settles 2 deg past the target (true error -2)."""

    class Biased:
        def __init__(self, inner: IdealSource, bias_rad: float) -> None:
            self.inner, self.bias = inner, bias_rad
            self.calls = 0

        def observe(self, scene: SceneAt, pose) -> Observation | None:
            self.calls += 1
            obs = self.inner.observe(scene, pose)
            return None if obs is None else Observation(obs.d_psi_rad + self.bias, obs.d_theta_rad)

    sc = oculomotor.load_scenario(PAPER / "sinusoid-0.10hz.toml")
    cam = sc.plant.camera
    pinhole = Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
    src = Biased(IdealSource(pinhole, 0.0, np.random.default_rng(0)), math.radians(2.0))
    res = oculomotor.simulate(sc, sources={"left": src}, stream=None)
    assert src.calls == len(res.t)
    err = np.degrees(res.eyes["left"].err_pan[-30:])
    assert np.all(np.abs(err + 2.0) < 0.5), err


def test_unknown_eye_names_are_refused():
    sc = oculomotor.load_scenario(PAPER / "sinusoid-0.10hz.toml")
    with pytest.raises(oculomotor.ConfigError, match="sources"):
        oculomotor.simulate(sc, sources={"nobody": object()}, stream=None)  # type: ignore[dict-item]


def test_two_eyes_with_one_name_are_refused_from_python():
    sc = oculomotor.load_scenario(PAPER / "sinusoid-0.10hz.toml")
    eye = sc.eyes[0]
    with pytest.raises(oculomotor.ConfigError, match="unique eye name"):
        dataclasses.replace(sc, eyes=(eye, eye))


def test_mount_turns_the_unit_frame():
    """A unit resting at azimuth 90 deg sees a target straight left at pan 0."""
    m = Mount((0.0, 0.0, 0.0), (math.radians(90.0), 0.0))
    pan, tilt = unit_angles(m, (0.0, 2.0, 0.0))
    assert pan == pytest.approx(0.0, abs=1e-12) and tilt == pytest.approx(0.0, abs=1e-12)
    pan, _ = unit_angles(m, (2.0, 0.0, 0.0))  # straight ahead is to the unit's right
    assert pan == pytest.approx(-math.pi / 2)


def test_lateral_eyes_track_from_a_file(tmp_path):
    """Chameleon-like mounts are one file away: an eye resting at +90 deg tracks a target on
    its side, starting on it."""
    text = (PAPER / "sinusoid-0.10hz.toml").read_text()
    text = text.replace('start = "on_target"', 'start = "on_target"\nrest_deg = [90.0, 0.0]')
    text = text.replace("center_deg = 0.0", "center_deg = 90.0")
    for sub in ("plants", "behaviors"):
        (tmp_path / sub).mkdir()
        for f in (ROOT / sub).glob("*.toml"):
            (tmp_path / sub / f.name).write_text(f.read_text())
    (tmp_path / "scenarios").mkdir()
    path = tmp_path / "scenarios" / "lateral.toml"
    path.write_text(text)
    sc = oculomotor.load_scenario(path)
    assert sc.eyes[0].rest_rad == pytest.approx((math.pi / 2, 0.0))
    res = oculomotor.simulate(sc, stream=None)
    left = res.eyes["left"]
    assert abs(left.pan[0]) < 1e-9  # the target starts straight along the unit's rest
    assert not res.lost("left") and res.in_window_fraction("left") > 0.99
    assert Mode(int(left.mode[-1])) is Mode.SMOOTH_PURSUIT


@pytest.mark.parametrize(
    "path",
    [*sorted(PAPER.glob("*.toml")), ROOT / "scenarios" / "head" / "binocular-sinusoid.toml"],
    ids=lambda p: p.stem,
)
def test_table_and_library_chart_engines_agree(path):
    """The eye's own transition table and python-statemachine's send take the same
    transitions, with the same records, and the runs are identical."""
    sc = oculomotor.load_scenario(path)
    laws = oculomotor.scenario_laws(sc, stream=None)
    a = oculomotor.simulate(sc, laws=laws, engine="table", stream=None)
    b = oculomotor.simulate(sc, laws=laws, engine="library", stream=None)
    assert a.transitions == b.transitions
    for eye in a.eyes:
        for name, arr in a.eyes[eye].arrays().items():
            np.testing.assert_array_equal(arr, b.eyes[eye].arrays()[name], err_msg=name)
