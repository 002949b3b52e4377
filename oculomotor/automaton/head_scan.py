"""Head scan policies: where two (or more) eyes look while they search, together.

A head policy has ``for_head(view: HeadView, seed: int) -> {eye name: ScanPolicy}`` (bound
once per run, before the eyes are built; ``seed`` is the run's, for policies that draw) and
``yoked``: whether the eyes move between fixations in step (the coordinator then holds an eye
that ends its dwell first until the others do, see
:class:`~oculomotor.automaton.head.HeadCoordinator`). The per-eye policies are ordinary
:class:`~oculomotor.automaton.scan.ScanPolicy` objects, so a head policy may share state
between its eyes (the chameleon's choice depends on where the other eye looks).

Shipped (``[scan] policy = ...`` in a behaviour file):

- :class:`ChameleonScan` (``"chameleon"``): each eye its own fixations over its own range;
  when an eye picks its next fixation while another eye looks forward (positive
  forward/backward component), it picks a backward one with probability
  ``opposite_probability``, and vice versa (the paper: "if one eye scans forward, then with a
  high probability, the other will point backwards").
- :class:`ConjugateScan` (``"human"``): both eyes on one fixation point at ``distance_m``,
  verging on it; the points cover every direction all eyes can reach.
- :class:`YokedScan` (``"owl"``): the eyes fixed to each other, the pair moved as one: every
  eye at the same unit-frame angles, over the range all units share.

An eye's *forward/backward component*
(:func:`~oculomotor.models.geometry.forward_component`) is its line of sight's projection on
the head's forward axis: +1 straight ahead, -1 straight behind.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from oculomotor import values as v
from oculomotor.automaton.config import FixationCycle
from oculomotor.automaton.scan import ScanPolicy, UnitView, cover_centres
from oculomotor.errors import ConfigError
from oculomotor.models.geometry import (
    angles_array,
    direction_array,
    forward_component,
    to_unit_array,
)
from oculomotor.models.head import Mount

# A fixation whose forward/backward component is within this of 0 (looking sideways) counts
# as both forward and backward.
SIDEWAYS = 0.05


class HeadView(NamedTuple):
    """What a head policy may know: each eye's name, mount and unit (ranges, field of view);
    each unit's (pan, tilt) :class:`~oculomotor.models.plant.AxisPlant` s (a policy that
    times its moves reads their bounds; empty when not known) and the camera's frame period."""

    eyes: tuple[str, ...]
    mounts: tuple[Mount, ...]
    units: tuple[UnitView, ...]
    axes: tuple[tuple[Any, Any], ...] = ()
    period_s: float = 1.0 / 30.0


def _grid(unit: UnitView, overlap: float) -> list[tuple[float, float]]:
    pans = cover_centres(*unit.pan_range, unit.fov_h, overlap)
    tilts = cover_centres(*unit.tilt_range, unit.fov_v, overlap)
    out: list[tuple[float, float]] = []
    for i, t in enumerate(sorted(tilts, reverse=True)):
        out += [(p, t) for p in (pans if i % 2 == 0 else pans[::-1])]
    return out


# ------------------------------------------------------------------ chameleon
@dataclass
class _ChameleonShared:
    rng: np.random.Generator
    current: dict[str, float] = field(default_factory=dict)  # eye -> forward component now


@dataclass
class _ChameleonEye:
    """One eye's fixations of a :class:`ChameleonScan` (drawn as the eye asks for them)."""

    name: str
    cells: tuple[tuple[float, float], ...]
    forward: tuple[float, ...]
    p: float
    dwell_s: float
    shared: _ChameleonShared
    visits: list[int] = field(default_factory=list)
    chosen: dict[int, tuple[float, float]] = field(default_factory=dict)
    last: int | None = None

    def __post_init__(self) -> None:
        self.visits = [0] * len(self.cells)

    def fixation(self, eye: str, index: int) -> tuple[float, float]:
        hit = self.chosen.get(index)
        if hit is not None:
            return hit
        sh = self.shared
        others = [f for name, f in sh.current.items() if name != self.name]
        idx = list(range(len(self.cells)))
        if others:
            other = others[0]
            want_back = other > 0.0
            if sh.rng.random() >= self.p:
                want_back = not want_back  # the less probable choice: the same side
            if abs(other) <= SIDEWAYS:  # the other looks sideways: either side
                group = idx
            else:
                group = [
                    i
                    for i in idx
                    if abs(self.forward[i]) <= SIDEWAYS or ((self.forward[i] < 0) == want_back)
                ]
            idx = group or idx
        # the least-visited cells of the group first (every cell is seen, cycle after cycle),
        # of those the nearest to where the eye looks (short moves leave time to look)
        least = min(self.visits[i] for i in idx)
        pick = [i for i in idx if self.visits[i] == least]
        here = self.cells[self.last] if self.last is not None else (0.0, 0.0)
        dist = [abs(self.cells[i][0] - here[0]) + abs(self.cells[i][1] - here[1]) for i in pick]
        near = min(dist)
        pick = [i for i, d in zip(pick, dist, strict=True) if d <= near + 1e-9]
        i = pick[int(sh.rng.integers(len(pick)))]
        self.last = i
        self.visits[i] += 1
        sh.current[self.name] = self.forward[i]
        out = self.cells[i]
        self.chosen = {index: out}  # an eye asks again for the same index, never for older
        return out


