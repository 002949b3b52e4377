"""oculomotor.research.metrics: each metric against an independent reference on hand-built
traces, then on real runs of the search scenarios (chameleon, owl).

References: the scalar ``k_im_xyz`` + ``Pinhole.in_view`` for footprints; the analytic solid
angle of a rectangular pinhole image, ``4 asin(sin(a/2) sin(b/2))``, and of an elevation band,
``4 pi sin(e)``, for coverage and fields of regard; exact lines and exponentials for the main
sequence; hand-placed onsets for intervals; a step target of known onset for detection.
"""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.automaton.chart import Mode, Transition
from oculomotor.models import kinematics as kin
from oculomotor.models.head import Mount
from oculomotor.research import (
    EyeGeometry,
    binocular_overlap,
    detection_times,
    eye_geometry,
    field_of_regard,
    footprint_masks,
    in_footprint,
    main_sequence,
    research_metrics,
    saccade_intervals,
    sphere_grid,
    visual_coverage,
)
from oculomotor.sim.result import EyeTrace, SimResult

ROOT = Path(__file__).resolve().parents[1]
SEARCH = ROOT / "scenarios" / "head"
TS = 1.0 / 30.0  # the search scenarios' frame period


def _scenario(eyes: int = 2):
    """The chameleon search scenario (two eyes at (0, +-0.1, 0), resting forward), or its
    left eye alone."""
    sc = oculomotor.load_scenario(SEARCH / "search-chameleon.toml")
    if eyes == 1:
        sc = dataclasses.replace(sc, eyes=sc.eyes[:1], expectations=())
    return sc


def _result(traces: dict[str, EyeTrace], n: int, transitions=()) -> SimResult:
    return SimResult(
        scenario="hand-built",
        period_s=TS,
        window_rad=math.radians(1.0),
        t=np.arange(n) * TS,
        eyes=traces,
        transitions=list(transitions),
    )


def _fixed(n: int, pan_deg: float, tilt_deg: float, mode: Mode = Mode.SCAN) -> EyeTrace:
    tr = EyeTrace.empty(n)
    tr.pan[:] = math.radians(pan_deg)
    tr.tilt[:] = math.radians(tilt_deg)
    tr.mode[:] = mode.value
    tr.target_pan[:] = np.nan
    tr.target_tilt[:] = np.nan
    return tr


def _footprint_sr(fov_h: float, fov_v: float) -> float:
    return 4.0 * math.asin(math.sin(fov_h / 2) * math.sin(fov_v / 2))


# ------------------------------------------------------------------ footprint geometry
def test_in_footprint_agrees_with_scalar_k_im_and_pinhole_in_view():
    rng = np.random.default_rng(1)
    pin = kin.Pinhole(640, 480, math.radians(50.0))
    th = 320.0 / pin.focal_px
    tv = 240.0 / pin.focal_px
    poses = rng.uniform([-2.8, -1.2], [2.8, 1.2], size=(40, 2))
    dirs = rng.normal(size=(500, 3))
    mask = in_footprint(poses[:, :1], poses[:, 1:], dirs, th, tv)
    ref = np.array([[pin.in_view(*kin.k_im_xyz(p, t, *d)) for d in dirs] for p, t in poses])
    assert mask.shape == (40, 500)
    assert ref.any()
    assert np.array_equal(mask, ref)


def test_footprint_masks_agree_with_the_mount_and_scalar_pinhole():
    """The head-frame masks (mount rotation, then the float32 product) against the mount's
    ``to_unit``, ``k_im_xyz`` and ``Pinhole.in_view`` one direction at a time."""
    rng = np.random.default_rng(2)
    pin = kin.Pinhole(640, 480, math.radians(50.0))
    mount = Mount((0.0, 0.05, 0.0), (math.radians(80.0), math.radians(10.0)))
    geom = EyeGeometry(mount, (-2.0, 2.0), (-0.8, 0.5), 320.0 / pin.focal_px, 240.0 / pin.focal_px)
    pans, tilts = rng.uniform(-2.0, 2.0, 30), rng.uniform(-0.8, 0.5, 30)
    dirs = sphere_grid(600)
    mask = footprint_masks(geom, pans, tilts, dirs)
    ref = np.array(
        [
            [pin.in_view(*kin.k_im_xyz(p, t, *mount.to_unit(*map(float, d)))) for d in dirs]
            for p, t in zip(pans, tilts, strict=True)
        ]
    )
    assert ref.sum() > 500
    assert np.array_equal(mask, ref)


