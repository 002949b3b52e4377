"""The head: scan policies (correlation, coverage), hand-over, synchronous saccades, head
metrics and checks. The scenario files' own [expect] run in test_scenarios."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.automaton.head import CoordinationTuning
from oculomotor.automaton.head_scan import (
    ChameleonScan,
    ConjugateScan,
    HeadView,
    YokedScan,
)
from oculomotor.automaton.scan import UnitView
from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.models import kinematics as kin
from oculomotor.models.geometry import forward_component
from oculomotor.models.head import Mount, chameleon_head, paper_robot
from oculomotor.models.trajectory import Still, Target
from oculomotor.sim.metrics import check_expectations, head_metrics, sync_saccade_lags

ROOT = Path(__file__).resolve().parents[1]
HEAD = ROOT / "scenarios" / "head"
PTU = oculomotor.load_plant(ROOT / "plants" / "ptu-d46-17.5-lab.toml")
CHAM = oculomotor.load_plant(ROOT / "plants" / "chameleon-eye.toml")
PAPER = [e.mount for e in paper_robot(PTU).eyes]
CHAMELEON = [e.mount for e in chameleon_head(CHAM).eyes]


def unit(plant) -> UnitView:
    fov = plant.camera.field_of_view_rad
    return UnitView(
        (plant.pan.angle_min_rad, plant.pan.angle_max_rad),
        (plant.tilt.angle_min_rad, plant.tilt.angle_max_rad),
        fov[0],
        fov[1],
    )


def view(mounts, plant) -> HeadView:
    return HeadView(("left", "right"), tuple(mounts), (unit(plant), unit(plant)))


# below every view: the eyes scan all run long
NEVER_SEEN = Target(azimuth=Still(0.0), elevation=Still(math.radians(-85.0)), range_m=2.0)


def scan_only(policy: str, duration_s: float, scan=None):
    sc = oculomotor.load_scenario(HEAD / f"search-{policy}.toml")
    behavior = sc.behavior if scan is None else dataclasses.replace(sc.behavior, scan=scan)
    return dataclasses.replace(
        sc, duration_s=duration_s, targets=(NEVER_SEEN,), expectations=(), behavior=behavior
    )


# ------------------------------------------------------------------ correlation
def test_long_run_forward_backward_correlation(default_law_cache):
    """Over 120 s of scanning on the paper's robot: chameleon below -0.3, human and owl above
    +0.8 (the figures are printed)."""
    got = {}
    for policy in ("chameleon", "human", "owl"):
        sc = scan_only(policy, 120.0)
        res = oculomotor.simulate(sc, stream=None)
        got[policy] = head_metrics(sc, res)["scan_forward_backward_correlation"]
    print("forward/backward correlation over 120 s:", got)
    assert got["chameleon"] < -0.3
    assert got["human"] > 0.8 and got["owl"] > 0.8


def test_opposite_probability_tunes_the_correlation(default_law_cache):
    got = {}
    for p in (0.5, 0.9):
        sc = scan_only("chameleon", 90.0, ChameleonScan(opposite_probability=p))
        res = oculomotor.simulate(sc, stream=None)
        got[p] = head_metrics(sc, res)["scan_forward_backward_correlation"]
    print("chameleon correlation by opposite_probability:", got)
    assert abs(got[0.5]) < 0.3  # a coin: the eyes' sides independent
    assert got[0.9] < got[0.5] - 0.3


# ------------------------------------------------------------------ coverage
def _seen(mount: Mount, pan: float, tilt: float, points: np.ndarray, fov) -> np.ndarray:
    """Which head-frame points the eye's camera sees at (pan, tilt) (pinhole, full view)."""
    half_w = math.tan(fov[0] / 2)
    half_h = math.tan(fov[1] / 2)
    out = np.zeros(len(points), dtype=bool)
    for k, p in enumerate(points):
        d = mount.sight(tuple(p))
        if d is None:
            continue
        dpsi, dth = kin.k_im_xyz(pan, tilt, *d)
        # inside the image: the pinhole's x/y bounds
        if abs(dpsi) >= math.pi / 2:  # behind the camera
            continue
        x = math.tan(dpsi)
        y = math.tan(dth) / math.cos(dpsi)
        out[k] = abs(x) <= half_w and abs(y) <= half_h
    return out


STEP = math.radians(2.0)


def _unit_grid(u: UnitView, step: float = STEP) -> list[tuple[float, float]]:
    pans = np.arange(u.pan_range[0], u.pan_range[1] + 1e-9, step)
    tilts = np.arange(u.tilt_range[0], u.tilt_range[1] + 1e-9, step)
    return [(p, t) for p in pans for t in tilts]


