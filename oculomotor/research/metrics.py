"""Behaviour-study metrics of a run: detection latency, visual-field coverage, binocular overlap,
the saccadic main sequence and inter-saccade intervals.

Every public function is a pure function of ``(scenario, result)`` (the
:class:`~oculomotor.scenario.model.Scenario` that was run and its
:class:`~oculomotor.sim.result.SimResult`) and returns a record of plain floats, ints, bools and
None (``as_dict()`` gives a JSON/Parquet-ready dict); :func:`research_metrics` bundles them into
one flat dict, one Parquet row per run.

Geometry
--------
All directions are *directions at infinity* in the head frame (X forward, Y left, Z up): the
eyes' positions on the head (parallax) are ignored for coverage and overlap, which are
properties of where the cameras look, not of a particular scene. Target visibility (detection)
uses each eye's real position (the target's direction *from that eye*), as the simulation does.

An eye's *footprint* at pose ``(pan, tilt)`` (unit-frame angles) is the set of directions its
pinhole image contains: with ``c = R(pan, tilt)^T d_unit`` the camera-frame direction
(:func:`~oculomotor.models.kinematics.k_im`'s rotation), ``c_x > 0``,
``|c_y| <= tan(fov_h / 2) c_x`` and ``|c_z| <= tan(fov_v / 2) c_x``: exactly
:meth:`~oculomotor.models.kinematics.Pinhole.in_view` (a rectangle in the image, not in angles;
its solid angle is ``4 asin(sin(fov_h / 2) sin(fov_v / 2))``).

Coverage and overlap are measured on a fixed quasi-uniform grid of directions, a Fibonacci
sphere of ``n_grid`` points (:func:`sphere_grid`), each standing for ``4 pi / n_grid``
steradians; the grid error on a fraction is about a percent at the default 4096 points.

An eye's *field of regard* is the set of directions it can see from some pose its unit can
reach: the union of its footprints over the pan x tilt range, computed as the union over a
lattice of poses spanning the range (endpoints included, spaced at most 1/8 of the narrower
field of view), united with every direction the run's own poses covered (so a covered fraction
never exceeds 1).
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from oculomotor.automaton.chart import Event, Mode
from oculomotor.models.geometry import (
    angles_array,
    direction_array,
    frame_matrix,
    frame_rows_array,
    to_camera_array,
    to_unit_array,
)
from oculomotor.models.head import Mount
from oculomotor.models.kinematics import Pinhole
from oculomotor.scenario.model import Scenario
from oculomotor.sim.metrics import finished_saccade_table, fit_peak_speed, saccade_table
from oculomotor.sim.result import SimResult

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

DEFAULT_GRID = 4096
# detection transitions: scan -> smooth_pursuit / saccade because the eye saw a target
DETECTION_CAUSES = frozenset((Event.DETECTED_TRACK.value, Event.DETECTED_FAR.value))
# ticks per chunk of footprint masks (rounded to whole 1-s windows): bounds the memory of a long
# run to ~ chunk x n_grid x 8 bytes per temporary
_CHUNK_TICKS = 512


# ------------------------------------------------------------------ geometry
@dataclass(frozen=True)
class EyeGeometry:
    """What the geometry of one eye is: its mount, its unit's pan and tilt ranges (rad) and
    the tangents of its camera's half fields of view (``tan(fov_h / 2)``, ``tan(fov_v / 2)``:
    the image's half-width and half-height over the focal length)."""

    mount: Mount
    pan_range: tuple[float, float]
    tilt_range: tuple[float, float]
    tan_half_h: float
    tan_half_v: float

    @property
    def fov_rad(self) -> tuple[float, float]:
        """Full (horizontal, vertical) field of view."""
        return 2.0 * math.atan(self.tan_half_h), 2.0 * math.atan(self.tan_half_v)

    @property
    def rows(self) -> FloatArray:
        """(3, 3) head -> unit rotation (``rows @ v_head = v_unit``)."""
        return frame_matrix(self.mount)


def eye_geometry(scenario: Scenario) -> dict[str, EyeGeometry]:
    """Each eye's :class:`EyeGeometry`, by name, in the scenario's order."""
    out = {}
    for eye in scenario.build_head().eyes:
        cam = eye.plant.camera
        pin = Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
        f = pin.focal_px
        out[eye.name] = EyeGeometry(
            eye.mount,
            (eye.plant.pan.angle_min_rad, eye.plant.pan.angle_max_rad),
            (eye.plant.tilt.angle_min_rad, eye.plant.tilt.angle_max_rad),
            0.5 * cam.width_px / f,
            0.5 * cam.height_px / f,
        )
    return out


