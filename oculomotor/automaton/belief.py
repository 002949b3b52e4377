"""A belief over the field of regard: where a target may be, from what the eyes have seen.

The heuristic scan policies (:mod:`~oculomotor.automaton.head_scan`) visit fixations in an
order fixed in advance, whatever has been looked at and when. The belief scan
(:mod:`~oculomotor.automaton.belief_scan`) chooses each fixation by what it is expected to
reveal, and that needs this model of what is known (the companion paper's "information about
the environment and a model for the motion of the target").

The model, on a grid of head-frame directions (azimuth x elevation, ``cell_rad`` apart):

- ``mass[c]``: the probability that a target is present and in cell ``c``; ``absent`` the
  probability that no target is present yet (``absent + mass.sum() == 1``);
- a **prior** over where a target appears (uniform over the field of regard by solid angle,
  or within a box of azimuth and elevation), and an **appearance rate**: an absent target
  appears within ``dt`` with probability ``1 - exp(-rate dt)``, in a cell drawn from the prior;
- **target motion**: a random walk of ``diffusion_rad_s`` (standard deviation per square root
  of a second, both axes) and an azimuthal ``drift_rad_s``, applied in whole steps on the grid
  as they accumulate (a 3-tap blur, a roll of columns);
- **detection** from the camera: a cell inside the image is detected on one frame with
  probability ``detection_probability``, falling linearly to 0 over the outer
  ``edge_fraction`` of the image's half-width (eccentricity: the larger of the image errors
  over the half fields of view, the pinhole's footprint); outside the image, 0.

A frame an eye takes in with nothing seen is negative information, Bayes' rule:
``mass[c] *= 1 - p[c]`` and everything divided by the probability of seeing nothing. A frame
with a detection puts the mass near the detected direction. Frames during saccades and scan
moves are not taken in, so they say nothing (the eye reports only the frames it takes).

Grids are small (5 deg cells: 2592 directions, those outside every eye's reach dropped) and
every update is one numpy expression over them; the per-eye unit-frame directions are computed
once. Parallax (the eyes are centimetres from the head's centre) is ignored: a cell is a
direction, not a point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from oculomotor.errors import ConfigError
from oculomotor.models.geometry import (
    angles_array,
    direction,
    direction_array,
    frame_rows_array,
    to_unit_array,
)
from oculomotor.models.head import Mount
from oculomotor.models.plant import AxisKind, AxisPlant

FloatArray = np.ndarray


@dataclass(frozen=True)
class BeliefModel:
    """The belief's parameters (SI units; see the module)."""

    cell_rad: float
    detection_probability: float
    edge_fraction: float
    appearance_rate_hz: float
    present_probability: float
    diffusion_rad_s: float
    drift_rad_s: float
    prior_azimuth_rad: tuple[float, float] | None = None
    prior_elevation_rad: tuple[float, float] | None = None