def _point(mount: Mount, pan: float, tilt: float, r: float = 2.0) -> np.ndarray:
    ct = math.cos(tilt)
    d = mount.to_head((ct * math.cos(pan), ct * math.sin(pan), math.sin(tilt)))
    return np.asarray(mount.position_m) + r * np.asarray(d)


@pytest.mark.parametrize(
    "mounts,plant", [(PAPER, PTU), (CHAMELEON, CHAM)], ids=["paper", "chameleon"]
)
def test_chameleon_scan_covers_each_eyes_range(mounts, plant):
    v = view(mounts, plant)
    pol = ChameleonScan().for_head(v, seed=7)
    fixes: dict[str, set] = {"left": set(), "right": set()}  # 60 picks: over two cycles
    for k in range(60):
        for name in ("left", "right"):
            fixes[name].add(pol[name].fixation(name, k))
    fov = plant.camera.field_of_view_rad
    for name, mount in zip(("left", "right"), mounts, strict=True):
        directions = _unit_grid(v.units[0])
        pts = np.array([_point(mount, p, t) for p, t in directions])
        seen = np.zeros(len(pts), dtype=bool)
        for pan, tilt in fixes[name]:
            seen |= _seen(mount, pan, tilt, pts, fov)
        assert seen.all(), f"{name}: {np.degrees(np.array(directions)[~seen][:5])} never seen"


def test_owl_scan_moves_the_pair_as_one_over_the_shared_range():
    v = view(PAPER, PTU)
    pol = YokedScan().for_head(v)
    cycle = pol["left"].fixations
    assert cycle == pol["right"].fixations
    fov = PTU.camera.field_of_view_rad
    directions = _unit_grid(v.units[0])
    for mount in PAPER:
        pts = np.array([_point(mount, p, t) for p, t in directions])
        seen = np.zeros(len(pts), dtype=bool)
        for pan, tilt in cycle:
            seen |= _seen(mount, pan, tilt, pts, fov)
        assert seen.all()