def sphere_grid(n: int = DEFAULT_GRID) -> FloatArray:
    """A Fibonacci sphere: ``(n, 3)`` unit vectors, quasi-uniform over the sphere (each stands
    for ``4 pi / n`` sr)."""
    if n < 1:
        raise ValueError(f"expected n >= 1, got {n}")
    i = np.arange(n, dtype=float) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    phi = i * (math.pi * (3.0 - math.sqrt(5.0)))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def in_footprint(
    pan: FloatArray | float,
    tilt: FloatArray | float,
    d_unit: FloatArray,
    tan_half_h: float,
    tan_half_v: float,
) -> BoolArray:
    """Whether unit-frame directions are in the pinhole image at poses ``(pan, tilt)``.

    ``pan``, ``tilt`` broadcast against ``d_unit[..., 0]`` (e.g. ``(m, 1)`` poses against
    ``(n,)`` directions give ``(m, n)``); ``d_unit`` is ``(..., 3)``, any positive length.
    The vectorised :meth:`Pinhole.in_view` of :func:`k_im`'s image errors. NaN angles or
    directions give False (no warning)."""
    pan = np.asarray(pan, dtype=float)
    tilt = np.asarray(tilt, dtype=float)
    cx, cy, cz = to_camera_array(pan, tilt, d_unit)
    with np.errstate(invalid="ignore"):
        return (cx > 0.0) & (np.abs(cy) <= tan_half_h * cx) & (np.abs(cz) <= tan_half_v * cx)


def _pose_masks(pan: FloatArray, tilt: FloatArray, u: FloatArray, geom: EyeGeometry) -> BoolArray:
    """:func:`in_footprint` of ``m`` poses (``pan``, ``tilt`` : (m,)) and unit-frame directions
    ``u`` (n, 3), as one float32 matrix product: ``(m, n)``. (Directions within ~1e-6 rad of an
    image edge may fall either side; the grid's own error is far larger.)"""
    pan = np.asarray(pan, dtype=float)
    tilt = np.asarray(tilt, dtype=float)
    rows = frame_rows_array(pan, tilt).astype(np.float32)  # R(pan, tilt)^T per pose
    c = (rows.reshape(-1, 3) @ u.T.astype(np.float32)).reshape(len(pan), 3, -1)
    cx, cy, cz = c[:, 0], c[:, 1], c[:, 2]
    with np.errstate(invalid="ignore"):
        return (
            (cx > 0.0)
            & (np.abs(cy) <= np.float32(geom.tan_half_h) * cx)
            & (np.abs(cz) <= np.float32(geom.tan_half_v) * cx)
        )


def footprint_masks(
    geom: EyeGeometry, pan: FloatArray, tilt: FloatArray, dirs_head: FloatArray
) -> BoolArray:
    """Which head-frame directions ``dirs_head`` (n, 3) are in the eye's image at each of the
    poses ``(pan[k], tilt[k])`` (unit frame, (m,) each): ``(m, n)``. The directions are taken
    into the unit's frame by the mount, then tested as :func:`in_footprint` does (in float32:
    one matrix product for all poses)."""
    u = to_unit_array(geom.mount, np.asarray(dirs_head, dtype=float))
    return _pose_masks(np.atleast_1d(pan), np.atleast_1d(tilt), u, geom)


def field_of_regard(geom: EyeGeometry, dirs_head: FloatArray) -> BoolArray:
    """Which of the head-frame directions ``dirs_head`` (n, 3) the eye can see from some pose
    of its range: ``(n,)`` (the union of the footprints of a lattice of poses spanning the
    range, endpoints included, spaced at most 1/8 of the narrower field of view)."""
    u = to_unit_array(geom.mount, dirs_head)
    step = min(geom.fov_rad) / 8.0
    (p0, p1), (t0, t1) = geom.pan_range, geom.tilt_range
    pans = np.linspace(p0, p1, max(2, math.ceil((p1 - p0) / step) + 1))
    tilts = np.linspace(t0, t1, max(2, math.ceil((t1 - t0) / step) + 1))
    P, T = (a.ravel() for a in np.meshgrid(pans, tilts))
    seen = np.zeros(len(u), dtype=bool)
    for k in range(0, len(P), _CHUNK_TICKS):
        sl = slice(k, k + _CHUNK_TICKS)
        seen |= _pose_masks(P[sl], T[sl], u, geom).any(axis=0)
    return seen


