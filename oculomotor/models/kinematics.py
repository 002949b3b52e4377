"""Pan-tilt head kinematics: frames, image errors, inverse kinematics, pinhole camera.

Frames
------
* Camera: the optical axis is +X; image width runs along +Y (positive to the left as seen
  from behind the camera) and image height along +Z (positive up).
* World (head-centred): X forward, Y left, Z up.

The tilt stage rides on the pan stage.  Here **tilt positive means looking up** (elevation)
and pan positive turns the optical axis to the left (towards +Y).  A positive right-handed
rotation about Y turns +X *down* (towards -Z), so the camera-to-world rotation carries a
minus sign on the tilt::

    R(pan, tilt) = rot_z(pan) @ rot_y(-tilt)

with ``rot_y``/``rot_z`` the standard right-handed elementary rotations.  The optical axis
in the world is therefore ``R @ e_x = [cos t cos p, cos t sin p, sin t]``.

Angles
------
* ``(d_psi, d_theta)`` are *image errors*: azimuth/elevation of a target direction measured
  in the camera frame (what the camera sees, see :func:`k_im`).
* ``(D_psi, D_theta)`` are *global errors*: how far the pan and tilt joints must move to
  put the target on the optical axis (see :func:`ik`).

All angles are radians, lengths metres, pixel coordinates are continuous with the image
spanning ``[0, width] x [0, height]``, ``u`` to the right and ``v`` down.

Per-tick use
------------
The functions a simulation calls per target and per tick are written out on Python floats
(no 3x3 arrays): :func:`k_im`, :func:`ik`, :func:`target_angles`, :func:`wrap_angle`,
:func:`angles_from_direction` and :meth:`Pinhole.in_view` take and return floats.  Where the
documented result is an array (:func:`direction_from_angles`, :func:`line_of_sight`,
:func:`camera_to_world`) a scalar variant next to it returns tuples of floats instead and
agrees with it to rounding:

* :func:`direction_tuple` for :func:`direction_from_angles`,
* :func:`angles_from_xyz` for :func:`angles_from_direction` on three floats,
* :func:`k_im_xyz` for :func:`k_im` on three floats,
* :func:`line_of_sight_tuple` for :func:`line_of_sight`,
* :func:`camera_to_world_tuple` for :func:`camera_to_world`.

The formulas themselves (a direction from angles and back, the rotation into a camera's
frame) live in :mod:`oculomotor.models.geometry`; the functions here add the checks, the
error messages and the array forms.

Vectors may be given as ``(3,)`` arrays, tuples or lists; finite float ones take a fast
path, anything else goes through ``np.asarray`` as before, with the same checks and errors.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import overload

import numpy as np
from numpy.typing import NDArray

from oculomotor.errors import ConfigError
from oculomotor.models.geometry import angles as _angles
from oculomotor.models.geometry import direction as _direction
from oculomotor.models.geometry import frame_rows as _frame_rows
from oculomotor.models.geometry import spherical_point_array
from oculomotor.models.geometry import to_camera as _to_camera

FloatArray = NDArray[np.float64]

__all__ = [
    "Pinhole",
    "angles_from_direction",
    "angles_from_xyz",
    "camera_to_world",
    "camera_to_world_tuple",
    "direction_from_angles",
    "direction_tuple",
    "ik",
    "k_im",
    "k_im_xyz",
    "line_of_sight",
    "line_of_sight_tuple",
    "point_from_az_el_range",
    "rot_y",
    "rot_z",
    "target_angles",
    "wrap_angle",
]

Vec3 = tuple[float, float, float]

# Bound once: the per-tick functions below are a few dozen float operations each, so the
# attribute look-ups on ``math`` would be a noticeable part of their cost.
_cos, _sin = math.cos, math.sin
_sqrt, _fmod, _isfinite = math.sqrt, math.fmod, math.isfinite
_PI = math.pi
_TWO_PI = 2.0 * math.pi


def rot_y(a: float) -> FloatArray:
    """Right-handed rotation by ``a`` about +Y.

    Returns
    -------
    R : (3, 3)
    """
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """Right-handed rotation by ``a`` about +Z.

    Returns
    -------
    R : (3, 3)
    """
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def camera_to_world(pan_rad: float, tilt_rad: float) -> FloatArray:
    """Rotation taking camera-frame vectors to the world frame, ``rot_z(pan) @ rot_y(-tilt)``.

    Returns
    -------
    R : (3, 3)

    See :func:`camera_to_world_tuple` for the same matrix as nested tuples.
    """
    return np.array(camera_to_world_tuple(pan_rad, tilt_rad))


def camera_to_world_tuple(pan_rad: float, tilt_rad: float) -> tuple[Vec3, Vec3, Vec3]:
    """:func:`camera_to_world` as a tuple of its three rows, each a tuple of floats."""
    # R is the transpose of the world -> camera rows (a mount's frame, turned by the pose)
    (a, b, c), (d, e, f), (g, h, i) = _frame_rows(pan_rad, tilt_rad)
    return (a, d, g), (b, e, h), (c, f, i)


def direction_from_angles(pan_rad: float, tilt_rad: float) -> FloatArray:
    """Unit direction of azimuth ``pan`` and elevation ``tilt``: ``R(pan, tilt) @ e_x``.

    Returns
    -------
    d : (3,) ``[cos t cos p, cos t sin p, sin t]``

    See :func:`direction_tuple` for the same direction as a tuple of floats.
    """
    return np.array(_direction(pan_rad, tilt_rad))


def direction_tuple(pan_rad: float, tilt_rad: float) -> Vec3:
    """:func:`direction_from_angles` as a tuple of floats ``(x, y, z)`` (the same numbers)."""
    return _direction(pan_rad, tilt_rad)


def angles_from_direction(d: FloatArray) -> tuple[float, float]:
    """Azimuth and elevation of a direction (any non-zero length).

    Parameters
    ----------
    d : (3,) array, tuple or list.

    Returns
    -------
    (pan, tilt) : pan in (-pi, pi], tilt in [-pi/2, pi/2].

    Raises
    ------
    ValueError if ``d`` is the zero vector or not finite.
    """
    x, y, z = _vec3(d, "d")
    if x == 0.0 and y == 0.0 and z == 0.0:
        raise ValueError("expected a non-zero direction, got [0, 0, 0]")
    return _angles(x, y, z)


def angles_from_xyz(x: float, y: float, z: float) -> tuple[float, float]:
    """:func:`angles_from_direction` of the direction ``(x, y, z)`` given as three floats.

    Raises
    ------
    ValueError, as :func:`angles_from_direction`, if the direction is zero or not finite.
    """
    # The sum is finite iff the three are (or it overflowed: the checked path sorts that out).
    if not _isfinite(x + y + z) or (x == 0.0 and y == 0.0 and z == 0.0):
        return angles_from_direction(np.array((x, y, z), dtype=np.float64))
    return _angles(x, y, z)


@overload
def wrap_angle(a: float) -> float: ...


@overload
def wrap_angle(a: FloatArray) -> FloatArray: ...


def wrap_angle(a: float | FloatArray) -> float | FloatArray:
    """Wrap an angle (or array of angles) to ``(-pi, pi]``.

    ``fmod`` is exact and so is the single correction by ``2 pi`` (Sterbenz), so the result
    never leaves the interval through rounding.
    """
    if type(a) is not float:
        if isinstance(a, np.ndarray):
            ra = np.fmod(a, _TWO_PI)
            ra = np.where(ra > _PI, ra - _TWO_PI, ra)
            return np.where(ra <= -_PI, ra + _TWO_PI, ra)
        a = float(a)
    r = _fmod(a, _TWO_PI)
    if r > _PI:
        return r - _TWO_PI
    if r <= -_PI:
        return r + _TWO_PI
    return r


def k_im(pan_rad: float, tilt_rad: float, target_dir_world: FloatArray) -> tuple[float, float]:
    """Image errors ``(d_psi, d_theta)`` of a world direction seen from pose ``(pan, tilt)``.

    With ``c = R^T d``: ``d_psi = atan2(c_y, c_x)``, ``d_theta = atan2(c_z, hypot(c_x, c_y))``.
    ``d_psi`` is positive when the target is left of the image centre, ``d_theta`` when it
    is above.

    Parameters
    ----------
    target_dir_world : (3,) array, tuple or list, any non-zero length.

    Raises
    ------
    ValueError if the direction is zero or not finite.
    """
    xyz = _floats3(target_dir_world)
    if xyz is None:
        return _k_im_checked(pan_rad, tilt_rad, target_dir_world)
    return k_im_xyz(pan_rad, tilt_rad, *xyz)


def k_im_xyz(pan_rad: float, tilt_rad: float, x: float, y: float, z: float) -> tuple[float, float]:
    """:func:`k_im` of the world direction ``(x, y, z)`` given as three floats.

    Raises
    ------
    ValueError, as :func:`k_im`, if the direction is zero or not finite.
    """
    cx, cy, cz = _to_camera(pan_rad, tilt_rad, x, y, z)
    if not _isfinite(cx + cy + cz) or (cx == 0.0 and cy == 0.0 and cz == 0.0):
        return _k_im_checked(pan_rad, tilt_rad, (x, y, z))  # raises (or copes with overflow)
    return _angles(cx, cy, cz)


def _k_im_checked(
    pan_rad: float, tilt_rad: float, target_dir_world: FloatArray | Sequence[float]
) -> tuple[float, float]:
    """:func:`k_im` through ``np.asarray`` and the 3x3 rotation, for unusual inputs: the
    conversions, checks and error messages of the general path."""
    R = camera_to_world(pan_rad, tilt_rad)
    c = R.T @ np.asarray(target_dir_world, dtype=np.float64)
    return angles_from_direction(c)


def ik(d_psi: float, d_theta: float, pan_rad: float, tilt_rad: float) -> tuple[float, float]:
    """Global errors ``(D_psi, D_theta)`` from image errors at pose ``(pan, tilt)``.

    The image errors give a camera-frame direction, which is rotated to the world; the joint
    angles pointing at it minus the present ones are the global errors.  ``D_psi`` is
    wrapped to ``(-pi, pi]`` (shortest pan motion); ``D_theta`` needs no wrap.  Target tilts
    stay in ``[-pi/2, pi/2]``: a target past the zenith (``tilt + d_theta > pi/2`` with
    ``d_psi = 0``) gives ``D_psi`` near ``+-pi``, i.e. pan round rather than tilt over.

    The pan rotation does not change the azimuth relative to the present pan, so ``D_psi``
    is the azimuth of ``rot_y(-tilt) @ u`` (``u`` the camera-frame direction) and ``pan``
    only needs to be finite.
    """
    pan_ok = _isfinite(pan_rad)
    ct, st = _cos(tilt_rad), _sin(tilt_rad)
    ux, uy, uz = _direction(d_psi, d_theta)
    a = ct * ux - st * uz  # rot_y(-tilt) @ u = (a, uy, w_z)
    D_psi, tilt_t = _angles(a, uy, st * ux + ct * uz)
    if not (pan_ok and _isfinite(D_psi + tilt_t)):
        return _ik_checked(d_psi, d_theta, pan_rad, tilt_rad)  # raises as before
    if D_psi <= -_PI:  # atan2 may give -pi; the pan error lives in (-pi, pi]
        D_psi += _TWO_PI
    return D_psi, tilt_t - tilt_rad


def _ik_checked(
    d_psi: float, d_theta: float, pan_rad: float, tilt_rad: float
) -> tuple[float, float]:
    """:func:`ik` through the 3x3 rotation, for non-finite input (its errors)."""
    w = camera_to_world(pan_rad, tilt_rad) @ direction_from_angles(d_psi, d_theta)
    pan_t, tilt_t = angles_from_direction(w)
    return wrap_angle(pan_t - pan_rad), tilt_t - tilt_rad


def target_angles(
    d_psi: float, d_theta: float, pan_rad: float, tilt_rad: float
) -> tuple[float, float]:
    """Joint angles ``(pan_t, tilt_t)`` that centre the target: pose plus :func:`ik`.

    ``pan_t`` is *not* wrapped: it is the equivalent angle nearest the present pan, so it
    suits an unwrapped pan joint.
    """
    D_psi, D_theta = ik(d_psi, d_theta, pan_rad, tilt_rad)
    return pan_rad + D_psi, tilt_rad + D_theta


def point_from_az_el_range(
    az_rad: float | FloatArray, el_rad: float | FloatArray, range_m: float | FloatArray
) -> FloatArray:
    """Cartesian point at azimuth, elevation and range from the origin.

    Inputs broadcast together; the result has shape ``broadcast_shape + (3,)``, i.e. ``(3,)``
    for scalars and ``(n, 3)`` for ``(n,)`` inputs.
    """
    return spherical_point_array(az_rad, el_rad, range_m)


def line_of_sight(eye_position_m: FloatArray, target_point_m: FloatArray) -> FloatArray:
    """Unit direction from the eye to the target point.

    Parameters
    ----------
    eye_position_m : (3,)
    target_point_m : (3,)

    Returns
    -------
    d : (3,) unit vector.  See :func:`line_of_sight_tuple` for a tuple of floats.

    Raises
    ------
    ValueError if the two points coincide or are not finite.
    """
    return np.array(line_of_sight_tuple(eye_position_m, target_point_m))


def line_of_sight_tuple(eye_position_m: FloatArray, target_point_m: FloatArray) -> Vec3:
    """:func:`line_of_sight` as a tuple of floats ``(x, y, z)`` (the same numbers).

    Raises
    ------
    ValueError if the two points coincide or are not finite.
    """
    ex, ey, ez = _vec3(eye_position_m, "eye_position_m")
    px, py, pz = _vec3(target_point_m, "target_point_m")
    vx, vy, vz = px - ex, py - ey, pz - ez
    n = _sqrt(vx * vx + vy * vy + vz * vz)
    if n == 0.0:
        raise ValueError("expected the target point to differ from the eye position")
    return vx / n, vy / n, vz / n


@dataclass(frozen=True)
class Pinhole:
    """Ideal pinhole camera (no distortion), principal point at the image centre.

    Parameters
    ----------
    width_px, height_px : image size in pixels (> 0).
    fov_h_rad : full horizontal field of view, in (0, pi).
    """

    width_px: int
    height_px: int
    fov_h_rad: float

    def __post_init__(self) -> None:
        for key in ("width_px", "height_px"):
            val = getattr(self, key)
            if isinstance(val, bool) or not isinstance(val, int | np.integer) or val <= 0:
                raise ConfigError(f"expected {key} to be a positive integer, got {val!r}", key=key)
        fov = self.fov_h_rad
        if not isinstance(fov, int | float) or not math.isfinite(fov) or not 0.0 < fov < math.pi:
            raise ConfigError(f"expected 0 < fov_h_rad < pi, got {fov!r}", key="fov_h_rad")

    @property
    def focal_px(self) -> float:
        """Focal length in pixels, ``(width / 2) / tan(fov_h / 2)``."""
        return (self.width_px / 2.0) / math.tan(self.fov_h_rad / 2.0)

    @property
    def fov_v_rad(self) -> float:
        """Full vertical field of view, ``2 atan((height / 2) / focal)``."""
        return 2.0 * math.atan((self.height_px / 2.0) / self.focal_px)

    @property
    def center_px(self) -> tuple[float, float]:
        """Principal point ``(cx, cy) = (width / 2, height / 2)``."""
        return self.width_px / 2.0, self.height_px / 2.0

    def pixel_from_camera_dir(self, c: FloatArray) -> tuple[float, float]:
        """Project a camera-frame direction to pixel ``(u, v)``.

        ``u = cx - f c_y / c_x``, ``v = cy - f c_z / c_x``.

        Parameters
        ----------
        c : (3,) any positive multiple works.

        Raises
        ------
        ValueError if the direction is not in front of the camera (``c_x <= 0``).
        """
        x, y, z = _vec3(c, "c")
        if x <= 0.0:
            raise ValueError(f"expected a direction in front of the camera (c_x > 0), got c_x={x}")
        f = self.focal_px
        cx, cy = self.center_px
        return cx - f * y / x, cy - f * z / x

    def camera_dir_from_pixel(self, u: float, v: float) -> FloatArray:
        """Unit camera-frame direction through pixel ``(u, v)``.

        Returns
        -------
        c : (3,)
        """
        cx, cy = self.center_px
        c = np.array([self.focal_px, cx - u, cy - v], dtype=np.float64)
        return c / np.linalg.norm(c)

    def angles_from_pixel(self, u: float, v: float) -> tuple[float, float]:
        """Image errors ``(d_psi, d_theta)`` of pixel ``(u, v)``."""
        return angles_from_direction(self.camera_dir_from_pixel(u, v))

    def pixel_from_angles(self, d_psi: float, d_theta: float) -> tuple[float, float]:
        """Pixel ``(u, v)`` of the image errors ``(d_psi, d_theta)``.

        Raises
        ------
        ValueError if the direction is not in front of the camera (``c_x <= 0``, e.g.
        ``|d_psi| >= pi/2``).
        """
        return self.pixel_from_camera_dir(direction_from_angles(d_psi, d_theta))

    def in_view(self, d_psi: float, d_theta: float) -> bool:
        """True if the direction is in front of the camera and projects inside the image.

        Raises
        ------
        ValueError if an angle is not finite.
        """
        x, y, z = _direction(d_psi, d_theta)
        if x <= 0.0:
            return False
        if _isfinite(x + y + z):
            f, cx, cy = self._projection
            u, v = cx - f * y / x, cy - f * z / x  # as pixel_from_camera_dir
        else:  # NaN angles: the checked projection raises
            u, v = self.pixel_from_camera_dir(np.array((x, y, z), dtype=np.float64))
        return 0.0 <= u <= self.width_px and 0.0 <= v <= self.height_px

    @cached_property
    def _projection(self) -> tuple[float, float, float]:
        """``(focal_px, cx, cy)``, worked out once (the camera is immutable)."""
        cx, cy = self.center_px
        return self.focal_px, cx, cy


def _floats3(d: object) -> Vec3 | None:
    """``(x, y, z)`` if ``d`` is a tuple or list of three Python floats or a ``(3,)`` float
    array (its ``tolist`` gives the values ``np.asarray(d, np.float64)`` would hold), else None.

    This is the cheap path of the per-tick functions; anything else (integers, NumPy
    scalars, long doubles, other shapes) goes through ``np.asarray`` and its checks.
    """
    tp = type(d)
    if tp is np.ndarray:
        if d.shape != (3,):  # type: ignore[attr-defined]
            return None
        x, y, z = d.tolist()  # type: ignore[attr-defined]
    elif tp is tuple or tp is list:
        if len(d) != 3:  # type: ignore[arg-type]
            return None
        x, y, z = d  # type: ignore[misc]
    else:
        return None
    if type(x) is float and type(y) is float and type(z) is float:
        return x, y, z
    return None


def _vec3(d: object, name: str) -> Vec3:
    """Unpack a finite 3-vector, raising ValueError otherwise."""
    xyz = _floats3(d)
    # The sum is finite iff the three are (or it overflowed: the general path sorts that out).
    if xyz is not None and _isfinite(xyz[0] + xyz[1] + xyz[2]):
        return xyz
    a = np.asarray(d, dtype=np.float64)
    if a.shape != (3,):
        raise ValueError(f"expected {name} of shape (3,), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"expected finite {name}, got {a.tolist()}")
    return float(a[0]), float(a[1]), float(a[2])
