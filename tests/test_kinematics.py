"""Kinematics: rotations, image errors, inverse kinematics, pinhole camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import TILT_LIMIT, directions, finite, image_errors, pans, poses, tilts

from oculomotor.errors import ConfigError
from oculomotor.models.kinematics import (
    Pinhole,
    angles_from_direction,
    angles_from_xyz,
    camera_to_world,
    camera_to_world_tuple,
    direction_from_angles,
    direction_tuple,
    ik,
    k_im,
    k_im_xyz,
    line_of_sight,
    line_of_sight_tuple,
    point_from_az_el_range,
    rot_y,
    rot_z,
    target_angles,
    wrap_angle,
)

TOL = 1e-12
E_X = np.array([1.0, 0.0, 0.0])


def angle_diff(a: float, b: float) -> float:
    """Absolute difference of two angles modulo 2 pi."""
    return abs(wrap_angle(a - b))


# --- rotations --------------------------------------------------------------------------


@given(finite(-10.0, 10.0))
def test_elementary_rotations_are_proper_orthonormal(a: float) -> None:
    for R in (rot_y(a), rot_z(a)):
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


def test_elementary_rotations_are_right_handed() -> None:
    q = math.pi / 2
    np.testing.assert_allclose(rot_z(q) @ E_X, [0.0, 1.0, 0.0], atol=1e-15)  # X -> Y
    np.testing.assert_allclose(rot_y(q) @ E_X, [0.0, 0.0, -1.0], atol=1e-15)  # X -> -Z
    np.testing.assert_allclose(rot_y(q) @ [0.0, 0.0, 1.0], E_X, atol=1e-15)  # Z -> X


@given(finite(-10.0, 10.0), finite(-10.0, 10.0))
def test_camera_to_world_is_pan_then_negative_tilt(pan: float, tilt: float) -> None:
    R = camera_to_world(pan, tilt)
    np.testing.assert_allclose(R, rot_z(pan) @ rot_y(-tilt), atol=1e-15)
    # Independent check: intrinsic Z-Y Euler angles.
    ref = Rotation.from_euler("ZY", [pan, -tilt]).as_matrix()
    np.testing.assert_allclose(R, ref, atol=1e-14)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


@given(finite(-10.0, 10.0), finite(-10.0, 10.0))
def test_direction_from_angles_is_optical_axis(pan: float, tilt: float) -> None:
    d = direction_from_angles(pan, tilt)
    np.testing.assert_allclose(d, camera_to_world(pan, tilt) @ E_X, atol=1e-15)
    assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-15)


def test_positive_angles_look_left_and_up() -> None:
    assert direction_from_angles(0.3, 0.0)[1] > 0.0  # pan left
    assert direction_from_angles(0.0, 0.3)[2] > 0.0  # tilt up
    # The camera's image-left axis (+Y) stays horizontal and points left of the optical axis.
    R = camera_to_world(0.0, 0.5)
    np.testing.assert_allclose(R[:, 1], [0.0, 1.0, 0.0], atol=1e-15)
    assert R[2, 2] > 0.0  # image-up has a positive world Z component


# --- angles <-> directions ----------------------------------------------------------------


@given(pans(), finite(-1.5, 1.5), finite(1e-3, 1e3))
def test_angles_from_direction_inverts_direction_from_angles(
    pan: float, tilt: float, scale: float
) -> None:
    p, t = angles_from_direction(scale * direction_from_angles(pan, tilt))
    assert angle_diff(p, pan) <= TOL
    assert abs(t - tilt) <= TOL


def test_angles_from_direction_rejects_zero_and_bad_input() -> None:
    with pytest.raises(ValueError):
        angles_from_direction(np.zeros(3))
    with pytest.raises(ValueError):
        angles_from_direction(np.array([1.0, math.nan, 0.0]))
    with pytest.raises(ValueError):
        angles_from_direction(np.ones(2))


@given(finite(-100.0, 100.0))
def test_wrap_angle_range_and_equivalence(a: float) -> None:
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    k = (a - w) / (2 * math.pi)
    assert k == pytest.approx(round(k), abs=1e-9)
    arr = wrap_angle(np.array([a, a + 1.0]))
    assert arr.shape == (2,)
    assert arr[0] == pytest.approx(w, abs=1e-12)


def test_wrap_angle_boundaries() -> None:
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-0.5) == -0.5


# --- image errors and inverse kinematics -------------------------------------------------


@given(poses(), directions())
def test_ik_of_k_im_is_global_error(pose: tuple[float, float], d: np.ndarray) -> None:
    pan, tilt = pose
    D_psi, D_theta = ik(*k_im(pan, tilt, d), pan, tilt)
    pan_t, tilt_t = angles_from_direction(d)
    assert -math.pi < D_psi <= math.pi
    assert angle_diff(D_psi, pan_t - pan) <= TOL
    assert abs(D_theta - (tilt_t - tilt)) <= TOL


@given(poses(), image_errors())
def test_k_im_of_target_angles_returns_image_error(
    pose: tuple[float, float], err: tuple[float, float]
) -> None:
    pan, tilt = pose
    d_psi, d_theta = err
    w = direction_from_angles(*target_angles(d_psi, d_theta, pan, tilt))
    got_psi, got_theta = k_im(pan, tilt, w)
    assert angle_diff(got_psi, d_psi) <= TOL
    assert abs(got_theta - d_theta) <= TOL


@given(poses())
def test_zero_image_error_means_target_on_axis(pose: tuple[float, float]) -> None:
    pan, tilt = pose
    pan_t, tilt_t = target_angles(0.0, 0.0, pan, tilt)
    assert angle_diff(pan_t, pan) <= TOL
    assert abs(tilt_t - tilt) <= TOL
    assert ik(0.0, 0.0, pan, tilt) == pytest.approx((0.0, 0.0), abs=TOL)
    d_psi, d_theta = k_im(pan, tilt, camera_to_world(pan, tilt) @ E_X)
    assert abs(d_psi) <= TOL
    assert abs(d_theta) <= TOL


@given(finite(-1.5, 1.5), finite(-1.5, 1.5))
def test_k_im_at_home_pose_is_world_angles(az: float, el: float) -> None:
    d_psi, d_theta = k_im(0.0, 0.0, direction_from_angles(az, el))
    assert d_psi == pytest.approx(az, abs=TOL)
    assert d_theta == pytest.approx(el, abs=TOL)


def test_k_im_signs_follow_image_axes() -> None:
    pan, tilt = 0.4, 0.2
    left = direction_from_angles(pan + 0.1, tilt)
    up = direction_from_angles(pan, tilt + 0.1)
    assert k_im(pan, tilt, left)[0] > 0.0
    assert k_im(pan, tilt, up)[1] == pytest.approx(0.1, abs=TOL)


@given(pans(), tilts(), image_errors())
def test_ik_pan_error_is_shortest(pan: float, tilt: float, err: tuple[float, float]) -> None:
    D_psi, _ = ik(err[0], err[1], pan, tilt)
    assert -math.pi < D_psi <= math.pi


# --- points ------------------------------------------------------------------------------


@given(pans(), tilts(), finite(0.01, 100.0))
def test_point_from_az_el_range(az: float, el: float, r: float) -> None:
    p = point_from_az_el_range(az, el, r)
    assert p.shape == (3,)
    assert np.linalg.norm(p) == pytest.approx(r, rel=1e-14)
    a, e = angles_from_direction(p)
    assert angle_diff(a, az) <= TOL
    assert abs(e - el) <= TOL


def test_point_from_az_el_range_vectorised() -> None:
    az = np.array([0.0, 0.5, -1.0])
    el = np.array([0.0, 0.2, 0.3])
    p = point_from_az_el_range(az, el, 2.0)
    assert p.shape == (3, 3)
    for i in range(3):
        np.testing.assert_allclose(p[i], 2.0 * direction_from_angles(az[i], el[i]), atol=1e-15)


@given(directions(), st.tuples(finite(-5, 5), finite(-5, 5), finite(-5, 5)))
def test_line_of_sight(d: np.ndarray, eye: tuple[float, float, float]) -> None:
    e = np.array(eye)
    u = line_of_sight(e, e + d)
    assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(u, d / np.linalg.norm(d), atol=1e-9)


def test_line_of_sight_coincident_raises() -> None:
    with pytest.raises(ValueError):
        line_of_sight(np.ones(3), np.ones(3))


# --- pinhole -----------------------------------------------------------------------------

CAM = Pinhole(width_px=640, height_px=480, fov_h_rad=math.radians(60.0))


def test_pinhole_intrinsics() -> None:
    cam = Pinhole(200, 100, math.pi / 2)
    assert cam.focal_px == pytest.approx(100.0)
    assert cam.fov_v_rad == pytest.approx(2 * math.atan(0.5))
    assert CAM.fov_v_rad < CAM.fov_h_rad


def test_pinhole_centre_is_zero_angles() -> None:
    assert CAM.pixel_from_angles(0.0, 0.0) == pytest.approx((320.0, 240.0), abs=1e-12)
    assert CAM.angles_from_pixel(320.0, 240.0) == pytest.approx((0.0, 0.0), abs=1e-15)
    np.testing.assert_allclose(CAM.camera_dir_from_pixel(320.0, 240.0), E_X, atol=1e-15)


def test_pinhole_axes() -> None:
    # Positive d_psi (left) is towards u = 0; positive d_theta (up) is towards v = 0.
    u, v = CAM.pixel_from_angles(0.1, 0.0)
    assert u < 320.0
    assert v == pytest.approx(240.0)
    u, v = CAM.pixel_from_angles(0.0, 0.1)
    assert v < 240.0
    assert u == pytest.approx(320.0)
    assert CAM.pixel_from_angles(CAM.fov_h_rad / 2, 0.0)[0] == pytest.approx(0.0, abs=1e-9)
    assert CAM.pixel_from_angles(0.0, -CAM.fov_v_rad / 2)[1] == pytest.approx(480.0, abs=1e-9)


@given(finite(0.0, 640.0), finite(0.0, 480.0))
def test_pinhole_pixel_direction_round_trip(u: float, v: float) -> None:
    c = CAM.camera_dir_from_pixel(u, v)
    assert np.linalg.norm(c) == pytest.approx(1.0, abs=1e-15)
    assert CAM.pixel_from_camera_dir(c) == pytest.approx((u, v), abs=1e-9)
    assert CAM.pixel_from_angles(*CAM.angles_from_pixel(u, v)) == pytest.approx((u, v), abs=1e-9)


@given(image_errors(1.2))
def test_pinhole_angles_pixel_round_trip(err: tuple[float, float]) -> None:
    u, v = CAM.pixel_from_angles(*err)
    d_psi, d_theta = CAM.angles_from_pixel(u, v)
    assert d_psi == pytest.approx(err[0], abs=1e-12)
    assert d_theta == pytest.approx(err[1], abs=1e-12)


def test_pinhole_behind_camera_raises() -> None:
    with pytest.raises(ValueError):
        CAM.pixel_from_camera_dir(np.array([0.0, 1.0, 0.0]))
    with pytest.raises(ValueError):
        CAM.pixel_from_camera_dir(np.array([-1.0, 0.0, 0.0]))
    with pytest.raises(ValueError):
        CAM.pixel_from_angles(math.pi, 0.0)


def test_in_view_edges() -> None:
    eps = 1e-9
    h, v = CAM.fov_h_rad / 2, CAM.fov_v_rad / 2
    assert CAM.in_view(0.0, 0.0)
    for sign in (1.0, -1.0):
        assert CAM.in_view(sign * (h - eps), 0.0)
        assert not CAM.in_view(sign * (h + eps), 0.0)
        assert CAM.in_view(0.0, sign * (v - eps))
        assert not CAM.in_view(0.0, sign * (v + eps))
    # Corner: the pixel (0, 0) direction is in view, slightly further out is not.
    psi_c, theta_c = CAM.angles_from_pixel(0.0 + 1e-6, 0.0 + 1e-6)
    assert CAM.in_view(psi_c, theta_c)
    assert not CAM.in_view(psi_c + 1e-6, theta_c + 1e-6)
    assert not CAM.in_view(math.pi, 0.0)  # straight behind
    assert not CAM.in_view(math.pi / 2, 0.0)  # in the image plane


@given(image_errors(1.5))
def test_in_view_agrees_with_projection(err: tuple[float, float]) -> None:
    c = direction_from_angles(*err)
    if c[0] <= 0.0:
        assert not CAM.in_view(*err)
        return
    u, v = CAM.pixel_from_camera_dir(c)
    assert CAM.in_view(*err) == (0.0 <= u <= 640.0 and 0.0 <= v <= 480.0)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"width_px": 0, "height_px": 480, "fov_h_rad": 1.0}, "width_px"),
        ({"width_px": 640.0, "height_px": 480, "fov_h_rad": 1.0}, "width_px"),
        ({"width_px": True, "height_px": 480, "fov_h_rad": 1.0}, "width_px"),
        ({"width_px": 640, "height_px": -1, "fov_h_rad": 1.0}, "height_px"),
        ({"width_px": 640, "height_px": 480, "fov_h_rad": 0.0}, "fov_h_rad"),
        ({"width_px": 640, "height_px": 480, "fov_h_rad": math.pi}, "fov_h_rad"),
        ({"width_px": 640, "height_px": 480, "fov_h_rad": math.nan}, "fov_h_rad"),
    ],
)
def test_pinhole_rejects_bad_arguments(kwargs: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError) as info:
        Pinhole(**kwargs)  # type: ignore[arg-type]
    assert info.value.key == key
    assert key in str(info.value)


@given(finite(-100.0, 100.0), finite(-1e-12, 1e-12))
def test_wrap_angle_never_leaves_interval_near_boundary(k: float, eps: float) -> None:
    for a in (math.pi + eps, -math.pi + eps, round(k) * 2 * math.pi + math.pi + eps):
        w = wrap_angle(a)
        assert -math.pi < w <= math.pi
        warr = wrap_angle(np.array([a]))
        assert -math.pi < warr[0] <= math.pi


# --- the fast scalar code against the numpy-matrix formulation ---------------------------
#
# The per-tick functions are written out on floats.  The reference below is the formulation
# they replaced: 3x3 rotation matrices, ``np.asarray``, ``np.linalg.norm``.  Directions are
# kept away from the poles (|elevation| <= TILT_LIMIT in the frame where the azimuth is
# taken), where the azimuth is ill-conditioned; wrapped pan errors are compared modulo
# 2 pi, since at the +-pi cut either side is the same angle.


def ref_rotation(pan: float, tilt: float) -> np.ndarray:
    """Camera-to-world rotation, ``rot_z(pan) @ rot_y(-tilt)`` expanded."""
    cp, sp = math.cos(pan), math.sin(pan)
    ct, st = math.cos(tilt), math.sin(tilt)
    return np.array([[cp * ct, -sp, -cp * st], [sp * ct, cp, -sp * st], [st, 0.0, ct]])


def ref_direction(pan: float, tilt: float) -> np.ndarray:
    ct = math.cos(tilt)
    return np.array([ct * math.cos(pan), ct * math.sin(pan), math.sin(tilt)])


def ref_angles(d: object) -> tuple[float, float]:
    a = np.asarray(d, dtype=np.float64)
    assert a.shape == (3,)
    assert np.all(np.isfinite(a))
    assert np.any(a != 0.0)
    x, y, z = (float(c) for c in a)
    return math.atan2(y, x), math.atan2(z, math.hypot(x, y))


def ref_wrap(a: float) -> float:
    r = math.fmod(a, 2.0 * math.pi)
    if r > math.pi:
        return r - 2.0 * math.pi
    if r <= -math.pi:
        return r + 2.0 * math.pi
    return r


def ref_k_im(pan: float, tilt: float, d: object) -> tuple[float, float]:
    return ref_angles(ref_rotation(pan, tilt).T @ np.asarray(d, dtype=np.float64))


def ref_ik(d_psi: float, d_theta: float, pan: float, tilt: float) -> tuple[float, float]:
    pan_t, tilt_t = ref_angles(ref_rotation(pan, tilt) @ ref_direction(d_psi, d_theta))
    return ref_wrap(pan_t - pan), tilt_t - tilt


def ref_line_of_sight(eye: object, point: object) -> np.ndarray:
    v = np.asarray(point, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    return v / np.linalg.norm(v)


def ref_in_view(cam: Pinhole, d_psi: float, d_theta: float) -> bool:
    c = ref_direction(d_psi, d_theta)
    if c[0] <= 0.0:
        return False
    f = (cam.width_px / 2.0) / math.tan(cam.fov_h_rad / 2.0)
    u = cam.width_px / 2.0 - f * c[1] / c[0]
    v = cam.height_px / 2.0 - f * c[2] / c[0]
    return bool(0.0 <= u <= cam.width_px and 0.0 <= v <= cam.height_px)


def assert_pair_close(got: tuple[float, float], ref: tuple[float, float]) -> None:
    """(azimuth, elevation) pairs: floats, equal to TOL (the azimuth modulo 2 pi)."""
    assert isinstance(got, tuple)
    assert len(got) == 2
    assert all(type(g) is float for g in got)
    assert angle_diff(got[0], ref[0]) <= TOL
    assert abs(got[1] - ref[1]) <= TOL


def vector_forms(d: np.ndarray) -> list[object]:
    """The same vector as an array, a tuple and a list of floats."""
    return [d, tuple(d.tolist()), d.tolist()]


wide_pans = finite(-10.0, 10.0)  # unwrapped pan joints
any_tilts = finite(-math.pi / 2, math.pi / 2)


@given(wide_pans, finite(-10.0, 10.0))
def test_rotation_and_direction_match_reference(pan: float, tilt: float) -> None:
    R = camera_to_world(pan, tilt)
    assert R.shape == (3, 3)
    assert R.dtype == np.float64
    np.testing.assert_allclose(R, ref_rotation(pan, tilt), rtol=0.0, atol=TOL)
    np.testing.assert_allclose(camera_to_world_tuple(pan, tilt), R, rtol=0.0, atol=TOL)
    d = direction_from_angles(pan, tilt)
    assert d.shape == (3,)
    assert d.dtype == np.float64
    np.testing.assert_allclose(d, ref_direction(pan, tilt), rtol=0.0, atol=TOL)
    t = direction_tuple(pan, tilt)
    assert isinstance(t, tuple)
    assert all(type(c) is float for c in t)
    np.testing.assert_allclose(t, d, rtol=0.0, atol=TOL)


@given(directions(), st.sampled_from([1.0, -1.0, 1e-6, 1e6]))
def test_angles_from_direction_matches_reference(d: np.ndarray, scale: float) -> None:
    d = scale * d
    ref = ref_angles(d)
    for form in vector_forms(d):
        assert_pair_close(angles_from_direction(form), ref)  # type: ignore[arg-type]
    assert_pair_close(angles_from_xyz(*d.tolist()), ref)


@given(poses(), directions())
def test_k_im_matches_reference(pose: tuple[float, float], d: np.ndarray) -> None:
    pan, tilt = pose
    ref = ref_k_im(pan, tilt, d)
    assume(abs(ref[1]) <= TILT_LIMIT)
    for form in vector_forms(d):
        assert_pair_close(k_im(pan, tilt, form), ref)  # type: ignore[arg-type]
    assert_pair_close(k_im_xyz(pan, tilt, *d.tolist()), ref)


@given(wide_pans, any_tilts, finite(-math.pi, math.pi), any_tilts, finite(1e-3, 1e3))
def test_k_im_matches_reference_for_camera_frame_targets(
    pan: float, tilt: float, d_psi: float, d_theta: float, scale: float
) -> None:
    # Targets placed by their image errors, so every camera-frame azimuth gets tried.
    assume(abs(d_theta) <= TILT_LIMIT)
    w = scale * (ref_rotation(pan, tilt) @ ref_direction(d_psi, d_theta))
    ref = ref_k_im(pan, tilt, w)
    got = k_im_xyz(pan, tilt, *w.tolist())
    assert_pair_close(got, ref)
    assert k_im(pan, tilt, w) == got


@given(wide_pans, tilts(), finite(-math.pi, math.pi), any_tilts)
def test_ik_and_target_angles_match_reference(
    pan: float, tilt: float, d_psi: float, d_theta: float
) -> None:
    ref = ref_ik(d_psi, d_theta, pan, tilt)
    assume(abs(tilt + ref[1]) <= TILT_LIMIT)  # target away from the zenith and nadir
    D_psi, D_theta = ik(d_psi, d_theta, pan, tilt)
    assert type(D_psi) is float
    assert type(D_theta) is float
    assert -math.pi < D_psi <= math.pi
    assert angle_diff(D_psi, ref[0]) <= TOL
    assert abs(D_theta - ref[1]) <= TOL
    pan_t, tilt_t = target_angles(d_psi, d_theta, pan, tilt)
    assert angle_diff(pan_t, pan + ref[0]) <= TOL
    assert abs(pan_t - pan) <= math.pi + TOL  # the nearest equivalent of the target pan
    assert abs(tilt_t - (tilt + ref[1])) <= TOL


@given(poses(), image_errors())
def test_ik_matches_reference_for_image_errors(
    pose: tuple[float, float], err: tuple[float, float]
) -> None:
    pan, tilt = pose
    ref = ref_ik(*err, pan, tilt)
    assume(abs(tilt + ref[1]) <= TILT_LIMIT)
    got = ik(*err, pan, tilt)
    assert angle_diff(got[0], ref[0]) <= TOL
    assert abs(got[1] - ref[1]) <= TOL


def test_ik_past_the_zenith_pans_round() -> None:
    for d_psi in (0.0, -0.0):
        D_psi, D_theta = ik(d_psi, 0.5, 0.3, 1.4)
        assert D_psi == pytest.approx(math.pi, abs=TOL)  # -pi is wrapped to +pi
        assert -math.pi < D_psi <= math.pi
        assert 1.4 + D_theta == pytest.approx(math.pi - 1.9, abs=TOL)


@given(directions(), st.tuples(finite(-5, 5), finite(-5, 5), finite(-5, 5)))
def test_line_of_sight_matches_reference(d: np.ndarray, eye: tuple[float, float, float]) -> None:
    e = np.array(eye)
    p = e + d
    ref = ref_line_of_sight(e, p)
    for e_form, p_form in zip(vector_forms(e), vector_forms(p), strict=True):
        u = line_of_sight(e_form, p_form)  # type: ignore[arg-type]
        assert u.shape == (3,)
        assert u.dtype == np.float64
        np.testing.assert_allclose(u, ref, rtol=0.0, atol=TOL)
        t = line_of_sight_tuple(e_form, p_form)  # type: ignore[arg-type]
        assert isinstance(t, tuple)
        assert all(type(c) is float for c in t)
        np.testing.assert_allclose(t, ref, rtol=0.0, atol=TOL)


CAMERAS = [CAM, Pinhole(200, 100, math.pi / 2), Pinhole(7, 900, 0.1)]


@given(image_errors(1.6), st.sampled_from(CAMERAS))
def test_in_view_matches_reference(err: tuple[float, float], cam: Pinhole) -> None:
    assert cam.in_view(*err) is ref_in_view(cam, *err)


@given(st.sampled_from(CAMERAS), finite(-0.2, 1.2), finite(-0.2, 1.2))
def test_in_view_matches_reference_near_the_frame(cam: Pinhole, fu: float, fv: float) -> None:
    # Directions through pixels in and around the image, so the edges get tried.
    f = (cam.width_px / 2.0) / math.tan(cam.fov_h_rad / 2.0)
    c = np.array([f, cam.width_px * (0.5 - fu), cam.height_px * (0.5 - fv)])
    d_psi, d_theta = ref_angles(c)
    assert cam.in_view(d_psi, d_theta) is ref_in_view(cam, d_psi, d_theta)


@given(finite(-100.0, 100.0))
def test_wrap_angle_matches_reference(a: float) -> None:
    assert wrap_angle(a) == ref_wrap(a)
    assert wrap_angle(np.float64(a)) == ref_wrap(a)
    assert type(wrap_angle(np.float64(a))) is float


@given(poses(), directions())
def test_other_input_kinds_take_the_general_path(pose: tuple[float, float], d: np.ndarray) -> None:
    # NumPy scalars, float32 arrays and non-native byte order give the float64 answer.
    pan, tilt = pose
    ref = k_im(pan, tilt, d)
    d32 = d.astype(np.float32)
    for form in (tuple(d), d.astype(">f8"), np.asarray(d, dtype=np.float64).copy()):
        assert_pair_close(k_im(pan, tilt, form), ref)  # type: ignore[arg-type]
        assert angles_from_direction(form) == angles_from_direction(d)  # type: ignore[arg-type]
    assert_pair_close(k_im(pan, tilt, d32), ref_k_im(pan, tilt, d32.astype(np.float64)))  # type: ignore[arg-type]
    ints = [1, 2, 3]
    assert angles_from_direction(ints) == angles_from_direction(np.array([1.0, 2.0, 3.0]))  # type: ignore[arg-type]
    assert ik(np.float64(0.1), 0.2, np.float64(pan), tilt) == ik(0.1, 0.2, pan, tilt)


BAD_VECTORS = [
    np.array([1.0, math.nan, 0.0]),
    (math.inf, 0.0, 0.0),
    [1.0, 0.0, -math.inf],
]


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("bad", BAD_VECTORS, ids=["nan-array", "inf-tuple", "inf-list"])
def test_non_finite_vectors_are_rejected(bad: object) -> None:
    with pytest.raises(ValueError, match="expected finite d"):
        angles_from_direction(bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="expected finite d"):
        angles_from_xyz(*np.asarray(bad).tolist())
    with pytest.raises(ValueError, match="expected finite d"):
        k_im(0.3, 0.2, bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="expected finite d"):
        k_im_xyz(0.3, 0.2, *np.asarray(bad).tolist())
    for fn in (line_of_sight, line_of_sight_tuple):
        with pytest.raises(ValueError, match="expected finite eye_position_m"):
            fn(bad, np.ones(3))  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="expected finite target_point_m"):
            fn(np.zeros(3), bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="expected finite c"):
        CAM.pixel_from_camera_dir(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("form", [np.zeros(3), (0.0, 0.0, 0.0), [0, 0, 0]])
def test_zero_direction_is_rejected(form: object) -> None:
    with pytest.raises(ValueError, match="non-zero direction"):
        angles_from_direction(form)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="non-zero direction"):
        k_im(0.3, 0.2, form)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="non-zero direction"):
        angles_from_xyz(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="non-zero direction"):
        k_im_xyz(0.3, 0.2, 0.0, -0.0, 0.0)


@pytest.mark.parametrize("form", [np.ones(2), (1.0, 2.0), np.ones((3, 3)), [1.0, 2.0, 3.0, 4.0]])
def test_wrong_shapes_are_rejected(form: object) -> None:
    with pytest.raises(ValueError, match="shape"):
        angles_from_direction(form)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        k_im(0.3, 0.2, form)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shape"):
        line_of_sight(form, np.ones(3))  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("where", range(4))
def test_non_finite_angles_are_rejected(bad: float, where: int) -> None:
    args = [0.1, -0.2, 0.3, 0.4]
    args[where] = bad
    with pytest.raises(ValueError):
        ik(*args)
    with pytest.raises(ValueError):
        target_angles(*args)
    if where < 2:
        pan, tilt = args[:2]
        with pytest.raises(ValueError):
            k_im(pan, tilt, np.array([1.0, 0.5, 0.2]))
        with pytest.raises(ValueError):
            k_im_xyz(pan, tilt, 1.0, 0.5, 0.2)
        with pytest.raises(ValueError):
            CAM.in_view(pan, tilt)


@pytest.mark.parametrize("fn", [line_of_sight, line_of_sight_tuple])
def test_coincident_points_raise_with_message(fn: object) -> None:
    for e, p in ((np.ones(3), np.ones(3)), ((1.0, 2.0, 3.0), [1.0, 2.0, 3.0])):
        with pytest.raises(ValueError, match="expected the target point to differ"):
            fn(e, p)  # type: ignore[operator]