@functools.lru_cache(maxsize=16)
def _grid_regard(geom: EyeGeometry, n_grid: int) -> BoolArray:
    """:func:`field_of_regard` on :func:`sphere_grid` (``n_grid``), kept for the next run of
    the same geometry (read-only)."""
    out = field_of_regard(geom, sphere_grid(n_grid))
    out.setflags(write=False)
    return out


def _tans(geom: EyeGeometry) -> tuple[float, float]:
    return geom.tan_half_h, geom.tan_half_v


def _eyes(scenario: Scenario, result: SimResult) -> dict[str, EyeGeometry]:
    """The geometry of the result's eyes that the scenario has, in the result's order."""
    geo = eye_geometry(scenario)
    return {name: geo[name] for name in result.eyes if name in geo}


def _window_ticks(result: SimResult) -> int:
    return max(1, round(1.0 / result.period_s))


def _chunks(n: int, w: int) -> Iterator[slice]:
    size = max(w, (_CHUNK_TICKS // w) * w)
    for k in range(0, n, size):
        yield slice(k, min(n, k + size))


# ------------------------------------------------------------------ 1. detection
@dataclass(frozen=True)
class TargetDetection:
    """When one target could be seen, was in view, and was detected (s of simulated time; None:
    never).

    - ``detectable_s``: the first tick at which some eye could see the target from a pose its
      unit can reach: the target's direction from that eye (unit-frame pan, tilt), with the pan
      and tilt clipped to the unit's range (pan tried also +-2 pi), falls in the footprint of
      that clipped pose. (Inside the range that is always so; outside it, it is the unit's
      range widened by half the field of view along the middle of each edge, a little less
      at the corners, where the image's corners are.)
    - ``in_view_s``: the first tick at which the target is in some eye's image at the eye's
      recorded pose (the state the frame was taken in).
    - ``detected_s``: the first tick at which some eye detects it: a detection transition
      (``detected_track`` / ``detected_far``) of an eye that has it in view at that tick or
      the one before, or an eye that starts out of the scan mode (on target) with it in view
      at tick 0.
    - ``latency_s`` = ``detected_s - detectable_s``; ``in_view_latency_s`` =
      ``in_view_s - detectable_s`` (None when either is None).
    """

    target: int
    detectable: bool
    detectable_s: float | None
    in_view_s: float | None
    detected_s: float | None
    latency_s: float | None
    in_view_latency_s: float | None
    detected_by: str | None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _first(mask: BoolArray, t: FloatArray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _sub(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else float(a - b)


def target_unit_angles(
    scenario: Scenario, result: SimResult, target: int, eye: str
) -> tuple[FloatArray, FloatArray]:
    """The unit-frame (pan, tilt) of target ``target``'s direction from ``eye``, per tick of the
    result: two ``(n_ticks,)`` arrays (rad; pan in (-pi, pi], NaN where the target is at the
    eye)."""
    geom = eye_geometry(scenario)[eye]
    pts = scenario.targets[target].point(result.t) - np.asarray(geom.mount.position_m)
    v = to_unit_array(geom.mount, pts)
    zero = ~np.any(v != 0.0, axis=1)
    v[zero] = np.nan
    return angles_array(v)


def detection_times(scenario: Scenario, result: SimResult) -> list[TargetDetection]:
    """One :class:`TargetDetection` per target of the scenario (empty without targets)."""
    eyes = _eyes(scenario, result)
    t = np.asarray(result.t, dtype=float)
    n = len(t)
    out = []
    by_eye: dict[str, list[int]] = {name: [] for name in eyes}
    for tr in result.transitions:
        if tr.eye in by_eye and tr.cause in DETECTION_CAUSES and 0 <= tr.tick < n:
            by_eye[tr.eye].append(tr.tick)
    for i in range(len(scenario.targets)):
        detectable = np.zeros(n, dtype=bool)
        in_view = np.zeros(n, dtype=bool)
        detected = np.zeros(n, dtype=bool)
        who = np.full(n, -1)
        for j, (name, geom) in enumerate(eyes.items()):
            pan, tilt = target_unit_angles(scenario, result, i, name)
            d = direction_array(pan, tilt)
            tans = _tans(geom)
            for shift in (0.0, 2 * math.pi, -2 * math.pi):
                cp = np.clip(pan + shift, *geom.pan_range)
                ctl = np.clip(tilt, *geom.tilt_range)
                detectable |= in_footprint(cp, ctl, d, *tans)
            trace = result.eyes[name]
            seen = in_footprint(trace.pan, trace.tilt, d, *tans)
            in_view |= seen
            mine = np.zeros(n, dtype=bool)
            ticks = np.asarray(by_eye[name], dtype=int)
            if ticks.size:
                ok = seen[ticks] | seen[np.maximum(ticks - 1, 0)]
                mine[ticks[ok]] = True
            if n and trace.mode[0] != Mode.SCAN.value and seen[0]:
                mine[0] = True
            who[mine & ~detected] = j
            detected |= mine
        det_s, view_s, det_at = _first(detectable, t), _first(in_view, t), _first(detected, t)
        names = list(eyes)
        k = np.flatnonzero(detected)
        out.append(
            TargetDetection(
                target=i,
                detectable=det_s is not None,
                detectable_s=det_s,
                in_view_s=view_s,
                detected_s=det_at,
                latency_s=_sub(det_at, det_s),
                in_view_latency_s=_sub(view_s, det_s),
                detected_by=names[int(who[k[0]])] if k.size else None,
            )
        )
    return out


# ------------------------------------------------------------------ 2./3. coverage, overlap
@dataclass(frozen=True)
class EyeCoverage:
    """Coverage of one eye, or of the union of the eyes (fractions of that field of regard).

    - ``field_of_regard_sr``: the field of regard's solid angle (sr);
    - ``per_s``: the mean, over the run's whole 1-s windows (the one partial window when the run
      is shorter), of the fraction of the field of regard covered in the window (the union of
      the footprints of its ticks);
    - ``cumulative``: the fraction covered at some tick of the run;
    - ``instant``: the mean over ticks of the fraction covered at that tick (for one eye: its
      footprint's solid angle over the field of regard's).
    """

    field_of_regard_sr: float
    per_s: float | None
    cumulative: float | None
    instant: float | None


@dataclass(frozen=True)
class Coverage:
    """Visual-field coverage of a run: per eye and for the union of the eyes
    (:class:`EyeCoverage`), on ``n_grid`` directions, over ``windows`` 1-s windows."""

    eyes: dict[str, EyeCoverage]
    union: EyeCoverage
    n_grid: int
    windows: int

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class BinocularOverlap:
    """Binocular overlap of the first two eyes (per tick: the solid angle both footprints
    contain over that of their union, on the grid).

    - ``mean``: its mean over the run's ticks; ``scan_mean``: over the ticks both eyes scan
      (None when they never do); ``scan_ticks``: how many those are;
    - ``target_both_fraction``: the fraction of ticks on which the primary target (the trace's
      ``target_pan``/``target_tilt``) is in both images (NaN truths count as not seen);
    - ``visible_both_fraction``: the fraction of ticks on which both eyes observe a target
      (``visible``).
    """

    eyes: tuple[str, str]
    mean: float | None
    scan_mean: float | None
    scan_ticks: int
    target_both_fraction: float
    visible_both_fraction: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class _Pass:
    """What one pass over the footprint masks gathers (counts are grid directions)."""

    names: list[str]
    n_grid: int
    windows: int = 0
    regard: dict[str, BoolArray] = field(default_factory=dict)
    covered: dict[str, BoolArray] = field(default_factory=dict)  # ever covered
    inst: dict[str, FloatArray] = field(default_factory=dict)  # (n_ticks,) covered per tick
    win: dict[str, FloatArray] = field(default_factory=dict)  # (windows,) covered per window
    overlap: FloatArray | None = None  # (n_ticks,) both / either of the first two eyes


def _footprint_pass(scenario: Scenario, result: SimResult, n_grid: int) -> _Pass:
    """Footprint masks ``(ticks, n_grid)`` per eye, chunk by chunk (whole 1-s windows per
    chunk), reduced to what coverage and overlap need."""
    eyes = _eyes(scenario, result)
    names = list(eyes)
    dirs = sphere_grid(n_grid)
    n = len(result.t)
    w = _window_ticks(result)
    full = n // w
    out = _Pass(names, n_grid, windows=full if full else min(n, 1))
    keys = [*names, "union"]
    units = {name: to_unit_array(g.mount, dirs) for name, g in eyes.items()}
    for name in keys:
        out.covered[name] = np.zeros(n_grid, dtype=bool)
        out.inst[name] = np.zeros(n)
        out.win[name] = np.zeros(out.windows)
    pair = names[:2] if len(names) >= 2 else None
    if pair is not None:
        out.overlap = np.full(n, np.nan)
    for sl in _chunks(n, w):
        m_ticks = sl.stop - sl.start
        masks = {}
        for name, g in eyes.items():
            tr = result.eyes[name]
            masks[name] = _pose_masks(tr.pan[sl], tr.tilt[sl], units[name], g)
        if names:
            masks["union"] = np.logical_or.reduce([masks[name] for name in names])
        else:
            masks["union"] = np.zeros((m_ticks, n_grid), dtype=bool)
        # the chunk starts on a window boundary; its whole windows, or the one short window
        w0 = sl.start // w
        nw = (min(sl.stop, full * w) - sl.start) // w if full else 1
        span = nw * w if full else m_ticks
        for name in keys:
            m = masks[name]
            out.covered[name] |= m.any(axis=0)
            out.inst[name][sl] = m.sum(axis=1)
            if nw > 0:
                per = m[:span].reshape(nw, -1, n_grid).any(axis=1).sum(axis=1)
                out.win[name][w0 : w0 + nw] = per
        if out.overlap is not None and pair is not None:
            a, b = masks[pair[0]], masks[pair[1]]
            both = (a & b).sum(axis=1)
            either = (a | b).sum(axis=1)
            out.overlap[sl] = np.where(either > 0, both / np.maximum(either, 1), np.nan)
    regard_union = np.zeros(n_grid, dtype=bool)
    for name, g in eyes.items():
        # every direction covered is in the field of regard, so the windows' and ticks'
        # counts are counts inside it
        out.regard[name] = _grid_regard(g, n_grid) | out.covered[name]
        regard_union |= out.regard[name]
    out.regard["union"] = regard_union
    return out


def _coverage_of(p: _Pass, name: str, n_ticks: int) -> EyeCoverage:
    regard = int(p.regard[name].sum())
    sr = 4.0 * math.pi * regard / p.n_grid
    if regard == 0 or n_ticks == 0:
        return EyeCoverage(sr, None, None, None)
    return EyeCoverage(
        sr,
        float(np.mean(p.win[name]) / regard) if p.windows else None,
        float(np.sum(p.covered[name] & p.regard[name]) / regard),
        float(np.mean(p.inst[name]) / regard),
    )


def _coverage(p: _Pass, n_ticks: int) -> Coverage:
    return Coverage(
        {name: _coverage_of(p, name, n_ticks) for name in p.names},
        _coverage_of(p, "union", n_ticks),
        p.n_grid,
        p.windows,
    )


def visual_coverage(scenario: Scenario, result: SimResult, n_grid: int = DEFAULT_GRID) -> Coverage:
    """Visual-field coverage per eye and for the union of the eyes (:class:`Coverage`), on a
    Fibonacci sphere of ``n_grid`` directions."""
    return _coverage(_footprint_pass(scenario, result, n_grid), len(result.t))


def _target_both(scenario: Scenario, result: SimResult, pair: list[str]) -> float:
    geo = eye_geometry(scenario)
    seen = []
    for name in pair:
        tr, g = result.eyes[name], geo[name]
        d = direction_array(tr.target_pan, tr.target_tilt)
        seen.append(in_footprint(tr.pan, tr.tilt, d, *_tans(g)))
    n = len(result.t)
    return float(np.mean(seen[0] & seen[1])) if n else 0.0


def _binocular(scenario: Scenario, result: SimResult, p: _Pass) -> BinocularOverlap | None:
    if len(p.names) < 2 or p.overlap is None:
        return None
    a, b = p.names[:2]
    ov = p.overlap
    ta, tb = result.eyes[a], result.eyes[b]
    scan = (ta.mode == Mode.SCAN.value) & (tb.mode == Mode.SCAN.value)
    ok = np.isfinite(ov)
    n = len(ov)
    return BinocularOverlap(
        (a, b),
        float(np.mean(ov[ok])) if ok.any() else None,
        float(np.mean(ov[ok & scan])) if (ok & scan).any() else None,
        int(scan.sum()),
        _target_both(scenario, result, [a, b]),
        float(np.mean(ta.visible & tb.visible)) if n else 0.0,
    )


def binocular_overlap(
    scenario: Scenario, result: SimResult, n_grid: int = DEFAULT_GRID
) -> BinocularOverlap | None:
    """:class:`BinocularOverlap` of the result's first two eyes (None for one eye)."""
    return _binocular(scenario, result, _footprint_pass(scenario, result, n_grid))


# ------------------------------------------------------------------ 4. main sequence
@dataclass(frozen=True)
class MainSequence:
    """The saccadic main sequence of a run, pooled over eyes (:func:`saccade_table`'s rows;
    saccades still under way at the end of the run are left out).

    - ``amplitude_deg``, ``duration_s``, ``peak_speed_deg_s``: per saccade, in table order;
    - ``n``: saccades used; ``intercept_ms``, ``slope_ms_per_deg``, ``duration_r2``: the
      least-squares line ``duration = a + b amplitude`` (None with fewer than 2 saccades or no
      spread of amplitudes; ``duration_r2`` None when every duration is the same);
    - ``vmax_deg_s``, ``c_deg``: the fit ``peak = V (1 - exp(-amplitude / C))`` (scipy
      ``curve_fit``, V, C > 0; None with fewer than 3 saccades or when the fit fails).
    """

    amplitude_deg: list[float]
    duration_s: list[float]
    peak_speed_deg_s: list[float]
    n: int
    intercept_ms: float | None
    slope_ms_per_deg: float | None
    duration_r2: float | None
    vmax_deg_s: float | None
    c_deg: float | None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def main_sequence(scenario: Scenario | None, result: SimResult) -> MainSequence:
    """The :class:`MainSequence` of a run (``scenario`` is not needed; kept for a uniform
    signature)."""
    rows = finished_saccade_table(result)
    amp = np.array([r["amplitude_deg"] for r in rows], dtype=float)
    dur = np.array([r["duration_s"] for r in rows], dtype=float)
    peak = np.array([r["peak_speed_deg_s"] for r in rows], dtype=float)
    ok = np.isfinite(amp) & np.isfinite(dur) & np.isfinite(peak)
    amp, dur, peak = amp[ok], dur[ok], peak[ok]
    a = b = r2 = None
    if len(amp) >= 2 and np.ptp(amp) > 1e-9:
        X = np.column_stack([np.ones_like(amp), amp])
        coef, *_ = np.linalg.lstsq(X, dur, rcond=None)
        a, b = float(coef[0]) * 1e3, float(coef[1]) * 1e3
        ss_tot = float(np.sum((dur - dur.mean()) ** 2))
        if ss_tot > 0:
            r2 = 1.0 - float(np.sum((dur - X @ coef) ** 2)) / ss_tot
    v, c = fit_peak_speed(amp, peak)
    return MainSequence(amp.tolist(), dur.tolist(), peak.tolist(), len(amp), a, b, r2, v, c)


# ------------------------------------------------------------------ 5. intervals
@dataclass(frozen=True)
class IntervalStats:
    """Inter-saccade intervals of one eye (or pooled over eyes): the times (s) between
    consecutive saccade onsets (first ticks of each stretch in the saccade mode).
    ``n`` intervals; mean, median and min (None without intervals); ``cv`` the coefficient of
    variation, sample std (ddof 1) over mean (None with fewer than 2 intervals)."""

    intervals_s: list[float]
    n: int
    mean_s: float | None
    median_s: float | None
    min_s: float | None
    cv: float | None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _stats(iv: FloatArray) -> IntervalStats:
    n = len(iv)
    if n == 0:
        return IntervalStats([], 0, None, None, None, None)
    mean = float(np.mean(iv))
    cv = float(np.std(iv, ddof=1) / mean) if n >= 2 and mean > 0 else None
    return IntervalStats(iv.tolist(), n, mean, float(np.median(iv)), float(np.min(iv)), cv)


def saccade_onsets(result: SimResult, eye: str) -> FloatArray:
    """Times (s) of ``eye``'s saccade onsets, from the trace's modes."""
    s = (result.eyes[eye].mode == Mode.SACCADE.value).astype(int)
    on = np.flatnonzero(np.diff(np.r_[0, s]) == 1)
    return np.asarray(result.t, dtype=float)[on]


def saccade_intervals(
    scenario: Scenario | None, result: SimResult
) -> tuple[dict[str, IntervalStats], IntervalStats]:
    """Per eye :class:`IntervalStats`, and those of every eye's intervals pooled (intervals are
    never taken across eyes). ``scenario`` is not needed (a uniform signature)."""
    per = {name: _stats(np.diff(saccade_onsets(result, name))) for name in result.eyes}
    pooled = [np.asarray(s.intervals_s, dtype=float) for s in per.values()]
    return per, _stats(np.concatenate(pooled) if pooled else np.zeros(0))


# ------------------------------------------------------------------ 6. bundle
def key_suffix(name: str) -> str:
    """An eye name as a snake_case key suffix (lower case, other than [a-z0-9] to ``_``)."""
    out = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")
    return out or "eye"


def _r(x: float | None, nd: int = 6) -> float | None:
    return None if x is None else round(float(x), nd)


def _run_metrics(scenario: Scenario, result: SimResult) -> dict[str, Any]:
    """Run: ``sim_time_s``, ``ticks_n``, ``eyes_n``, ``targets_n``."""
    return {
        "sim_time_s": _r(result.sim_time_s),
        "ticks_n": len(result.t),
        "eyes_n": len(result.eyes),
        "targets_n": len(scenario.targets),
    }


def _detection_metrics(scenario: Scenario, result: SimResult) -> dict[str, Any]:
    """Detection (:func:`detection_times`; the primary target, ``targets[0]``):
    ``target_detectable`` (bool: detectable at some tick), ``target_detectable_s`` (first
    detectable), ``target_in_view_s`` (first in some eye's image), ``target_detected_s``
    (first detected), ``detection_latency_s`` (detected - detectable), ``in_view_latency_s``
    (in view - detectable), ``detected_by`` (str, the eye). Over all targets:
    ``targets_detectable_n``, ``targets_detected_n``, ``detection_latency_s_max`` (the
    largest latency of the detected targets)."""
    det = detection_times(scenario, result)
    first = det[0] if det else None
    out: dict[str, Any] = {}
    out["target_detectable"] = bool(first.detectable) if first else False
    out["target_detectable_s"] = _r(first.detectable_s) if first else None
    out["target_in_view_s"] = _r(first.in_view_s) if first else None
    out["target_detected_s"] = _r(first.detected_s) if first else None
    out["detection_latency_s"] = _r(first.latency_s) if first else None
    out["in_view_latency_s"] = _r(first.in_view_latency_s) if first else None
    out["detected_by"] = first.detected_by if first else None
    lat = [d.latency_s for d in det if d.latency_s is not None]
    out["targets_detectable_n"] = sum(d.detectable for d in det)
    out["targets_detected_n"] = sum(d.detected_s is not None for d in det)
    out["detection_latency_s_max"] = _r(max(lat)) if lat else None
    return out


def _coverage_metrics(cov: Coverage, n_grid: int) -> dict[str, Any]:
    """Coverage (:func:`visual_coverage`; for ``union`` and each ``<eye>``):
    ``coverage_per_s_<x>``, ``coverage_cumulative_<x>``, ``coverage_instant_<x>``,
    ``field_of_regard_sr_<x>``; and ``coverage_windows_n``, ``coverage_grid_n``."""
    out: dict[str, Any] = {"coverage_grid_n": n_grid, "coverage_windows_n": cov.windows}
    for sfx, c in [("union", cov.union)] + [(key_suffix(k), v) for k, v in cov.eyes.items()]:
        out[f"coverage_per_s_{sfx}"] = _r(c.per_s)
        out[f"coverage_cumulative_{sfx}"] = _r(c.cumulative)
        out[f"coverage_instant_{sfx}"] = _r(c.instant)
        out[f"field_of_regard_sr_{sfx}"] = _r(c.field_of_regard_sr)
    return out


def _binocular_metrics(bino: BinocularOverlap | None) -> dict[str, Any]:
    """Binocular (:func:`binocular_overlap`, the first two eyes; None with one eye):
    ``binocular_overlap_mean``, ``binocular_overlap_scan_mean``, ``binocular_scan_ticks``,
    ``binocular_target_both_fraction``, ``binocular_visible_both_fraction``."""
    return {
        "binocular_overlap_mean": _r(bino.mean) if bino else None,
        "binocular_overlap_scan_mean": _r(bino.scan_mean) if bino else None,
        "binocular_scan_ticks": bino.scan_ticks if bino else None,
        "binocular_target_both_fraction": _r(bino.target_both_fraction) if bino else None,
        "binocular_visible_both_fraction": _r(bino.visible_both_fraction) if bino else None,
    }


def _saccade_metrics(scenario: Scenario, result: SimResult) -> dict[str, Any]:
    """Main sequence (:func:`main_sequence`): ``saccades_n`` (every saccade of the table),
    ``saccades_n_<eye>``, ``main_sequence_n`` (finished saccades, used by the fits),
    ``saccade_amplitude_mean_deg``, ``saccade_duration_mean_s``,
    ``saccade_peak_speed_mean_deg_s``, ``main_sequence_intercept_ms``,
    ``main_sequence_slope_ms_per_deg``, ``main_sequence_duration_r2``,
    ``main_sequence_vmax_deg_s``, ``main_sequence_c_deg``."""
    table = saccade_table(result)
    out: dict[str, Any] = {"saccades_n": len(table)}
    for name in result.eyes:
        out[f"saccades_n_{key_suffix(name)}"] = sum(r["eye"] == name for r in table)
    ms = main_sequence(scenario, result)
    out["main_sequence_n"] = ms.n
    out["saccade_amplitude_mean_deg"] = _r(float(np.mean(ms.amplitude_deg))) if ms.n else None
    out["saccade_duration_mean_s"] = _r(float(np.mean(ms.duration_s))) if ms.n else None
    out["saccade_peak_speed_mean_deg_s"] = _r(float(np.mean(ms.peak_speed_deg_s))) if ms.n else None
    out["main_sequence_intercept_ms"] = _r(ms.intercept_ms)
    out["main_sequence_slope_ms_per_deg"] = _r(ms.slope_ms_per_deg)
    out["main_sequence_duration_r2"] = _r(ms.duration_r2)
    out["main_sequence_vmax_deg_s"] = _r(ms.vmax_deg_s)
    out["main_sequence_c_deg"] = _r(ms.c_deg)
    return out


def _interval_metrics(scenario: Scenario, result: SimResult) -> dict[str, Any]:
    """Inter-saccade intervals (:func:`saccade_intervals`; pooled without a suffix, and per
    ``<eye>``): ``isi_n``, ``isi_mean_s``, ``isi_median_s``, ``isi_min_s``, ``isi_cv``."""
    per, pooled = saccade_intervals(scenario, result)
    out: dict[str, Any] = {}
    for sfx, s in [("", pooled)] + [(f"_{key_suffix(k)}", v) for k, v in per.items()]:
        out[f"isi_n{sfx}"] = s.n
        out[f"isi_mean_s{sfx}"] = _r(s.mean_s)
        out[f"isi_median_s{sfx}"] = _r(s.median_s)
        out[f"isi_min_s{sfx}"] = _r(s.min_s)
        out[f"isi_cv{sfx}"] = _r(s.cv)
    return out


def research_metrics(
    scenario: Scenario, result: SimResult, n_grid: int = DEFAULT_GRID
) -> dict[str, Any]:
    """Every metric of this module as one FLAT dict of scalars (floats, ints, bools, None),
    stable snake_case keys; ``<eye>`` is each eye's :func:`key_suffix` (per-eye keys exist for
    every eye of the result). Times in s, angles in deg, solid angles in sr, fractions in
    [0, 1]; None: not defined for this run.

    The keys, family by family in this order: run (:func:`_run_metrics`), detection
    (:func:`_detection_metrics`), coverage (:func:`_coverage_metrics`), binocular
    (:func:`_binocular_metrics`), main sequence (:func:`_saccade_metrics`) and inter-saccade
    intervals (:func:`_interval_metrics`); each family's docstring names its keys.
    """
    out = _run_metrics(scenario, result)
    out.update(_detection_metrics(scenario, result))
    # coverage and binocular overlap share one pass over the eyes' footprints
    p = _footprint_pass(scenario, result, n_grid)
    out.update(_coverage_metrics(_coverage(p, len(result.t)), n_grid))
    out.update(_binocular_metrics(_binocular(scenario, result, p)))
    out.update(_saccade_metrics(scenario, result))
    out.update(_interval_metrics(scenario, result))
    return out


__all__ = [
    "DEFAULT_GRID",
    "BinocularOverlap",
    "Coverage",
    "EyeCoverage",
    "EyeGeometry",
    "IntervalStats",
    "MainSequence",
    "TargetDetection",
    "binocular_overlap",
    "detection_times",
    "eye_geometry",
    "field_of_regard",
    "footprint_masks",
    "in_footprint",
    "key_suffix",
    "main_sequence",
    "research_metrics",
    "saccade_intervals",
    "saccade_onsets",
    "sphere_grid",
    "target_unit_angles",
    "visual_coverage",
]