@dataclass(frozen=True)
class ChameleonScan:
    """Independent fixations per eye, negatively correlated between eyes (see module)."""

    opposite_probability: float = 0.9
    overlap: float = 0.15
    dwell_s: float = 0.5
    yoked = False

    def __post_init__(self) -> None:
        v.SCAN_OPPOSITE.check(self.opposite_probability)
        v.SCAN_OVERLAP.check(self.overlap)
        v.SCAN_DWELL.check(self.dwell_s)

    def for_head(self, view: HeadView, seed: int = 0) -> dict[str, ScanPolicy]:
        shared = _ChameleonShared(np.random.default_rng(seed))
        out: dict[str, ScanPolicy] = {}
        for name, mount, unit in zip(view.eyes, view.mounts, view.units, strict=True):
            cells = tuple(_grid(unit, self.overlap))
            fwd = tuple(forward_component(mount, p, t) for p, t in cells)
            out[name] = _ChameleonEye(
                name, cells, fwd, self.opposite_probability, self.dwell_s, shared
            )
        return out


# ------------------------------------------------------------------ owl
@dataclass(frozen=True)
class YokedScan:
    """Eyes fixed to each other: the same unit-frame fixations for every eye, over the range
    all units share (a snake over the grid spaced by the narrowest field of view)."""

    overlap: float = 0.15
    dwell_s: float = 0.5
    yoked = True

    def __post_init__(self) -> None:
        v.SCAN_OVERLAP.check(self.overlap)
        v.SCAN_DWELL.check(self.dwell_s)

    def for_head(self, view: HeadView, seed: int = 0) -> dict[str, ScanPolicy]:
        u = view.units
        pan = (max(v.pan_range[0] for v in u), min(v.pan_range[1] for v in u))
        tilt = (max(v.tilt_range[0] for v in u), min(v.tilt_range[1] for v in u))
        if pan[0] > pan[1] or tilt[0] > tilt[1]:
            raise ConfigError(
                "the eyes' units share no range of angles to move through as one",
                key="scan.policy",
            )
        common = UnitView(pan, tilt, min(v.fov_h for v in u), min(v.fov_v for v in u))
        cycle = FixationCycle(tuple(_grid(common, self.overlap)), self.dwell_s)
        return {name: cycle for name in view.eyes}