def test_sphere_grid_is_unit_and_uniform():
    g = sphere_grid(8000)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)
    assert np.allclose(g.mean(axis=0), 0.0, atol=1e-3)
    for axis in range(3):  # caps of 60 deg half-angle about each axis: (1 - cos) / 2 = 1/4
        assert np.mean(g[:, axis] > 0.5) == pytest.approx(0.25, abs=0.005)


def test_field_of_regard_of_a_full_pan_unit_is_an_elevation_band():
    """Pan all round, tilt in [-t, t]: the field of regard is |elevation| <= t + fov_v / 2
    (the image's top edge peaks at its centre column), solid angle 4 pi sin(t + fov_v / 2)."""
    n = 20000
    dirs = sphere_grid(n)
    half_h, half_v = math.tan(math.radians(25.0)), math.tan(math.radians(18.0))
    t = math.radians(30.0)
    geom = EyeGeometry(Mount(), (-math.pi, math.pi), (-t, t), half_h, half_v)
    fr = field_of_regard(geom, dirs)
    ref = 4 * math.pi * math.sin(t + math.radians(18.0))
    assert 4 * math.pi * fr.mean() == pytest.approx(ref, rel=0.01)
    # a unit that barely moves: its field of regard is one footprint
    eps = 1e-4
    still = EyeGeometry(Mount(rest_rad=(1.0, 0.3)), (-eps, eps), (-eps, eps), half_h, half_v)
    sr = 4 * math.pi * field_of_regard(still, dirs).mean()
    assert sr == pytest.approx(_footprint_sr(*geom.fov_rad), rel=0.02)


# ------------------------------------------------------------------ coverage
@pytest.mark.parametrize(("pan_deg", "tilt_deg"), [(0.0, 0.0), (70.0, 25.0), (-150.0, -40.0)])
def test_a_still_eye_covers_its_footprint_over_its_field_of_regard(pan_deg, tilt_deg):
    sc = _scenario(eyes=1)
    n = 95  # 3 whole 1-s windows and a partial one (left out)
    res = _result({"left": _fixed(n, pan_deg, tilt_deg)}, n)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cov = visual_coverage(sc, res, n_grid=20000)
    fov = sc.plant.camera.field_of_view_rad
    foot = _footprint_sr(*fov)
    c = cov.eyes["left"]
    assert cov.windows == 3
    for value in (c.per_s, c.cumulative, c.instant):
        assert value * c.field_of_regard_sr == pytest.approx(foot, rel=0.02)
    assert cov.union == c


def test_coverage_per_second_counts_each_window_once():
    """An eye alternating between two disjoint poses within every second covers two footprints
    per window, one at each tick; a pose held for a whole second covers one."""
    sc = _scenario(eyes=1)
    n = 120
    tr = _fixed(n, 0.0, 0.0)
    tr.pan[1::2] = math.radians(90.0)  # every other tick 90 deg to the left: disjoint
    tr.pan[60:] = 0.0  # the last 2 s still
    res = _result({"left": tr}, n)
    c = visual_coverage(sc, res, n_grid=20000).eyes["left"]
    foot = _footprint_sr(*sc.plant.camera.field_of_view_rad) / c.field_of_regard_sr
    assert c.per_s == pytest.approx(foot * (2 * 2 + 2 * 1) / 4, rel=0.02)
    assert c.cumulative == pytest.approx(2 * foot, rel=0.02)
    assert c.instant == pytest.approx(foot, rel=0.02)


def test_a_run_shorter_than_a_second_is_one_window():
    sc = _scenario(eyes=1)
    cov = visual_coverage(sc, _result({"left": _fixed(10, 0.0, 0.0)}, 10))
    assert cov.windows == 1
    assert cov.eyes["left"].per_s == pytest.approx(cov.eyes["left"].instant)


