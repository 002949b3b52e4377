"""Binocular range: rays through a known point meet there; with the paper's head (two units
side by side, facing forward) and measurement noise on, the range of a target fixated by both
eyes is within 5 % at 1-3 m."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import oculomotor
from oculomotor.models.geometry import Ray, to_head, triangulate
from oculomotor.models.head import Mount
from oculomotor.sim.binocular import RangeSink, sight_ray

ROOT = Path(__file__).resolve().parents[1]
HEAD = ROOT / "scenarios" / "head" / "binocular-sinusoid.toml"

coord = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(coord, coord, coord, coord, coord, coord, st.floats(0.5, 5.0), st.floats(0.5, 5.0))
def test_two_rays_through_a_point_meet_there(px, py, pz, ax, ay, az, sa, sb):
    target = np.array([px, py, pz])
    a0 = target + np.array([-sa, 0.3, 0.1])
    b0 = target + np.array([0.2, -sb, -0.4]) + 0.1 * np.array([ax, ay, az])
    rays = [Ray(tuple(o), tuple((target - o) / np.linalg.norm(target - o))) for o in (a0, b0)]
    tri = triangulate(*rays)
    assert tri is not None
    np.testing.assert_allclose(tri.point, target, atol=1e-9)
    assert tri.miss_m < 1e-9 and tri.range_m == pytest.approx(float(np.linalg.norm(target)))


def test_parallel_rays_and_points_behind_give_no_range():
    a = Ray((0.0, 0.1, 0.0), (1.0, 0.0, 0.0))
    assert triangulate(a, Ray((0.0, -0.1, 0.0), (1.0, 0.0, 0.0))) is None
    # diverging: the lines meet behind the eyes (negative ray parameters)
    b1 = Ray((0.0, 0.1, 0.0), (1.0, 0.1, 0.0))
    b2 = Ray((0.0, -0.1, 0.0), (1.0, -0.1, 0.0))
    assert triangulate(b1, b2) is None


def test_the_mount_rotation_round_trips():
    m = Mount((0.0, 0.05, 0.0), (math.radians(80.0), math.radians(-10.0)))
    v = (0.3, -0.2, 0.9)
    np.testing.assert_allclose(to_head(m, m.to_unit(*v)), v, atol=1e-12)


def test_a_ray_from_the_image_points_at_the_target():
    m = Mount((0.02, -0.1, 0.05), (math.radians(-30.0), 0.0))
    target = (2.0, 0.4, -0.3)
    d = m.sight(target)
    assert d is not None
    pan, tilt = 0.05, -0.02
    dpsi, dth = oculomotor.models.kinematics.k_im_xyz(pan, tilt, *d)
    ray = sight_ray(m, pan, tilt, dpsi, dth)
    to_t = np.asarray(target) - np.asarray(m.position_m)
    np.testing.assert_allclose(ray.direction, to_t / np.linalg.norm(to_t), atol=1e-12)


@pytest.mark.parametrize("range_m", [1.0, 2.0, 3.0])
def test_range_within_five_percent_in_the_papers_geometry(range_m, default_law_cache):
    sc = oculomotor.load_scenario(HEAD)
    (target,) = sc.targets
    # a slow target both eyes pursue, at the given range, with measurement noise on
    slow = dataclasses.replace(target.azimuth, frequency_hz=0.2)
    sc = dataclasses.replace(
        sc,
        duration_s=4.0,
        targets=(dataclasses.replace(target, azimuth=slow, range_m=range_m),),
        camera=dataclasses.replace(sc.camera, noise_rad=math.radians(0.02)),
    )
    sink = RangeSink()
    res = oculomotor.simulate(sc, sinks=[sink], stream=None)
    assert len(sink.ticks) >= 0.9 * len(res.t)  # both eyes see it nearly all the time
    rmse = sink.rmse_m()
    assert rmse is not None and rmse <= 0.05 * range_m, (range_m, rmse)


def test_range_sink_read_every_tick_or_at_the_end_gives_the_same_lists():
    """The sink triangulates the ticks it kept when its lists are read: read after every
    tick (each tick triangulated at once) or once at the end, the lists are the same, and
    equal the run's own."""

    class Eager(RangeSink):
        def on_tick(self, tick) -> None:
            super().on_tick(tick)
            _ = self.ticks

    sc = oculomotor.load_scenario(HEAD)
    eager, lazy = Eager(), RangeSink()
    res = oculomotor.simulate(sc, sinks=[eager, lazy], stream=None)
    assert len(lazy._pending) > 100  # kept, not yet triangulated
    for name in ("ticks", "estimate_m", "truth_m", "miss_m"):
        assert getattr(eager, name) == getattr(lazy, name), name
    assert len(lazy.ticks) > 100
    np.testing.assert_array_equal(res.range_estimate_m, lazy.estimate_m)
    np.testing.assert_array_equal(res.range_ticks, lazy.ticks)
