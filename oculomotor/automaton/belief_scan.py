"""The belief scan (``[scan] policy = "belief"``): fixations chosen by what they are expected to
reveal, over a shared belief of where the target is (:mod:`~oculomotor.automaton.belief`).

The companion paper of the one this project follows (Avni et al., *Autonomous Robots* 2008)
scans "by stochastic MPC": a model of the environment and of the target's motion, and the
next look chosen over a short horizon. Here:

- every frame an eye takes in updates the one belief of the head (:meth:`BeliefEye.see`,
  called by the head coordinator, or by the loop for a lone eye:
  :func:`~oculomotor.automaton.head.report_frames`), seeing nothing included; frames during
  saccades and scan moves are not taken in and say nothing;
- when an eye's dwell ends it asks for its next fixation (:meth:`BeliefEye.fixation`), chosen
  among candidate poses on a grid a quarter of the field of view apart over its unit's range
  by the **expected detections per second over a receding horizon** of ``horizon`` fixations:
  ``(P_1 + ... + P_H) / (T_1 + ... + T_H)``, where ``P_k`` is the probability that the k-th
  look finds the target given that the looks before it did not (each look a dwell of frames at
  the camera's rate through the detection model), and ``T_k`` the blind time of the
  minimum-time move to it (:func:`~oculomotor.automaton.belief.move_time_s`) plus the dwell.
  Only the first fixation is taken; the next decision starts again from the belief then;
- **both eyes jointly**: the looks the other eyes have committed to (the fixations they are
  moving to or dwelling on) are counted as made before the eye chooses, so two eyes never
  spend a look on the same mass. No rule says where the other eye is: an eye that just looked
  forward leaves the front emptied, and the other eye's best look is elsewhere (the chameleon
  head's negative forward/backward correlation comes from this, no parameter asks for it).

A runner that does not report frames (a loop of its own) still works: at each decision an eye
with no frames reported since its last counts its last fixation's dwell as seen with nothing
in it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oculomotor import values as v
from oculomotor.automaton.belief import BeliefModel, SearchBelief, move_time_s
from oculomotor.automaton.eye.records import EyeState, Observation
from oculomotor.automaton.head_scan import HeadView
from oculomotor.automaton.scan import ScanPolicy
from oculomotor.errors import ConfigError

# How many of the best first looks (by their own rate) a horizon of 2 or more expands.
BRANCHES = 8


@dataclass
class _Shared:
    belief: SearchBelief
    eyes: list[BeliefEye] = field(default_factory=list)
    time_s: float | None = None  # the last frame's time


@dataclass
class BeliefEye:
    """One eye of a :class:`BeliefScan`: its candidates, their looks and move times.

    ``cands`` : (m, 2) unit-frame poses; ``looks`` : (m, n) the probability that a dwell at
    each detects a target in each cell; ``moves`` : (m, m) blind seconds between candidates;
    ``costs_s``: the CPU time each decision took (its cost; ``walls_s`` the wall time, which
    on a busy machine adds the time the process was not running); ``history``: each
    decision's time (the last frame's; None before any) and fixation.
    """

    name: str
    index: int
    cands: np.ndarray
    looks: np.ndarray
    moves: np.ndarray
    axes: tuple[Any, Any]
    period_s: float
    dwell_s: float
    horizon: int
    shared: _Shared
    pose: tuple[float, float] = (0.0, 0.0)
    goal: int | None = None  # the candidate moved to or dwelt on
    reported: bool = False  # frames reported since the last decision
    chosen: dict[int, tuple[float, float]] = field(default_factory=dict)
    decisions: int = 0
    sparse: Any = None  # ``looks`` as a CSR matrix (5 % of it is non-zero): the products
    costs_s: list[float] = field(default_factory=list)  # CPU time of each decision
    walls_s: list[float] = field(default_factory=list)  # its wall time (with preemption)
    history: list[tuple[float | None, tuple[float, float]]] = field(default_factory=list)

    # ---------------------------------------------------------------- frames in
    def __post_init__(self) -> None:
        from scipy.sparse import csr_matrix

        self.sparse = csr_matrix(self.looks)

    def gains(self, mass: np.ndarray) -> np.ndarray:
        """The probability that a dwell at each candidate finds the target, (m,)."""
        return np.asarray(self.sparse @ mass)

    def see(self, time_s: float, state: EyeState, taken: bool, obs: Observation | None) -> None:
        """A frame of this eye: the belief advanced to ``time_s`` (once per frame for the
        head), then, if the eye took the frame in, updated by what it saw at ``state``."""
        sh = self.shared
        if sh.time_s is None or time_s > sh.time_s:
            if sh.time_s is not None:
                sh.belief.predict(time_s - sh.time_s)
            sh.time_s = time_s
        pan, tilt = state[0][0], state[1][0]
        self.pose = (pan, tilt)
        if not taken:
            return
        self.reported = True
        if obs is None:
            sh.belief.look(self.index, pan, tilt)
        else:
            sh.belief.detect(self.index, pan, tilt, (obs[0], obs[1]))

    # ---------------------------------------------------------------- decisions
    def fixation(self, eye: str, index: int) -> tuple[float, float]:
        hit = self.chosen.get(index)
        if hit is not None:
            return hit
        t0, c0 = time.perf_counter(), time.thread_time()
        sh = self.shared
        if not self.reported and self.goal is not None and self.decisions > 0:
            self._assume_seen(self.goal)
        mass = self.others_looked(sh.belief.mass)
        best = self.choose(mass)
        self.goal = best
        self.reported = False
        self.decisions += 1
        out = (float(self.cands[best, 0]), float(self.cands[best, 1]))
        self.chosen = {index: out}
        self.history.append((sh.time_s, out))
        self.costs_s.append(time.thread_time() - c0)
        self.walls_s.append(time.perf_counter() - t0)
        return out

    def others_looked(self, mass: np.ndarray) -> np.ndarray:
        """``mass`` as it will be once the other eyes have made the looks of the horizon
        they are expected to: the fixation each is committed to, then the ``horizon - 1``
        next each would choose from there by the same rule (jointly: no look is planned
        on mass another eye will have taken)."""
        dwell = max(self.dwell_s, self.period_s)
        for other in self.shared.eyes:
            if other is self or other.goal is None:
                continue
            at = other.goal
            mass = mass * (1.0 - other.looks[at])
            for _ in range(self.horizon - 1):
                at = int(np.argmax(other.gains(mass) / (other.moves[at] + dwell)))
                mass = mass * (1.0 - other.looks[at])
        return mass

    def move_from_pose(self) -> np.ndarray:
        """Blind seconds from the eye's pose to every candidate, (m,)."""
        pan, tilt = self.axes
        t_pan = move_time_s(pan, self.cands[:, 0] - self.pose[0], self.period_s)
        t_tilt = move_time_s(tilt, self.cands[:, 1] - self.pose[1], self.period_s)
        return np.maximum(t_pan, t_tilt)

    def choose(self, mass: np.ndarray) -> int:
        """The candidate whose horizon of looks expects the most detections per second."""
        dwell = max(self.dwell_s, self.period_s)
        p1 = self.gains(mass)
        t1 = self.move_from_pose() + dwell
        rate1 = p1 / t1
        if self.horizon <= 1:
            return int(np.argmax(rate1))
        branches = np.argsort(-rate1)[:BRANCHES]
        best, best_rate = int(branches[0]), -1.0
        for a in branches:
            rate = self._value(mass * (1.0 - self.looks[a]), int(a), p1[a], t1[a], 1, dwell)
            if rate > best_rate:
                best, best_rate = int(a), rate
        return best

    def _value(
        self, mass: np.ndarray, at: int, p: float, t: float, depth: int, dwell: float
    ) -> float:
        """The best rate of a horizon that has made ``depth`` looks (the last at ``at``),
        found ``p`` expected detections in ``t`` seconds, and leaves ``mass``."""
        gain = self.gains(mass)
        rates = (p + gain) / (t + self.moves[at] + dwell)
        if depth + 1 >= self.horizon:
            return float(rates.max())
        nxt = int(np.argmax(rates))
        return self._value(
            mass * (1.0 - self.looks[nxt]),
            nxt,
            p + gain[nxt],
            t + self.moves[at, nxt] + dwell,
            depth + 1,
            dwell,
        )

    def _assume_seen(self, cand: int) -> None:
        """No frames came since the last decision: the dwell there saw nothing."""
        b = self.shared.belief
        b.mass = b.mass * (1.0 - self.looks[cand])
        z = b.absent + float(b.mass.sum())
        b.mass /= z
        b.absent /= z


