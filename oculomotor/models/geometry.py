"""Geometry of a head and its eyes: every formula that turns angles into directions and back.

Why one module: the direction of a pan/tilt pose, a mount's rotation, the angles that centre a
point, the triangulation of two lines of sight and the forward/backward component of a gaze
were each written out where they were needed (up to seven times for one formula), in the
automaton, the simulation, the metrics and the figures. Here each has one home, so a fix or a
change of convention is made once. This is the bottom layer: it imports nothing of the project
(``models.head`` only for type checking; ``Mount`` builds its rotation from here).

Conventions (those of :mod:`oculomotor.models.kinematics`)
----------------------------------------------------------
* Frames: X forward, Y left, Z up. A camera looks along its X axis.
* A pose ``(pan, tilt)`` turns the camera by ``R = rot_z(pan) @ rot_y(-tilt)`` (tilt positive
  up, pan positive left), so its line of sight is ``R e_x = (cos t cos p, cos t sin p, sin t)``
  (:func:`direction`). :func:`angles` is the inverse: pan in (-pi, pi], tilt in [-pi/2, pi/2]
  (pan is arbitrary at tilt = +-pi/2).
* A :class:`~oculomotor.models.head.Mount` at rest ``(azimuth, elevation)`` turns its unit's
  frame by the same rotation, ``rot_z(azimuth) @ rot_y(-elevation)``; :func:`frame_rows` are
  the rows of its transpose, which take a head-frame vector into the unit's frame
  (:func:`to_unit`); :func:`to_head` goes back. A pan-tilt unit's angles live in its frame.

Scalar and vectorised side by side
----------------------------------
The scalar functions take and return Python floats and tuples (``math``; the simulation calls
them per tick, where a small NumPy call costs more than the formula). Each ``*_array`` twin
takes NumPy arrays (metrics, figures, scan planning) and does the same float operations in
the same order, so the two agree exactly wherever ``np.cos``/``np.sin`` agree with
``math.cos``/``math.sin`` (they do with the default libm loops; NumPy's AVX-512 loops may
differ in the last bit). The exception is :func:`angles_array`: ``np.hypot`` and
``math.hypot`` round differently in about one case in 200, so it agrees with :func:`angles`
to an ulp or so. Triangulation and the point at a range have per-tick callers only (the head
coordinator, the range sink), so they have no vectorised twin.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # Mount's rotation is built from frame_rows below, so head imports us
    from oculomotor.models.head import Mount

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]
Rows = tuple[Vec3, Vec3, Vec3]

__all__ = [
    "MIN_SINE",
    "Ray",
    "Triangulation",
    "angles",
    "angles_array",
    "direction",
    "direction_array",
    "forward_component",
    "forward_component_array",
    "frame_matrix",
    "frame_rows",
    "frame_rows_array",
    "gaze",
    "point_at_range",
    "sight",
    "spherical_point",
    "spherical_point_array",
    "to_camera",
    "to_camera_array",
    "to_head",
    "to_unit",
    "to_unit_array",
    "triangulate",
    "unit_angles",
]

# Bound once: the per-tick functions are a handful of float operations each, and the
# attribute look-ups on ``math`` would be a noticeable part of their cost.
_cos, _sin, _atan2, _hypot, _sqrt = math.cos, math.sin, math.atan2, math.hypot, math.sqrt

# Rays closer to parallel than this (sine of the angle between them) give no triangulation.
MIN_SINE = 1e-6


# ------------------------------------------------------------------ angles <-> direction
def direction(pan_rad: float, tilt_rad: float) -> Vec3:
    """The unit line of sight at ``(pan, tilt)``: ``(cos t cos p, cos t sin p, sin t)``."""
    ct = _cos(tilt_rad)
    return ct * _cos(pan_rad), ct * _sin(pan_rad), _sin(tilt_rad)


def direction_array(pan_rad: ArrayLike, tilt_rad: ArrayLike) -> FloatArray:
    """:func:`direction` of arrays: ``pan``, ``tilt`` of one shape ``s`` give ``s + (3,)``."""
    ct = np.cos(tilt_rad)
    return np.stack([ct * np.cos(pan_rad), ct * np.sin(pan_rad), np.sin(tilt_rad)], axis=-1)


def angles(x: float, y: float, z: float) -> tuple[float, float]:
    """``(pan, tilt)`` of the direction ``(x, y, z)`` (any non-zero length; no checks: see
    :func:`oculomotor.models.kinematics.angles_from_direction` for the checked version)."""
    return _atan2(y, x), _atan2(z, _hypot(x, y))


def angles_array(v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """:func:`angles` of directions ``v : (..., 3)``: two arrays of shape ``v.shape[:-1]``
    (NaN rows give NaN angles)."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.arctan2(y, x), np.arctan2(z, np.hypot(x, y))