# ------------------------------------------------------------------ binocular overlap
def test_eyes_looking_the_same_way_overlap_fully_and_opposite_ways_not_at_all():
    sc = _scenario()
    n = 60
    same = _result({"left": _fixed(n, 10.0, 5.0), "right": _fixed(n, 10.0, 5.0)}, n)
    ov = binocular_overlap(sc, same)
    assert ov is not None
    assert ov.mean == pytest.approx(1.0)
    assert ov.scan_mean == pytest.approx(1.0)
    opp = _result({"left": _fixed(n, 90.0, 0.0), "right": _fixed(n, -90.0, 0.0)}, n)
    ov = binocular_overlap(sc, opp)
    assert ov is not None
    assert ov.mean == 0.0
    cov = visual_coverage(sc, opp)
    assert cov.union.instant == pytest.approx(2 * cov.eyes["left"].instant, rel=0.01)
    # half the ticks the same way, half opposite; the same-way half in pursuit, not scanning
    half = _fixed(n, 90.0, 0.0)
    half.pan[:30] = math.radians(-90.0)
    left = _fixed(n, -90.0, 0.0)
    left.mode[:30] = Mode.SMOOTH_PURSUIT.value  # the right eye scans throughout
    ov = binocular_overlap(sc, _result({"left": left, "right": half}, n))
    assert ov is not None
    assert ov.mean == pytest.approx(0.5)
    assert ov.scan_mean == 0.0
    assert ov.scan_ticks == 30


def test_both_see_the_target_fraction_and_nan_truths():
    sc = _scenario()
    n = 40
    a, b = _fixed(n, 0.0, 0.0), _fixed(n, 0.0, 0.0)
    for tr in (a, b):
        tr.target_pan[:] = math.radians(5.0)
        tr.target_tilt[:] = 0.0
    b.target_pan[:10] = math.radians(60.0)  # outside the right eye's image
    a.target_pan[30:] = np.nan  # no target: not seen
    a.visible[:] = True
    b.visible[:20] = True
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ov = binocular_overlap(sc, _result({"left": a, "right": b}, n))
    assert ov is not None
    assert ov.target_both_fraction == pytest.approx(20 / 40)
    assert ov.visible_both_fraction == pytest.approx(20 / 40)


def test_one_eye_has_no_binocular_keys_and_no_warnings():
    sc = _scenario(eyes=1)
    res = _result({"left": _fixed(45, 0.0, 0.0)}, 45)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = research_metrics(sc, res)
        assert binocular_overlap(sc, res) is None
    assert all(v is None for k, v in m.items() if k.startswith("binocular_"))
    assert m["saccades_n"] == 0
    assert m["main_sequence_slope_ms_per_deg"] is None
    assert m["isi_mean_s"] is None and m["isi_n_left"] == 0


# ------------------------------------------------------------------ main sequence, intervals
def _with_saccades(n: int, spans: list[tuple[int, int, float, float]]) -> EyeTrace:
    """An eye scanning still, with saccades ``(onset tick, ticks, amplitude deg, peak deg/s)``:
    pan ramps by the amplitude from onset to the first tick after, at the peak rate."""
    tr = _fixed(n, 0.0, 0.0)
    pan = 0.0
    for k0, ticks, amp, peak in spans:
        tr.pan[k0:] = pan
        tr.mode[k0 : k0 + ticks] = Mode.SACCADE.value
        tr.pan[k0 : k0 + ticks + 1] = pan + np.linspace(0, math.radians(amp), ticks + 1)
        tr.pan_rate[k0 : k0 + ticks] = math.radians(peak)
        pan += math.radians(amp)
        tr.pan[k0 + ticks :] = pan
    return tr


def test_main_sequence_recovers_a_known_line_and_saturation():
    amps = np.array([2.0, 5.0, 8.0, 11.0, 14.0, 17.0, 20.0, 30.0])
    ticks = 3 + (amps - 2.0).astype(int) // 3 * 2  # duration = 3/30 s + (amp - 2) (2/90) s/deg
    ticks[-1] = 3 + 28 * 2 // 3  # 30 deg: not on the 2-deg grid of the rest
    v, c = 400.0, 12.0
    peaks = v * (1 - np.exp(-amps / c))
    spans = [
        (20 + 80 * i, int(k), float(a), float(p))
        for i, (k, a, p) in enumerate(zip(ticks, amps, peaks, strict=True))
    ]
    n = 20 + 80 * len(amps)
    ms = main_sequence(None, _result({"left": _with_saccades(n, spans)}, n))
    assert ms.n == len(amps)
    assert ms.amplitude_deg == pytest.approx(amps.tolist())
    assert ms.duration_s == pytest.approx((ticks * TS).tolist())
    ref_b, ref_a = np.polyfit(amps, ticks * TS, 1)
    assert ms.slope_ms_per_deg == pytest.approx(ref_b * 1e3, rel=1e-9)
    assert ms.intercept_ms == pytest.approx(ref_a * 1e3, rel=1e-9)
    # the first seven lie on an exact line: 2/90 s per deg = 22.2 ms/deg
    exact = main_sequence(None, _result({"left": _with_saccades(n, spans[:7])}, n))
    assert exact.slope_ms_per_deg == pytest.approx(2 / 90 * 1e3, rel=1e-9)
    assert exact.intercept_ms == pytest.approx((3 * TS - 2 * 2 / 90) * 1e3, rel=1e-9)
    assert exact.duration_r2 == pytest.approx(1.0)
    assert ms.vmax_deg_s == pytest.approx(v, rel=1e-4)
    assert ms.c_deg == pytest.approx(c, rel=1e-4)


