"""The geometry module: angles and directions invert each other, each vectorised function
equals its scalar twin, the angles that centre a point on an eye's line of sight are that
line's angles, two rays through a point meet there, and the forward/backward component has
the signs and values of known poses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import TILT_LIMIT, finite, pans, poses, tilts

from oculomotor.models import geometry as geo
from oculomotor.models.head import Mount

SETTINGS = settings(max_examples=300, deadline=None, derandomize=True)
ULP = 4 * np.finfo(float).eps


def mounts() -> st.SearchStrategy[Mount]:
    """Mounts anywhere within 0.5 m of the head's centre, resting in any direction whose
    elevation is within +-80 deg."""
    pos = st.tuples(finite(-0.5, 0.5), finite(-0.5, 0.5), finite(-0.5, 0.5))
    rest = st.tuples(pans(), finite(-1.4, 1.4))
    return st.builds(Mount, pos, rest)


def _numpy_trig_is_libm() -> bool:
    """Whether ``np.cos``/``np.sin`` round as ``math.cos``/``math.sin`` do on this machine
    (NumPy's AVX-512 loops may not): the exact agreement of the twins rests on it."""
    x = np.random.default_rng(0).uniform(-7.0, 7.0, 10_000)
    return bool(
        np.array_equal(np.cos(x), [math.cos(v) for v in x])
        and np.array_equal(np.sin(x), [math.sin(v) for v in x])
    )


exact_twins = pytest.mark.skipif(
    not _numpy_trig_is_libm(), reason="NumPy's cos/sin round differently from math's here"
)


# ------------------------------------------------------------------ angles <-> direction
@SETTINGS
@given(poses(), finite(1e-3, 1e3))
def test_angles_of_a_direction_are_its_pose(pose, scale):
    pan, tilt = pose
    d = geo.direction(pan, tilt)
    assert math.fsum(c * c for c in d) == pytest.approx(1.0, abs=ULP)
    p, t = geo.angles(*(scale * c for c in d))
    assert p == pytest.approx(pan, abs=1e-12) and t == pytest.approx(tilt, abs=1e-12)
    pa, ta = geo.angles_array(scale * geo.direction_array([pan], [tilt]))
    assert pa[0] == pytest.approx(pan, abs=1e-12) and ta[0] == pytest.approx(tilt, abs=1e-12)


@SETTINGS
@given(finite(-50.0, 50.0), finite(-50.0, 50.0), finite(-50.0, 50.0))
def test_direction_of_the_angles_of_a_vector_is_that_vector_made_unit(x, y, z):
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-6:
        return
    d = geo.direction(*geo.angles(x, y, z))
    np.testing.assert_allclose(d, (x / n, y / n, z / n), atol=1e-12)


def test_direction_follows_the_conventions():
    assert geo.direction(0.0, 0.0) == (1.0, 0.0, 0.0)  # the camera looks along X
    assert geo.direction(0.3, 0.0)[1] > 0.0  # pan positive: left (+Y)
    assert geo.direction(0.0, 0.3)[2] > 0.0  # tilt positive: up (+Z)
    np.testing.assert_allclose(geo.direction(math.pi / 2, 0.0), (0.0, 1.0, 0.0), atol=1e-16)
    np.testing.assert_allclose(geo.spherical_point(0.0, math.pi / 2, 2.0), (0, 0, 2), atol=1e-15)


# ------------------------------------------------------------------ scalar == vectorised
pose_lists = st.lists(poses(), min_size=1, max_size=20)


@exact_twins
@SETTINGS
@given(pose_lists, finite(0.1, 10.0), mounts())
def test_each_vectorised_function_equals_its_scalar_twin_exactly(ps, r, mount):
    pan = np.array([p for p, _ in ps])
    tilt = np.array([t for _, t in ps])
    assert geo.direction_array(pan, tilt).tolist() == [list(geo.direction(*p)) for p in ps]
    assert geo.spherical_point_array(pan, tilt, r).tolist() == [
        list(geo.spherical_point(p, t, r)) for p, t in ps
    ]
    assert geo.frame_rows_array(pan, tilt).tolist() == [
        [list(row) for row in geo.frame_rows(*p)] for p in ps
    ]
    assert geo.forward_component_array(mount, pan, tilt).tolist() == [
        geo.forward_component(mount, *p) for p in ps
    ]
    v = r * geo.direction_array(tilt, pan)  # some vectors
    cam = geo.to_camera_array(pan, tilt, v)
    assert np.column_stack(cam).tolist() == [
        list(geo.to_camera(p, t, *vk)) for (p, t), vk in zip(ps, v.tolist(), strict=True)
    ]


@SETTINGS
@given(st.lists(st.tuples(*(finite(-10.0, 10.0),) * 3), min_size=1, max_size=20), mounts())
def test_vectorised_angles_and_frames_agree_with_their_twins_to_rounding(vs, mount):
    # np.hypot and math.hypot round differently now and then, and a matrix product may too
    v = np.array(vs)
    pan, tilt = geo.angles_array(v)
    u = geo.to_unit_array(mount, v)
    for k, (x, y, z) in enumerate(vs):
        if x == y == z == 0.0:
            continue
        p, t = geo.angles(x, y, z)
        assert pan[k] == pytest.approx(p, abs=ULP) and tilt[k] == pytest.approx(t, abs=ULP)
        np.testing.assert_allclose(u[k], geo.to_unit(mount, x, y, z), atol=1e-13)


# ------------------------------------------------------------------ a mount's frames
@SETTINGS
@given(mounts(), finite(-3.0, 3.0), finite(-3.0, 3.0), finite(-3.0, 3.0))
def test_to_head_undoes_to_unit_and_the_rest_direction_is_the_units_x(mount, x, y, z):
    np.testing.assert_allclose(
        geo.to_head(mount, geo.to_unit(mount, x, y, z)), (x, y, z), atol=1e-12
    )
    az, el = mount.rest_rad
    np.testing.assert_allclose(
        geo.to_head(mount, (1.0, 0.0, 0.0)), geo.direction(az, el), atol=1e-15
    )
    assert geo.frame_matrix(mount) @ geo.frame_matrix(mount).T == pytest.approx(
        np.eye(3), abs=1e-15
    )
    assert mount.to_unit(x, y, z) == geo.to_unit(mount, x, y, z)  # the methods are these


@SETTINGS
@given(mounts(), poses(), finite(0.05, 20.0))
def test_unit_angles_of_a_point_on_the_gaze_are_the_gazes_angles(mount, pose, r):
    pan, tilt = pose
    g = geo.gaze(mount, pan, tilt)
    point = tuple(p + r * c for p, c in zip(mount.position_m, g, strict=True))
    p, t = geo.unit_angles(mount, point)  # type: ignore[misc]
    assert p == pytest.approx(pan, abs=1e-9) and t == pytest.approx(tilt, abs=1e-9)


def test_unit_angles_at_the_eye_are_none():
    m = Mount((0.1, 0.2, 0.3), (1.0, 0.2))
    assert geo.unit_angles(m, (0.1, 0.2, 0.3)) is None and geo.sight(m, m.position_m) is None


# ------------------------------------------------------------------ rays
coord = finite(-3.0, 3.0)


@SETTINGS
@given(st.tuples(coord, coord, coord), mounts(), mounts())
def test_two_rays_that_meet_triangulate_to_the_meeting_point(target, a, b):
    rays = []
    for m in (a, b):
        v = np.subtract(target, m.position_m)
        n = float(np.linalg.norm(v))
        if n < 0.05:
            return
        rays.append(geo.Ray(m.position_m, tuple(v / n)))
    cos = abs(float(np.dot(rays[0].direction, rays[1].direction)))
    tri = geo.triangulate(*rays)
    if cos > 1 - 1e-6:  # (nearly) the same line: no point to give
        return
    assert tri is not None
    np.testing.assert_allclose(tri.point, target, atol=1e-6)
    assert tri.miss_m < 1e-6
    assert tri.range_m == pytest.approx(math.dist(target, (0, 0, 0)), abs=1e-6)


def test_parallel_rays_and_rays_meeting_behind_give_no_triangulation():
    assert (
        geo.triangulate(geo.Ray((0, 0.1, 0), (1, 0, 0)), geo.Ray((0, -0.1, 0), (1, 0, 0))) is None
    )
    s = 1 / math.sqrt(2)
    # the lines cross at (-1, 0, 0), behind both origins
    assert geo.triangulate(geo.Ray((0, 1, 0), (s, s, 0)), geo.Ray((0, -1, 0), (s, -s, 0))) is None


@SETTINGS
@given(mounts(), poses(), finite(0.9, 20.0))  # mounts are within 0.87 m
def test_the_point_at_range_is_that_far_out_on_the_ray(mount, pose, r):
    ray = geo.Ray(mount.position_m, geo.gaze(mount, *pose))
    p = geo.point_at_range(ray, r)
    assert math.dist(p, (0, 0, 0)) == pytest.approx(r, rel=1e-12)
    s = math.dist(p, ray.origin)
    np.testing.assert_allclose(p, np.add(ray.origin, s * np.asarray(ray.direction)), atol=1e-12)


def test_the_point_at_range_when_the_ray_passes_farther_out():
    ray = geo.Ray((0.0, 5.0, 0.0), (1.0, 0.0, 0.0))  # never within 5 m of the centre
    assert geo.point_at_range(ray, 2.0) == (2.0, 5.0, 0.0)  # 2 m along the ray instead


# ------------------------------------------------------------------ forward component
FORWARD = Mount()
LEFT = Mount((0.02, 0.04, 0.0), (math.radians(80), 0.0))  # a chameleon's left eye


@pytest.mark.parametrize(
    "mount,pan_deg,tilt_deg,value",
    [
        (FORWARD, 0, 0, 1.0),  # straight ahead
        (FORWARD, 180, 0, -1.0),  # straight behind
        (FORWARD, 90, 0, 0.0),  # sideways
        (FORWARD, -90, 0, 0.0),
        (FORWARD, 0, 60, 0.5),  # looking up by 60 deg
        (FORWARD, 0, 90, 0.0),  # the zenith
        (LEFT, -80, 0, 1.0),  # the lateral eye turned to the front
        (LEFT, 10, 0, 0.0),  # looking straight out to the left
        (LEFT, 100, 0, -1.0),  # turned to the back
        (Mount(rest_rad=(0.0, 0.5)), 0, -math.degrees(0.5), 1.0),  # a tilted unit, levelled
    ],
)
def test_forward_component_of_known_poses(mount, pan_deg, tilt_deg, value):
    pan, tilt = math.radians(pan_deg), math.radians(tilt_deg)
    assert geo.forward_component(mount, pan, tilt) == pytest.approx(value, abs=1e-12)
    assert geo.forward_component_array(mount, [pan], [tilt])[0] == pytest.approx(value, abs=1e-12)


@SETTINGS
@given(mounts(), pans(), tilts(TILT_LIMIT))
def test_forward_component_is_the_cosine_of_the_angle_to_forward(mount, pan, tilt):
    f = geo.forward_component(mount, pan, tilt)
    az, el = geo.angles(*geo.gaze(mount, pan, tilt))  # head-frame direction of the gaze
    assert f == pytest.approx(math.cos(az) * math.cos(el), abs=1e-12)
    assert -1.0 <= f <= 1.0