@pytest.mark.parametrize(
    "mounts,plant", [(PAPER, PTU), (CHAMELEON, CHAM)], ids=["paper", "chameleon"]
)
def test_human_scan_verges_on_points_that_cover_the_shared_field(mounts, plant):
    scan = ConjugateScan(distance_m=2.0)
    v = view(mounts, plant)
    pts = scan.fixation_points(v)
    pol = scan.for_head(v)
    fov = plant.camera.field_of_view_rad
    # both eyes centre the same point (verging on it), within the units' ranges
    for k, p in enumerate(pts):
        for name, mount in zip(("left", "right"), mounts, strict=True):
            pan, tilt = pol[name].fixation(name, k)
            d = mount.sight(tuple(p))
            dpsi, dth = kin.k_im_xyz(pan, tilt, *d)
            assert abs(dpsi) < 1e-9 and abs(dth) < 1e-9
    # every direction (at 2 m) both eyes can reach is seen by both at some fixation
    grid = []
    for az in np.radians(np.arange(-179.0, 180.0, 3.0)):
        for el in np.radians(np.arange(-88.0, 89.0, 3.0)):
            q = 2.0 * np.array(
                [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
            )
            ok = True
            for mount, u in zip(mounts, v.units, strict=True):
                d = mount.sight(tuple(q))
                pan = math.atan2(d[1], d[0])
                tilt = math.atan2(d[2], math.hypot(d[0], d[1]))
                ok &= (
                    u.pan_range[0] <= pan <= u.pan_range[1]
                    and u.tilt_range[0] <= tilt <= u.tilt_range[1]
                )
            if ok:
                grid.append(q)
    grid = np.array(grid)
    assert len(grid) > 0
    for name, mount in zip(("left", "right"), mounts, strict=True):
        seen = np.zeros(len(grid), dtype=bool)
        for k in range(len(pts)):
            pan, tilt = pol[name].fixation(name, k)
            seen |= _seen(mount, pan, tilt, grid, fov)
        assert seen.all(), f"{name}: {int((~seen).sum())} shared directions never seen"


def test_shipped_heads_match_the_scenarios():
    for name, mounts in (("search-then-track", PAPER), ("chameleon-head-search", CHAMELEON)):
        sc = oculomotor.load_scenario(HEAD / f"{name}.toml")
        assert [e.mount for e in sc.build_head().eyes] == mounts, name


def test_forward_component_is_the_gaze_on_the_heads_forward_axis():
    left = CHAMELEON[0]
    assert forward_component(left, math.radians(-80), 0.0) == pytest.approx(1.0)
    assert forward_component(left, math.radians(10), 0.0) == pytest.approx(0.0, abs=1e-12)
    assert forward_component(left, math.radians(90), 0.0) < -0.98  # behind
    assert forward_component(PAPER[0], 0.0, math.radians(60)) == pytest.approx(0.5)


# ------------------------------------------------------------------ hand-over, synchronous
def _first(res, cause_target):
    return next((tr for tr in res.transitions if (tr.eye, tr.target) == cause_target), None)


def test_hand_over_brings_the_other_eye_to_the_target(default_law_cache):
    """With coordination on, the second eye pursues the target soon after the first does
    (it is sent there); with it off, it finds the target only by its own scanning, later."""
    sc = oculomotor.load_scenario(HEAD / "search-then-track.toml")
    res = oculomotor.simulate(sc, stream=None)
    firsts = sorted(
        next(tr.time_s for tr in res.transitions if tr.eye == e and tr.target == "smooth_pursuit")
        for e in ("left", "right")
    )
    sync = _first(res, ("head", "synchronous"))
    assert sync is not None and firsts[1] - firsts[0] < 3.0, firsts
    off = dataclasses.replace(
        sc,
        behavior=dataclasses.replace(sc.behavior, coordination=CoordinationTuning(enabled=False)),
    )
    res_off = oculomotor.simulate(off, stream=None)
    assert not (res_off.coordination == 1).any()  # uncoupled: never synchronous
    pursued = [
        next(
            (
                tr.time_s
                for tr in res_off.transitions
                if tr.eye == e and tr.target == "smooth_pursuit"
            ),
            math.inf,
        )
        for e in ("left", "right")
    ]
    assert sorted(pursued)[1] - sorted(pursued)[0] > firsts[1] - firsts[0]


def test_sync_lag_metric_sees_a_lag(default_law_cache):
    sc = oculomotor.load_scenario(HEAD / "stop-and-restart.toml")
    res = oculomotor.simulate(sc, stream=None)
    assert sync_saccade_lags(res) == (0, 0)
    right = res.eyes["right"]
    late = dataclasses.replace(right, mode=np.r_[right.mode[:1], right.mode[:-1]])  # one tick late
    shifted = dataclasses.replace(res, eyes={**res.eyes, "right": late})
    assert sync_saccade_lags(shifted) == (1, 1)


def test_trace_has_the_coordination_column(default_law_cache):
    sc = oculomotor.load_scenario(HEAD / "leaves-for-good.toml")
    res = oculomotor.simulate(sc, stream=None)
    assert res.coordination.shape == res.t.shape
    assert set(np.unique(res.coordination)) == {0, 1}
    # synchronous while both pursue, independent once both scan
    both_pursue = (res.eyes["left"].mode == 1) & (res.eyes["right"].mode == 1)
    both_scan = (res.eyes["left"].mode == 0) & (res.eyes["right"].mode == 0)
    assert (res.coordination[both_pursue] == 1).all()
    assert (res.coordination[both_scan] == 0).all()


def test_run_json_reports_the_head(capsys, default_law_cache):
    assert main(["run", str(HEAD / "stop-and-restart.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    head = out["head"]
    assert set(head) >= {
        "time_in_coordination_s",
        "scan_forward_backward_correlation",
        "time_to_first_detection_s",
        "sync_saccade_onset_max_lag_ticks",
        "sync_saccade_landing_max_lag_ticks",
        "binocular_overlap_fraction",
        "range_estimate_rmse_m",
    }
    assert set(head["time_in_coordination_s"]) == {"independent", "synchronous"}
    assert head["time_in_coordination_s"]["synchronous"] == pytest.approx(8.0, abs=0.04)
    assert head["range_estimate_rmse_m"] < 0.1
    heads = [c for c in out["expectations"] if c["eye"] == "head"]
    assert heads and all(c["passed"] for c in heads)


def test_one_eye_has_no_head_metrics(default_law_cache):
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml")
    res = oculomotor.simulate(sc, stream=None)
    assert head_metrics(sc, res) is None
    assert (res.coordination == -1).all()


# ------------------------------------------------------------------ bad input
def test_head_checks_need_two_eyes(tmp_path):
    text = (ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml").read_text()
    f = tmp_path / "one-eye.toml"
    f.write_text(text + "\nmin_time_synchronous_s = 1.0\n" if "[expect]" in text else text)
    with pytest.raises(ConfigError, match=r"expect\.min_time_synchronous_s"):
        oculomotor.load_scenario(f)


def test_bad_head_policies_are_refused():
    with pytest.raises(ConfigError, match=r"scan\.distance_m"):
        ConjugateScan(distance_m=0.05).for_head(view(PAPER, PTU))
    with pytest.raises(ConfigError, match=r"scan\.opposite_probability"):
        ChameleonScan(opposite_probability=1.5)
    far = HeadView(
        ("left", "right"),
        tuple(PAPER),
        (unit(PTU), UnitView((2.9, 3.0), (0.0, 0.1), 0.5, 0.4)),
    )
    with pytest.raises(ConfigError, match=r"scan\.policy"):
        YokedScan().for_head(far)


def test_behaviour_base_is_checked(tmp_path):
    f = tmp_path / "loop.toml"
    f.write_text('[behavior]\nname = "loop"\nbase = "loop.toml"\n')
    with pytest.raises(ConfigError, match=r"behavior\.base"):
        oculomotor.load_behavior(f)
    g = tmp_path / "bad.toml"
    g.write_text(
        '[behavior]\nname = "bad"\nbase = "paper"\n'
        '[scan]\npolicy = "chameleon"\nopposite_probability = 2\n'
    )
    with pytest.raises(ConfigError, match=r"scan\.opposite_probability"):
        oculomotor.load_behavior(g)
    h = tmp_path / "ok.toml"
    h.write_text('[behavior]\nname = "ok"\nbase = "paper"\n[scan]\npolicy = "owl"\n')
    b = oculomotor.load_behavior(h)
    paper = oculomotor.load_behavior(ROOT / "behaviors" / "paper.toml")
    assert isinstance(b.scan, YokedScan) and b.pursuit == paper.pursuit and b.name == "ok"


@pytest.mark.parametrize("right_eye_m", [[0.0, -0.3, 0.0], [0.2, -0.1, 0.1], [0.0, -0.6, 0.0]])
def test_eyes_that_land_a_frame_apart_still_land_together(right_eye_m):
    """Two eyes mounted asymmetrically see the target at slightly different angles, so their
    synchronous saccades' landing tests pass on different frames. A held landing stays ready
    until the release: when it did not (ready only on the frame its own test passed), two
    eyes landing a frame apart took turns being ready, stayed blind in their saccades until
    the timeout, and lost the Fig. 4 target (all three mounts below; found on emulated units)."""
    path = ROOT / "scenarios" / "head" / "binocular-sinusoid.toml"
    sc = oculomotor.load_scenario(path, {"head.eyes[1].position_m": right_eye_m})
    res = oculomotor.simulate(sc, stream=None)
    failed = [c for c in check_expectations(sc, res) if not c.passed]
    assert not failed, failed
    # every synchronous saccade still starts and lands on the same tick in both eyes
    assert sync_saccade_lags(res) == (0, 0)


def test_binocular_range_read_when_asked_is_the_last_frame_that_triangulates():
    """The coordinator keeps the two pursuing eyes' estimates and triangulates when its range
    is read: read at any tick (or once at the end) it is the range of the latest frame on
    which both pursued, as triangulating every such frame at once gives."""
    from oculomotor.models.geometry import triangulate
    from oculomotor.sim.parts import BaseSink
    from oculomotor.sim.run import SimClock, build_rig, run_rig

    sc = oculomotor.load_scenario(ROOT / "scenarios" / "head" / "binocular-sinusoid.toml")
    rig = build_rig(sc, stream=None)
    head = rig.coordinator

    class Eager(BaseSink):
        """The range as triangulated on every frame both eyes pursue; read every 37 ticks."""

        def __init__(self) -> None:
            self.range_m = None
            self.reads = 0

        def on_tick(self, tick) -> None:
            eyes = head.eyes[:2]
            if all(e.mode is oculomotor.Mode.SMOOTH_PURSUIT for e in eyes):
                est = [e.target_estimate() for e in eyes]
                if None not in est:
                    tri = triangulate(head._ray_of(0, est[0]), head._ray_of(1, est[1]))
                    if tri is not None:
                        self.range_m = tri.range_m
            if tick.tick % 37 == 0 and self.range_m is not None:
                assert head.range_m == self.range_m, tick.tick
                self.reads += 1

    eager = Eager()
    run_rig(rig, SimClock(rig.period_s, rig.n_ticks), [eager])
    assert eager.reads > 3 and len(head._range_pending) > 0
    assert head.range_m == eager.range_m and 1.5 < head.range_m < 2.5
