"""Binocular range: the target's position triangulated from two eyes' lines of sight.

Each eye that sees the target gives a ray in the head frame: from its mount's position, along
the direction of the target (its camera pose plus the image errors it measured, through
``IK``), turned from the unit's frame into the head's by the mount's rest rotation. The target
is the midpoint of the shortest segment between the two rays
(:func:`~oculomotor.models.geometry.triangulate`); the segment's length says how far the two
lines of sight miss each other. :class:`RangeSink` does this for every tick on which two eyes
see the target, and keeps the estimate beside the truth.
"""

from __future__ import annotations

import math

import numpy as np

from oculomotor.automaton.chart import Mode
from oculomotor.models import kinematics as kin
from oculomotor.models.geometry import Ray, gaze, triangulate
from oculomotor.models.head import Mount
from oculomotor.sim.parts import BaseSink, RunInfo, Tick


def sight_ray(
    mount: Mount, pan_rad: float, tilt_rad: float, d_psi_rad: float, d_theta_rad: float
) -> Ray:
    """The line of sight to what the eye sees at image errors ``(d_psi, d_theta)`` with its
    unit at ``(pan, tilt)``."""
    az, el = kin.target_angles(d_psi_rad, d_theta_rad, pan_rad, tilt_rad)
    return Ray(mount.position_m, gaze(mount, az, el))


class RangeSink(BaseSink):
    """Per tick on which the first two eyes both fixate the target (both pursue it and see
    it): the triangulated range and
    the true range of the primary target (from the head's origin). ``ticks``, ``estimate_m``,
    ``truth_m`` and ``miss_m`` are lists of equal length.

    A tick's poses and image errors are kept as it passes and triangulated when the lists are
    read (the loop's tick pays for a few floats, not for two rays and their meeting point)."""

    def __init__(self) -> None:
        self._ticks: list[int] = []
        self._estimate_m: list[float] = []
        self._truth_m: list[float] = []
        self._miss_m: list[float] = []
        self._pending: list[tuple[tuple[Mount, ...], int, tuple[float, ...], float]] = []
        self._mounts: tuple[Mount, ...] = ()

    def on_start(self, info: RunInfo) -> None:
        self._flush()  # what an earlier run left, with its own mounts
        head = info.head
        if head is None:
            self._mounts = ()
            return
        self._mounts = tuple(e.mount for e in head.eyes)

    def on_tick(self, tick: Tick) -> None:
        if len(self._mounts) < 2 or len(tick.eyes) < 2 or not tick.scene.points:
            return
        seen: list[float] = []
        for eye in tick.eyes[:2]:
            obs = eye.observation
            if obs is None or eye.command.mode is not Mode.SMOOTH_PURSUIT:
                return
            state = eye.state
            seen += (state.pan.angle_rad, state.tilt.angle_rad, obs.d_psi_rad, obs.d_theta_rad)
        x, y, z = tick.scene.points[0]
        self._pending.append(
            (self._mounts, tick.tick, tuple(seen), math.sqrt(x * x + y * y + z * z))
        )

    def _flush(self) -> None:
        """Triangulate the ticks kept since the last read."""
        for mounts, k, seen, truth in self._pending:
            a = sight_ray(mounts[0], *seen[:4])
            b = sight_ray(mounts[1], *seen[4:])
            tri = triangulate(a, b)
            if tri is None:
                continue
            self._ticks.append(k)
            self._estimate_m.append(tri.range_m)
            self._truth_m.append(truth)
            self._miss_m.append(tri.miss_m)
        self._pending.clear()

    @property
    def ticks(self) -> list[int]:
        self._flush()
        return self._ticks

    @property
    def estimate_m(self) -> list[float]:
        self._flush()
        return self._estimate_m

    @property
    def truth_m(self) -> list[float]:
        self._flush()
        return self._truth_m

    @property
    def miss_m(self) -> list[float]:
        self._flush()
        return self._miss_m

    def rmse_m(self) -> float | None:
        """Root-mean-square range error over the ticks with an estimate (None: none)."""
        if not self.ticks:
            return None
        e = np.asarray(self.estimate_m) - np.asarray(self.truth_m)
        return float(np.sqrt(np.mean(e * e)))