def test_main_sequence_guards_few_saccades_and_one_still_under_way():
    n = 200
    one = main_sequence(None, _result({"left": _with_saccades(n, [(20, 4, 5.0, 80.0)])}, n))
    assert one.n == 1
    assert one.slope_ms_per_deg is None and one.vmax_deg_s is None
    two = _with_saccades(n, [(20, 4, 5.0, 80.0), (100, 6, 10.0, 120.0)])
    ms = main_sequence(None, _result({"left": two}, n))
    assert ms.n == 2 and ms.slope_ms_per_deg == pytest.approx(2 * TS / 5 * 1e3)
    assert ms.vmax_deg_s is None  # too few for the exponential
    two.mode[190:] = Mode.SACCADE.value  # the run ends in a saccade: not counted
    assert main_sequence(None, _result({"left": two}, n)).n == 2
    none = main_sequence(None, _result({"left": _fixed(n, 0.0, 0.0)}, n))
    assert none.n == 0 and none.intercept_ms is None and none.c_deg is None


def test_inter_saccade_intervals_of_known_onsets():
    n = 400
    onsets = [10, 40, 100, 130, 250]  # intervals 1, 2, 1, 4 s
    left = _with_saccades(n, [(k, 3, 4.0, 60.0) for k in onsets])
    right = _with_saccades(n, [(50, 3, 4.0, 60.0)])  # one saccade: no interval
    per, pooled = saccade_intervals(None, _result({"left": left, "right": right}, n))
    iv = np.array([1.0, 2.0, 1.0, 4.0])
    s = per["left"]
    assert s.n == 4
    assert s.intervals_s == pytest.approx(iv.tolist())
    assert s.mean_s == pytest.approx(2.0)
    assert s.median_s == pytest.approx(1.5)
    assert s.min_s == pytest.approx(1.0)
    assert s.cv == pytest.approx(np.std(iv, ddof=1) / 2.0)
    assert per["right"].n == 0 and per["right"].mean_s is None and per["right"].cv is None
    assert pooled.n == 4 and pooled.mean_s == pytest.approx(2.0)


# ------------------------------------------------------------------ detection
def _det(tick: int, eye: str = "left") -> Transition:
    return Transition(tick, tick * TS, eye, "scan", "smooth_pursuit", "detected_track")


def test_detection_of_a_target_appearing_at_a_known_time():
    """The search target steps up from -85 deg (below every image) to 0 deg at t = 30 s, at
    azimuth -110 +- 5 deg: detectable from tick 900; an eye already looking there has it in
    view then; it is detected when the eye's detection transition fires."""
    sc = _scenario()
    n = 1200
    az = float(sc.targets[0].azimuth.sample(np.array([30.0]))[0][0])
    left, right = _fixed(n, math.degrees(az), 0.0), _fixed(n, 90.0, 0.0)
    res = _result({"left": left, "right": right}, n, [_det(500), _det(912)])
    (d,) = detection_times(sc, res)
    assert d.detectable
    assert d.detectable_s == pytest.approx(30.0)
    assert d.in_view_s == pytest.approx(30.0)
    assert d.detected_s == pytest.approx(912 * TS)  # the tick-500 detection saw nothing
    assert d.latency_s == pytest.approx(912 * TS - 30.0)
    assert d.in_view_latency_s == pytest.approx(0.0)
    assert d.detected_by == "left"
    # looking elsewhere until tick 1000 and detecting nothing: in view late, never detected
    left.pan[:1000] = math.radians(60.0)
    (d,) = detection_times(sc, _result({"left": left, "right": right}, n))
    assert d.in_view_s == pytest.approx(1000 * TS)
    assert d.detected_s is None and d.latency_s is None and d.detected_by is None


