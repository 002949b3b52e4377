"""Behaviour configuration: controller tunings, estimator, reacquisition, scanning."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from oculomotor.automaton.scan import UnitView, cover_centres
from oculomotor.control.tuning import PursuitTuning, SaccadeTuning
from oculomotor.errors import ConfigError


@dataclass(frozen=True)
class EstimatorTuning:
    """Constant-acceleration Kalman filter per axis (on the target's angle)."""

    jerk_psd: float = 5.0  # rad^2/s^5
    meas_var_rad2: float = 1e-8
    init_rate_var: float = 0.01
    init_accel_var: float = 1.0
    # A measurement this far from the predicted angle is a jump of the target (a new track),
    # not motion: 1.5 deg is ~7x the largest one-frame surprise of a 400 deg/s^2 target.
    jump_rad: float = 0.02618
    # Frames in a row without the target that pursuit rides out on the prediction (while the
    # prediction's angle is within a third of the pursuit window): a dropped frame or a blink
    # is not a lost target. 0: the first frame without it ends pursuit.
    coast_frames: int = 3
    # How long a saccade holds the acceleration estimate; after it the target is predicted to
    # coast at the rate reached (inf: the paper's constant v_bar for the whole saccade).
    accel_horizon_s: float = 0.2

    def __post_init__(self) -> None:
        keys = ("jerk_psd", "meas_var_rad2", "init_rate_var", "init_accel_var", "jump_rad")
        for key in (*keys, "accel_horizon_s"):
            val = getattr(self, key)
            if not (isinstance(val, (int, float)) and val > 0):
                raise ConfigError(f"expected a positive number, got {val!r}", key=key)
        c = self.coast_frames
        if isinstance(c, bool) or not isinstance(c, int) or c < 0:
            raise ConfigError(f"expected an integer >= 0, got {c!r}", key="coast_frames")


@dataclass(frozen=True)
class FixationCycle:
    """A scan policy (:class:`~oculomotor.automaton.scan.ScanPolicy`): fixations visited in
    order, each held for ``dwell_s``, then again from the first; every eye alike.

    fixations : ((pan_rad, tilt_rad), ...)
    """

    fixations: tuple[tuple[float, float], ...]
    dwell_s: float = 0.5

    def __post_init__(self) -> None:
        if not self.fixations:
            raise ConfigError("expected at least one fixation", key="scan.fixations_deg")
        for i, fix in enumerate(self.fixations):
            ok = len(fix) == 2 and all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in fix
            )
            if not ok:
                raise ConfigError(
                    f"expected a pair of finite angles [pan, tilt], got {fix!r}",
                    key=f"scan.fixations_deg[{i}]",
                )
        d = self.dwell_s
        if isinstance(d, bool) or not isinstance(d, int | float) or not 0 <= d < math.inf:
            raise ConfigError(f"expected a finite number >= 0, got {d!r}", key="scan.dwell_s")

    def fixation(self, eye: str, index: int) -> tuple[float, float]:
        return self.fixations[index % len(self.fixations)]


@dataclass(frozen=True)
class RangeCover:
    """A scan policy that sees the unit's whole range every cycle: fixations on a grid spaced
    by the camera's field of view (less ``overlap`` of it, so neighbouring views overlap),
    visited row by row in a snake, each held for ``dwell_s``. Bound to a unit by
    :meth:`for_unit` (the eye does this), which gives the :class:`FixationCycle`.
    """

    overlap: float = 0.15
    dwell_s: float = 0.5

    def __post_init__(self) -> None:
        o = self.overlap
        if isinstance(o, bool) or not isinstance(o, int | float) or not 0 <= o <= 0.9:
            raise ConfigError(f"expected a fraction in [0, 0.9], got {o!r}", key="scan.overlap")
        d = self.dwell_s
        if isinstance(d, bool) or not isinstance(d, int | float) or not 0 <= d < math.inf:
            raise ConfigError(f"expected a finite number >= 0, got {d!r}", key="scan.dwell_s")

    def for_unit(self, view: UnitView) -> FixationCycle:
        pans = cover_centres(*view.pan_range, view.fov_h, self.overlap)
        tilts = cover_centres(*view.tilt_range, view.fov_v, self.overlap)
        # rows from the one nearest the rest direction outwards would favour the horizon; a
        # snake from the top row down keeps every move between neighbours short
        fix: list[tuple[float, float]] = []
        for i, t in enumerate(sorted(tilts, reverse=True)):
            row = pans if i % 2 == 0 else pans[::-1]
            fix += [(p, t) for p in row]
        return FixationCycle(tuple(fix), self.dwell_s)


@dataclass(frozen=True)
class Behavior:
    """How one eye behaves (both axes share the tunings)."""

    name: str
    pursuit: PursuitTuning
    saccade: SaccadeTuning
    estimator: EstimatorTuning
    scan: Any  # a ScanPolicy, or a head policy (for_head); any such object from Python
    reacquire_frames: int = 3
    reacquire_radius_rad: float = 0.05
    saccade_timeout_s: float = 3.0
    coordination: Any = None  # CoordinationTuning (None: its defaults)
    source: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.reacquire_frames, int) and self.reacquire_frames >= 1):
            raise ConfigError(
                f"expected an integer >= 1, got {self.reacquire_frames!r}",
                key="reacquire.frames",
            )
        if not self.reacquire_radius_rad > 0:
            raise ConfigError(
                f"expected > 0, got {self.reacquire_radius_rad!r}", key="reacquire.radius_deg"
            )
        if not self.saccade_timeout_s > 0:
            raise ConfigError(
                f"expected > 0, got {self.saccade_timeout_s!r}", key="saccade.timeout_s"
            )