# ------------------------------------------------------------------ human
def _reachable(unit: UnitView, mount: Mount, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit-frame (pan, tilt) of head-frame ``points`` (n, 3) for this eye, and whether its
    unit can point at each."""
    pan, tilt = angles_array(to_unit_array(mount, points - np.asarray(mount.position_m)))
    ok = (
        (pan >= unit.pan_range[0])
        & (pan <= unit.pan_range[1])
        & (tilt >= unit.tilt_range[0])
        & (tilt <= unit.tilt_range[1])
    )
    return np.column_stack([pan, tilt]), ok


def _directions(step: float) -> np.ndarray:
    """Head-frame (azimuth, elevation) on a grid of ``step`` radians (azimuth in (-pi, pi])."""
    az = np.arange(-math.pi + step, math.pi + 1e-12, step)
    el = np.arange(-math.pi / 2 + step, math.pi / 2 - 1e-12, step)
    A, E = np.meshgrid(az, el)
    return np.column_stack([A.ravel(), E.ravel()])


def _points(dirs: np.ndarray, r: float) -> np.ndarray:
    return r * direction_array(dirs[:, 0], dirs[:, 1])


@dataclass(frozen=True)
class ConjugateScan:
    """Both eyes on one fixation point ``distance_m`` from the head's centre, verging on it.
    The points are chosen (greedily, fewest first) so that every direction all eyes can reach
    is seen by every eye at some point of the cycle; visited as a nearest-neighbour tour."""

    distance_m: float = 2.0
    overlap: float = 0.15
    dwell_s: float = 0.5
    yoked = True

    def __post_init__(self) -> None:
        v.SCAN_DISTANCE.check(self.distance_m)
        v.SCAN_OVERLAP.check(self.overlap)
        v.SCAN_DWELL.check(self.dwell_s)

    def fixation_points(self, view: HeadView) -> np.ndarray:
        """The head-frame fixation points (n, 3), in the order they are visited."""
        reach = max(math.hypot(*m.position_m) for m in view.mounts)
        if self.distance_m <= reach:
            raise ConfigError(
                f"expected a fixation distance beyond the eyes ({reach:g} m from the head's "
                f"centre), got {self.distance_m:g} m",
                key="scan.distance_m",
            )
        fine = _directions(math.radians(2.0))
        pts = _points(fine, self.distance_m)
        ok = np.ones(len(pts), dtype=bool)
        angles = []
        for unit, mount in zip(view.units, view.mounts, strict=True):
            a, r = _reachable(unit, mount, pts)
            angles.append(a)
            ok &= r
        if not ok.any():
            raise ConfigError(
                "no direction is within every eye's range: conjugate (human) scanning needs a "
                "field the eyes share",
                key="scan.policy",
            )
        # candidate centres: the reachable fine directions; a centre covers a direction when,
        # for every eye, the direction is within its view less the overlap
        cand = np.flatnonzero(ok)
        cover = np.ones((len(cand), int(ok.sum())), dtype=bool)
        targets = np.flatnonzero(ok)
        for unit, a in zip(view.units, angles, strict=True):
            hw, hh = 0.5 * unit.fov_h * (1 - self.overlap), 0.5 * unit.fov_v * (1 - self.overlap)
            dp = np.abs(
                (a[targets, 0][None, :] - a[cand, 0][:, None] + math.pi) % (2 * math.pi) - math.pi
            )
            dt = np.abs(a[targets, 1][None, :] - a[cand, 1][:, None])
            cover &= (dp <= hw) & (dt <= hh)
        left = np.ones(cover.shape[1], dtype=bool)
        chosen: list[int] = []
        while left.any():
            gain = (cover & left[None, :]).sum(axis=1)
            best = int(np.argmax(gain))
            if gain[best] == 0:
                break
            chosen.append(best)
            left &= ~cover[best]
        centres = fine[cand[chosen]]
        # nearest-neighbour tour from the most forward point
        order = [int(np.argmin(np.abs(centres[:, 0]) + np.abs(centres[:, 1])))]
        rest = set(range(len(centres))) - set(order)
        while rest:
            last = centres[order[-1]]
            nxt = min(rest, key=lambda j: float(np.hypot(*(centres[j] - last))))
            order.append(nxt)
            rest.remove(nxt)
        return _points(centres[order], self.distance_m)

    def for_head(self, view: HeadView, seed: int = 0) -> dict[str, ScanPolicy]:
        pts = self.fixation_points(view)
        out: dict[str, ScanPolicy] = {}
        for name, unit, mount in zip(view.eyes, view.units, view.mounts, strict=True):
            a, _ = _reachable(unit, mount, pts)
            fix = tuple(
                (
                    float(np.clip(p, *unit.pan_range)),
                    float(np.clip(t, *unit.tilt_range)),
                )
                for p, t in a
            )
            out[name] = FixationCycle(fix, self.dwell_s)
        return out


HEAD_POLICIES = {"chameleon": ChameleonScan, "human": ConjugateScan, "owl": YokedScan}


def head_view(
    eyes: Sequence[str],
    mounts: Sequence[Mount],
    axes: Sequence[Any],
    fov: tuple[float, float],
    period_s: float = 1.0 / 30.0,
) -> HeadView:
    """A :class:`HeadView` from eye names, mounts, each eye's pan/tilt axis plants and the
    camera's frame period."""
    units = tuple(
        UnitView(
            (a[0].angle_min_rad, a[0].angle_max_rad),
            (a[1].angle_min_rad, a[1].angle_max_rad),
            float(fov[0]),
            float(fov[1]),
        )
        for a in axes
    )
    pairs = tuple((a[0], a[1]) for a in axes)
    return HeadView(tuple(eyes), tuple(mounts), units, pairs, float(period_s))
