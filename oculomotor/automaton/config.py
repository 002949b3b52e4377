"""Behaviour configuration: controller tunings, estimator, reacquisition, scanning."""

from __future__ import annotations

from dataclasses import dataclass

from oculomotor import values as v
from oculomotor.automaton.scan import AnyScanPolicy, UnitView, cover_centres
from oculomotor.control.tuning import PursuitTuning, SaccadeTuning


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
        v.JERK_PSD.check(self.jerk_psd)
        v.MEAS_STD.check(self.meas_var_rad2)
        v.INIT_RATE_STD.check(self.init_rate_var)
        v.INIT_ACCEL_STD.check(self.init_accel_var)
        v.JUMP.check(self.jump_rad)
        v.COAST_FRAMES.check(self.coast_frames)
        v.ACCEL_HORIZON.check(self.accel_horizon_s)


@dataclass(frozen=True)
class FixationCycle:
    """A scan policy (:class:`~oculomotor.automaton.scan.ScanPolicy`): fixations visited in
    order, each held for ``dwell_s``, then again from the first; every eye alike.

    fixations : ((pan_rad, tilt_rad), ...)
    """

    fixations: tuple[tuple[float, float], ...]
    dwell_s: float = 0.5

    def __post_init__(self) -> None:
        v.SCAN_FIXATIONS.check(self.fixations)
        v.SCAN_DWELL.check(self.dwell_s)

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
        v.SCAN_OVERLAP.check(self.overlap)
        v.SCAN_DWELL.check(self.dwell_s)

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
class CoordinationTuning:
    """How the head coordinates its eyes (``[coordination]`` in a behaviour file).

    ``handover_range_m``: where along the tracking eye's line of sight another eye is sent
    before any binocular range is known; ``handover_retry_s``: how often a scanning eye is
    re-aimed at the target the other eye tracks; ``enabled``: False runs the eyes uncoupled
    (no hand-over, no synchronous saccades; the scan policy still couples their fixations).
    """

    handover_range_m: float = 2.0
    handover_retry_s: float = 0.25
    enabled: bool = True

    def __post_init__(self) -> None:
        v.HANDOVER_RANGE.check(self.handover_range_m)
        v.HANDOVER_RETRY.check(self.handover_retry_s)
        v.COORDINATION_ENABLED.check(self.enabled)


@dataclass(frozen=True)
class Behavior:
    """How one eye behaves (both axes share the tunings)."""

    name: str
    pursuit: PursuitTuning
    saccade: SaccadeTuning
    estimator: EstimatorTuning
    scan: AnyScanPolicy  # an eye's policy, one bound to its unit, or one for the whole head
    reacquire_frames: int = 3
    reacquire_radius_rad: float = 0.05
    saccade_timeout_s: float = 3.0
    coordination: CoordinationTuning | None = None  # None: its defaults
    source: str = ""

    def __post_init__(self) -> None:
        v.REACQUIRE_FRAMES.check(self.reacquire_frames)
        v.REACQUIRE_RADIUS.check(self.reacquire_radius_rad)
        v.SACCADE_TIMEOUT.check(self.saccade_timeout_s)