def _candidates(pan: tuple[float, float], tilt: tuple[float, float], fov: tuple[float, float]):
    """Unit poses a quarter of the field of view apart over the unit's range, (m, 2)."""

    def axis(lo: float, hi: float, step: float) -> np.ndarray:
        n = max(1, math.ceil((hi - lo) / step - 1e-9))
        return np.linspace(lo, hi, n + 1) if hi > lo else np.array([lo])

    P, T = np.meshgrid(axis(*pan, fov[0] / 4.0), axis(*tilt, fov[1] / 4.0))
    return np.column_stack([P.ravel(), T.ravel()])


@dataclass(frozen=True)
class BeliefScan:
    """Fixations by expected detection over a shared belief (see the module). Angles in
    radians, rates per second; the file keys are in degrees (``[scan]`` of a behaviour)."""

    dwell_s: float = 0.15
    horizon: int = 2
    cell_rad: float = math.radians(5.0)
    detection_probability: float = 0.9
    edge_fraction: float = 0.1
    appearance_rate_hz: float = 0.2
    present_probability: float = 0.5
    diffusion_rad_s: float = math.radians(2.0)
    drift_rad_s: float = 0.0
    prior_azimuth_rad: tuple[float, float] | None = None
    prior_elevation_rad: tuple[float, float] | None = None
    yoked = False

    def __post_init__(self) -> None:
        v.SCAN_DWELL.check(self.dwell_s)
        v.SCAN_HORIZON.check(self.horizon)
        v.SCAN_CELL.check(self.cell_rad)
        v.SCAN_DETECTION.check(self.detection_probability)
        v.SCAN_EDGE.check(self.edge_fraction)
        v.SCAN_APPEARANCE.check(self.appearance_rate_hz)
        v.SCAN_PRESENT.check(self.present_probability)
        v.SCAN_DIFFUSION.check(self.diffusion_rad_s)
        v.SCAN_DRIFT.check(self.drift_rad_s)
        for value, spec in (
            (self.prior_azimuth_rad, v.SCAN_PRIOR_AZIMUTH),
            (self.prior_elevation_rad, v.SCAN_PRIOR_ELEVATION),
        ):
            if value is not None:
                object.__setattr__(self, spec.name.replace("_deg", "_rad"), tuple(value))
                spec.check(tuple(value))

    def model(self) -> BeliefModel:
        return BeliefModel(
            cell_rad=self.cell_rad,
            detection_probability=self.detection_probability,
            edge_fraction=self.edge_fraction,
            appearance_rate_hz=self.appearance_rate_hz,
            present_probability=self.present_probability,
            diffusion_rad_s=self.diffusion_rad_s,
            drift_rad_s=self.drift_rad_s,
            prior_azimuth_rad=self.prior_azimuth_rad,
            prior_elevation_rad=self.prior_elevation_rad,
        )

    def for_head(self, view: HeadView, seed: int = 0) -> dict[str, ScanPolicy]:
        if len(view.axes) != len(view.eyes):
            raise ConfigError(
                "the belief scan times its moves by the units' axes: expected a head view with "
                f"one (pan, tilt) axis pair per eye, got {len(view.axes)} for {len(view.eyes)}",
                key="scan.policy",
            )
        fovs = [(u.fov_h, u.fov_v) for u in view.units]
        small = min(min(f) for f in fovs)
        if self.cell_rad > small / 4.0 + 1e-12:
            raise ConfigError(
                f"expected cells at most a quarter of the narrowest field of view "
                f"({math.degrees(small) / 4:g} deg), got {math.degrees(self.cell_rad):g} deg",
                key="scan.cell_deg",
            )
        belief = SearchBelief(
            self.model(),
            view.mounts,
            fovs,
            [(u.pan_range, u.tilt_range) for u in view.units],
        )
        shared = _Shared(belief)
        period = view.period_s
        frames = max(1, round(self.dwell_s / period))
        out: dict[str, ScanPolicy] = {}
        for i, (name, unit, axes) in enumerate(zip(view.eyes, view.units, view.axes, strict=True)):
            cands = _candidates(unit.pan_range, unit.tilt_range, (unit.fov_h, unit.fov_v))
            p = belief.footprints[i].detection(cands[:, 0], cands[:, 1])
            looks = 1.0 - (1.0 - p) ** frames
            d_pan = cands[:, 0][:, None] - cands[:, 0][None, :]
            d_tilt = cands[:, 1][:, None] - cands[:, 1][None, :]
            moves = np.maximum(
                move_time_s(axes[0], d_pan, period), move_time_s(axes[1], d_tilt, period)
            )
            eye = BeliefEye(
                name, i, cands, looks, moves, axes, period, self.dwell_s, self.horizon, shared
            )
            shared.eyes.append(eye)
            out[name] = eye
        return out