def test_a_target_never_detectable_and_one_present_from_the_start():
    sc = _scenario(eyes=1)
    low = dataclasses.replace(
        sc.targets[0],
        elevation=dataclasses.replace(sc.targets[0].elevation, step_rad=0.0),
    )
    n = 1200
    res = _result({"left": _fixed(n, -110.0, -46.0)}, n, [_det(1000)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (d,) = detection_times(dataclasses.replace(sc, targets=(low,)), res)
        m = research_metrics(dataclasses.replace(sc, targets=(low,)), res)
    assert not d.detectable and d.detectable_s is None and d.latency_s is None
    assert d.in_view_s is None and d.detected_s is None
    assert m["target_detectable"] is False and m["detection_latency_s"] is None
    # a still target ahead from t = 0, an eye starting on it (in pursuit): detected at 0
    ahead = dataclasses.replace(
        sc.targets[0],
        azimuth=dataclasses.replace(sc.targets[0].azimuth, amplitude_rad=0.0, center_rad=0.0),
        elevation=dataclasses.replace(sc.targets[0].elevation, start_rad=0.0, step_rad=0.0),
    )
    sc2 = dataclasses.replace(sc, targets=(ahead, low))
    (d0, d1) = detection_times(sc2, _result({"left": _fixed(n, 0.0, 0.0, Mode.SMOOTH_PURSUIT)}, n))
    assert d0.detectable_s == 0.0 and d0.in_view_s == 0.0 and d0.detected_s == 0.0
    assert d0.latency_s == 0.0
    assert not d1.detectable


def test_detectable_means_seen_from_the_clipped_pose():
    """Inside the unit's range a direction is detectable; beyond the tilt range by less than
    half the vertical field of view too; by more, not."""
    sc = _scenario(eyes=1)
    geom = eye_geometry(sc)["left"]
    half_v = geom.fov_rad[1] / 2
    lo = geom.tilt_range[0]
    base = sc.targets[0]
    n = 30
    for el, expect in ((lo - half_v + 0.01, True), (lo - half_v - 0.01, False)):
        tgt = dataclasses.replace(
            base,
            azimuth=dataclasses.replace(base.azimuth, amplitude_rad=0.0, center_rad=0.3),
            elevation=dataclasses.replace(base.elevation, start_rad=el, step_rad=0.0),
            range_m=1e4,  # far: the eye's offset from the head centre does not matter
        )
        (d,) = detection_times(
            dataclasses.replace(sc, targets=(tgt,)), _result({"left": _fixed(n, 0.0, 0.0)}, n)
        )
        assert d.detectable is expect


# ------------------------------------------------------------------ the flat record
def test_research_metrics_is_a_flat_record_of_scalars():
    sc = _scenario()
    n = 100
    res = _result(
        {"left": _fixed(n, 0.0, 0.0), "right": _with_saccades(n, [(10, 3, 4.0, 50.0)])}, n
    )
    m = research_metrics(sc, res)
    assert all(v is None or isinstance(v, bool | int | float | str) for v in m.values())
    json.dumps(m)
    for key in (
        "detection_latency_s",
        "coverage_per_s_union",
        "coverage_per_s_left",
        "coverage_cumulative_union",
        "coverage_instant_right",
        "binocular_overlap_mean",
        "binocular_overlap_scan_mean",
        "main_sequence_slope_ms_per_deg",
        "main_sequence_vmax_deg_s",
        "isi_mean_s",
        "isi_cv_left",
        "saccades_n_right",
    ):
        assert key in m
    assert m["saccades_n"] == 1 and m["saccades_n_right"] == 1
    import pyarrow as pa

    table = pa.Table.from_pylist([m, m])
    assert table.num_rows == 2


# ------------------------------------------------------------------ real runs
@pytest.fixture(scope="module")
def search_runs():
    out = {}
    for name in ("chameleon", "owl"):
        sc = oculomotor.load_scenario(SEARCH / f"search-{name}.toml")
        res = oculomotor.simulate(sc, stream=None)
        out[name] = research_metrics(sc, res)
    return out


def test_search_owl_overlaps_more_and_the_chameleon_covers_more(search_runs):
    cham, owl = search_runs["chameleon"], search_runs["owl"]
    assert owl["binocular_overlap_mean"] > cham["binocular_overlap_mean"]
    assert owl["binocular_overlap_scan_mean"] > 0.9 > 0.3 > cham["binocular_overlap_scan_mean"]
    assert cham["coverage_per_s_union"] > 1.3 * owl["coverage_per_s_union"]


def test_search_target_is_detected_within_30_s_of_appearing(search_runs):
    for m in search_runs.values():
        assert m["target_detectable_s"] == pytest.approx(30.0)
        assert m["detection_latency_s"] is not None
        assert 0.0 <= m["detection_latency_s"] < 30.0