def to_camera(pan_rad: float, tilt_rad: float, x: float, y: float, z: float) -> Vec3:
    """The vector ``(x, y, z)`` in the frame of a camera at pose ``(pan, tilt)``: ``R^T v``,
    first the pan undone, then the tilt (its azimuth and elevation are the image errors)."""
    cp, sp = _cos(pan_rad), _sin(pan_rad)
    ct, st = _cos(tilt_rad), _sin(tilt_rad)
    h = cp * x + sp * y
    return ct * h + st * z, cp * y - sp * x, ct * z - st * h


def to_camera_array(
    pan_rad: ArrayLike, tilt_rad: ArrayLike, v: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`to_camera` of arrays: poses ``pan``, ``tilt`` broadcast against ``v[..., 0]``
    (``v : (..., 3)``; e.g. ``(m, 1)`` poses against ``(n, 3)`` vectors give ``(m, n)``).
    Returns the three components ``(c_x, c_y, c_z)`` as separate arrays of the broadcast
    shape, as :func:`to_camera` returns three floats (no ``(..., 3)`` copy of a large grid)."""
    cp, sp = np.cos(pan_rad), np.sin(pan_rad)
    ct, st = np.cos(tilt_rad), np.sin(tilt_rad)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    h = cp * x + sp * y
    return ct * h + st * z, cp * y - sp * x, ct * z - st * h


def spherical_point(az_rad: float, el_rad: float, range_m: float) -> Vec3:
    """The point at azimuth, elevation and range from the origin: ``range * direction``,
    rounded as ``(r cos e) cos a`` (the order the targets' paths have always used)."""
    rc = range_m * _cos(el_rad)
    return rc * _cos(az_rad), rc * _sin(az_rad), range_m * _sin(el_rad)


def spherical_point_array(az_rad: ArrayLike, el_rad: ArrayLike, range_m: ArrayLike) -> FloatArray:
    """:func:`spherical_point` of arrays; inputs broadcast together, the result has shape
    ``broadcast_shape + (3,)``."""
    az, el, r = np.broadcast_arrays(
        np.asarray(az_rad, dtype=np.float64),
        np.asarray(el_rad, dtype=np.float64),
        np.asarray(range_m, dtype=np.float64),
    )
    rc = r * np.cos(el)
    return np.stack([rc * np.cos(az), rc * np.sin(az), r * np.sin(el)], axis=-1)


# ------------------------------------------------------------------ a mount's frames
def frame_rows(az_rad: float, el_rad: float) -> Rows:
    """The rows of ``R^T`` for ``R = rot_z(az) @ rot_y(-el)``: the rotation taking a head-frame
    vector into the frame of a unit resting at ``(az, el)`` (its first row is the rest
    direction, :func:`direction` of ``(az, el)``)."""
    ca, sa, ce, se = _cos(az_rad), _sin(az_rad), _cos(el_rad), _sin(el_rad)
    return (ca * ce, sa * ce, se), (-sa, ca, 0.0), (-ca * se, -sa * se, ce)


def frame_rows_array(az_rad: ArrayLike, el_rad: ArrayLike) -> FloatArray:
    """:func:`frame_rows` of arrays of rests (or of poses: the rows of ``R(pan, tilt)^T``,
    which take a vector into a camera's frame): ``az``, ``el`` of shape ``s`` give
    ``s + (3, 3)``."""
    ca, sa, ce, se = np.cos(az_rad), np.sin(az_rad), np.cos(el_rad), np.sin(el_rad)
    rows = [[ca * ce, sa * ce, se], [-sa, ca, np.zeros_like(ca)], [-ca * se, -sa * se, ce]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def frame_matrix(mount: Mount) -> FloatArray:
    """``(3, 3)`` head -> unit rotation of ``mount`` (``frame_matrix(m) @ v_head = v_unit``)."""
    return np.asarray(mount._rows, dtype=np.float64)


# Mount binds to_unit, to_head and sight as its methods (one formula, no extra call).
def to_unit(mount: Mount, x: float, y: float, z: float) -> Vec3:
    """A head-frame vector in ``mount``'s unit frame."""
    r0, r1, r2 = mount._rows
    return (
        r0[0] * x + r0[1] * y + r0[2] * z,
        r1[0] * x + r1[1] * y + r1[2] * z,
        r2[0] * x + r2[1] * y + r2[2] * z,
    )


def to_unit_array(mount: Mount, v: FloatArray) -> FloatArray:
    """:func:`to_unit` of head-frame vectors ``v : (n, 3)``: ``(n, 3)`` (one matrix product,
    so it may round differently from :func:`to_unit` in the last bit)."""
    return v @ frame_matrix(mount).T


def to_head(mount: Mount, v: Vec3) -> Vec3:
    """A vector of ``mount``'s unit frame in the head frame (the inverse of :func:`to_unit`)."""
    r0, r1, r2 = mount._rows
    x, y, z = v
    return (
        r0[0] * x + r1[0] * y + r2[0] * z,
        r0[1] * x + r1[1] * y + r2[1] * z,
        r0[2] * x + r1[2] * y + r2[2] * z,
    )


def sight(mount: Mount, point: Vec3) -> Vec3 | None:
    """The unit-frame direction (not normalised) from ``mount``'s eye to a head-frame point,
    or None when the point is at the eye."""
    p = mount.position_m
    dx, dy, dz = point[0] - p[0], point[1] - p[1], point[2] - p[2]
    if dx == 0.0 and dy == 0.0 and dz == 0.0:
        return None
    return to_unit(mount, dx, dy, dz)


def unit_angles(mount: Mount, point: Vec3) -> tuple[float, float] | None:
    """The unit-frame ``(pan, tilt)`` that centre a head-frame point, or None at the eye."""
    d = sight(mount, point)
    if d is None:
        return None
    return angles(d[0], d[1], d[2])


def gaze(mount: Mount, pan_rad: float, tilt_rad: float) -> Vec3:
    """The head-frame unit line of sight of ``mount``'s eye with its unit at ``(pan, tilt)``."""
    return to_head(mount, direction(pan_rad, tilt_rad))


# ------------------------------------------------------------------ forward component
def forward_component(mount: Mount, pan_rad: float, tilt_rad: float) -> float:
    """The eye's forward/backward component: the head-frame forward (X) component of its line
    of sight at ``(pan, tilt)``, in [-1, 1] (+1 straight ahead, -1 straight behind)."""
    return gaze(mount, pan_rad, tilt_rad)[0]


def forward_component_array(mount: Mount, pan_rad: ArrayLike, tilt_rad: ArrayLike) -> FloatArray:
    """:func:`forward_component` of arrays of poses (one shape in, the same shape out)."""
    r0, r1, r2 = mount._rows
    ct = np.cos(tilt_rad)
    x, y, z = ct * np.cos(pan_rad), ct * np.sin(pan_rad), np.sin(tilt_rad)
    return np.asarray(r0[0] * x + r1[0] * y + r2[0] * z, dtype=np.float64)


# ------------------------------------------------------------------ rays
class Ray(NamedTuple):
    """A half-line in the head frame: ``origin + s * direction`` for ``s > 0`` (unit
    ``direction``)."""

    origin: Vec3
    direction: Vec3


class Triangulation(NamedTuple):
    point: Vec3  # head frame, metres
    range_m: float  # distance from the head's origin
    miss_m: float  # length of the shortest segment between the two rays


def triangulate(a: Ray, b: Ray) -> Triangulation | None:
    """The midpoint of the shortest segment between rays ``a`` and ``b``; None when they are
    (nearly) parallel (sine of their angle below :data:`MIN_SINE`) or the closest points lie
    behind an origin. Written out on floats: the head coordinator and the range sink call it
    every frame, and NumPy's call overhead on 3-vectors was half of a two-eye tick."""
    (px, py, pz), (ux, uy, uz) = a
    (qx, qy, qz), (vx, vy, vz) = b
    wx, wy, wz = px - qx, py - qy, pz - qz
    uu = ux * ux + uy * uy + uz * uz
    vv = vx * vx + vy * vy + vz * vz
    uv = ux * vx + uy * vy + uz * vz
    den = uu * vv - uv * uv
    if den <= (MIN_SINE**2) * uu * vv:
        return None
    vw = vx * wx + vy * wy + vz * wz
    uw = ux * wx + uy * wy + uz * wz
    s = (uv * vw - vv * uw) / den
    t = (uu * vw - uv * uw) / den
    if s <= 0.0 or t <= 0.0:
        return None
    ax, ay, az = px + s * ux, py + s * uy, pz + s * uz
    bx, by, bz = qx + t * vx, qy + t * vy, qz + t * vz
    mx, my, mz = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
    dx, dy, dz = ax - bx, ay - by, az - bz
    return Triangulation(
        (mx, my, mz), _sqrt(mx * mx + my * my + mz * mz), _sqrt(dx * dx + dy * dy + dz * dz)
    )


def point_at_range(ray: Ray, range_m: float) -> Vec3:
    """The point of ``ray`` at ``range_m`` from the head's centre (the origin): ``o + s d``
    with ``|o + s d| = r``, ``s`` the larger root. When no point of the line is that far out
    (it passes the centre farther away), the point ``range_m`` along the ray instead."""
    (ox, oy, oz), (dx, dy, dz) = ray
    od = ox * dx + oy * dy + oz * dz
    oo = ox**2 + oy**2 + oz**2
    disc = od * od - (oo - range_m * range_m)
    s = -od + _sqrt(disc) if disc > 0 else range_m
    return ox + s * dx, oy + s * dy, oz + s * dz