class EyeFootprint:
    """One eye's view of the grid: its unit-frame cell directions and its camera.

    ``dirs`` : (n, 3) unit-frame directions of the belief's cells.
    """

    def __init__(
        self,
        mount: Mount,
        head_dirs: FloatArray,
        fov: tuple[float, float],
        model: BeliefModel,
    ):
        self.dirs = to_unit_array(mount, head_dirs)
        self.tan_h = math.tan(0.5 * fov[0])
        self.tan_v = math.tan(0.5 * fov[1])
        self.p = model.detection_probability
        self.edge = model.edge_fraction

    def detection(self, pan: FloatArray | float, tilt: FloatArray | float) -> FloatArray:
        """Per-frame detection probability of every cell at poses ``(pan, tilt)``: scalars
        give ``(n,)``, poses of shape ``(m,)`` give ``(m, n)``."""
        pan = np.atleast_1d(np.asarray(pan, dtype=float))
        tilt = np.atleast_1d(np.asarray(tilt, dtype=float))
        rows = frame_rows_array(pan, tilt)  # (m, 3, 3): R(pan, tilt)^T per pose
        c = np.einsum("mij,nj->min", rows, self.dirs)
        cx, cy, cz = c[:, 0], c[:, 1], c[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            ecc = np.maximum(np.abs(cy) / (self.tan_h * cx), np.abs(cz) / (self.tan_v * cx))
            ecc = np.where(cx > 0.0, ecc, np.inf)
        if self.edge > 0.0:
            p = self.p * np.clip((1.0 - ecc) / self.edge, 0.0, 1.0)
        else:
            p = np.where(ecc <= 1.0, self.p, 0.0)
        return p[0] if p.shape[0] == 1 else p


def reachable(fp: EyeFootprint, pan_range: tuple[float, float], tilt_range: tuple[float, float]):
    """Which cells the eye can bring into its image at some pose (n,) bool."""
    pan, tilt = angles_array(fp.dirs)
    hw, hh = math.atan(fp.tan_h), math.atan(fp.tan_v)
    return (
        (pan >= pan_range[0] - hw)
        & (pan <= pan_range[1] + hw)
        & (tilt >= tilt_range[0] - hh)
        & (tilt <= tilt_range[1] + hh)
    )


def move_time_s(axis: AxisPlant, distance_rad: FloatArray, period_s: float) -> FloatArray:
    """Closed-form minimum time of a rest-to-rest move of ``distance_rad`` on ``axis``: the
    bang-bang (triangle) or bang-coast-bang (trapezoid) profile under the axis' speed and
    acceleration bounds, plus its lag (a velocity servo's time constant) and two frames for
    the landing set to be met and seen. The eye's minimum-time saccade law moves as fast as
    these bounds allow, so this is the blind time a move costs to within a frame or two."""
    d = np.abs(np.asarray(distance_rad, dtype=float))
    v, a = axis.max_rate_rad_s, axis.max_accel_rad_s2
    tri = 2.0 * np.sqrt(d / a)
    trap = d / v + v / a
    t = np.where(d <= v * v / a, tri, trap)
    lag = axis.time_constant_s if axis.kind is AxisKind.VELOCITY_SERVO else 0.0
    return np.where(d > 0.0, t + lag + 2.0 * period_s, 0.0)


class SearchBelief:
    """The belief itself (see the module); shared by every eye of a head.

    ``az``, ``el`` : (n,) the cells' head-frame azimuth and elevation (only the field of
    regard's); ``mass`` : (n,); ``absent`` : float.
    """

    def __init__(
        self,
        model: BeliefModel,
        mounts: Sequence[Mount],
        fovs: Sequence[tuple[float, float]],
        ranges: Sequence[tuple[tuple[float, float], tuple[float, float]]],
    ):
        self.model = model
        step = model.cell_rad
        n_az = max(1, round(2 * math.pi / step))
        n_el = max(1, round(math.pi / step))
        az = -math.pi + (np.arange(n_az) + 0.5) * (2 * math.pi / n_az)
        el = -0.5 * math.pi + (np.arange(n_el) + 0.5) * (math.pi / n_el)
        A, E = np.meshgrid(az, el)  # (n_el, n_az)
        dirs = direction_array(A.ravel(), E.ravel())
        feet = [EyeFootprint(m, dirs, f, model) for m, f in zip(mounts, fovs, strict=True)]
        seen = np.zeros(len(dirs), dtype=bool)
        for fp, (pr, tr) in zip(feet, ranges, strict=True):
            seen |= reachable(fp, pr, tr)
        self.shape = (n_el, n_az)
        self.keep = seen  # (n_el * n_az,) the field of regard on the full grid
        self.az, self.el = A.ravel()[seen], E.ravel()[seen]
        self.dirs = dirs[seen]
        self.footprints = [
            EyeFootprint(m, self.dirs, f, model) for m, f in zip(mounts, fovs, strict=True)
        ]
        self.prior = self._prior()
        p0 = model.present_probability
        self.mass = p0 * self.prior
        self.absent = 1.0 - p0
        self._var = 0.0  # diffusion variance not yet applied (rad^2)
        self._shift = 0.0  # drift not yet applied (rad)
        self.looks = 0  # frames taken in, for the record

    @property
    def size(self) -> int:
        return int(self.mass.size)

    def _prior(self) -> FloatArray:
        """Where a target appears: uniform by solid angle (cos(elevation)) over the field of
        regard, or within the model's box of azimuth and elevation."""
        m = self.model
        w = np.cos(self.el)
        if m.prior_azimuth_rad is not None:
            lo, hi = m.prior_azimuth_rad
            w = w * ((self.az >= lo) & (self.az <= hi))
        if m.prior_elevation_rad is not None:
            lo, hi = m.prior_elevation_rad
            w = w * ((self.el >= lo) & (self.el <= hi))
        total = float(w.sum())
        if total <= 0.0:
            raise ConfigError(
                "expected a prior box that overlaps the field of regard (what the eyes can "
                "see), got none of its directions inside it",
                key="scan.prior_azimuth_deg",
            )
        return w / total

    # ---------------------------------------------------------------- time
    def predict(self, dt: float) -> None:
        """Advance the target model by ``dt`` seconds: appearance, diffusion, drift."""
        if dt <= 0.0:
            return
        m = self.model
        if m.appearance_rate_hz > 0.0 and self.absent > 0.0:
            moved = self.absent * -math.expm1(-m.appearance_rate_hz * dt)
            self.absent -= moved
            self.mass += moved * self.prior
        step = m.cell_rad
        self._var += (m.diffusion_rad_s**2) * dt
        if self._var >= 0.1 * step * step:
            self._blur(min(0.25, self._var / (2.0 * step * step)))
            self._var = 0.0
        self._shift += m.drift_rad_s * dt
        if abs(self._shift) >= step:
            k = int(self._shift / step)
            self._shift -= k * step
            full = self._full()
            self._set_full(np.roll(full, k, axis=1))

    def _full(self) -> FloatArray:
        full = np.zeros(self.keep.size)
        full[self.keep] = self.mass
        return full.reshape(self.shape)

    def _set_full(self, full: FloatArray) -> None:
        before = float(self.mass.sum())
        self.mass = full.ravel()[self.keep]
        after = float(self.mass.sum())
        if after > 0.0:  # what moved out of the field of regard stays a target out of sight
            self.mass *= before / after

    def _blur(self, a: float) -> None:
        """One 3-tap step ``[a, 1 - 2a, a]`` of the random walk along both axes (azimuth
        wraps; elevation reflects at the poles)."""
        f = self._full()
        f = (1 - 2 * a) * f + a * (np.roll(f, 1, axis=1) + np.roll(f, -1, axis=1))
        up = np.vstack([f[1:], f[-1:]])
        down = np.vstack([f[:1], f[:-1]])
        self._set_full((1 - 2 * a) * f + a * (up + down))

    # ---------------------------------------------------------------- frames
    def look(self, eye: int, pan: float, tilt: float) -> None:
        """A frame of eye ``eye`` at unit pose ``(pan, tilt)`` in which nothing was seen."""
        p = self.footprints[eye].detection(pan, tilt)
        self.mass *= 1.0 - p
        z = self.absent + float(self.mass.sum())
        self.mass /= z
        self.absent /= z
        self.looks += 1

    def detect(self, eye: int, pan: float, tilt: float, image: tuple[float, float]) -> None:
        """A frame of eye ``eye`` at ``(pan, tilt)`` that saw a target at image errors
        ``image`` (rad): the mass goes to the cells near the direction seen (a Gaussian of
        one cell's width), weighted by the detection model; the target is present."""
        fp = self.footprints[eye]
        p = fp.detection(pan, tilt)
        rows = frame_rows_array(pan, tilt)
        d_cam = direction(image[0], image[1])  # the image errors are the camera-frame angles
        d_unit = rows.T @ np.asarray(d_cam)
        cosang = fp.dirs @ d_unit
        w = p * np.exp((cosang - 1.0) / (self.model.cell_rad**2))
        total = float(w.sum())
        if total <= 0.0:
            return
        self.mass = w / total
        self.absent = 0.0
        self.looks += 1

    def present(self) -> float:
        """The probability that a target is present (somewhere in the field of regard)."""
        return float(self.mass.sum())

    def image(self) -> FloatArray:
        """The belief on the full (elevation x azimuth) grid, ``(n_el, n_az)``, per unit of
        mass (cells outside the field of regard are NaN); row 0 is the lowest elevation."""
        full = np.full(self.keep.size, np.nan)
        full[self.keep] = self.mass
        return full.reshape(self.shape)
