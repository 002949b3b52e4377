"""Scenario expectations (``[expect]``) checked against a run, and the run summary."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from oculomotor.automaton.chart import Mode, Region
from oculomotor.models.geometry import forward_component_array
from oculomotor.models.plant import AxisPlant
from oculomotor.scenario.model import HEAD_CHECKS, Check, Expectation, Scenario
from oculomotor.sim.result import LOST_CAUSES, SimResult


@dataclass(frozen=True)
class CheckResult:
    check: str
    eye: str
    passed: bool
    value: Any
    limit: Any

    def as_dict(self) -> dict[str, Any]:
        return {
            "check": self.check,
            "eye": self.eye,
            "passed": self.passed,
            "value": self.value,
            "limit": self.limit,
        }


SETTLE_WINDOW_RAD = math.radians(0.5)


def saccade_table(result: SimResult) -> list[dict[str, Any]]:
    """Every saccade of a run (each maximal stretch of ticks in the saccade mode), per eye:
    onset time, amplitude (deg, pan and tilt combined), duration (s, onset to the end of the
    saccade mode), peak speed (deg/s), overshoot (deg: how far the camera passed the target,
    along the error at onset, from onset until 0.5 s after the end or the next saccade) and
    settle time (s from onset until the error stays within 0.5 deg, over that stretch; None
    when it never does)."""
    rows = []
    for name, tr in result.eyes.items():
        sacc = tr.mode == Mode.SACCADE.value
        edges = np.flatnonzero(np.diff(np.r_[0, sacc.astype(int), 0]))
        starts, stops = edges[::2], edges[1::2]
        n = len(tr.pan)
        after = round(0.5 / result.period_s)
        for i, (start, stop) in enumerate(zip(starts, stops, strict=True)):
            end = min(stop, n - 1)
            dp = np.degrees(tr.pan[end] - tr.pan[start])
            dt_ = np.degrees(tr.tilt[end] - tr.tilt[start])
            speed = np.degrees(
                np.hypot(tr.pan_rate[start : end + 1], tr.tilt_rate[start : end + 1])
            )
            horizon = min(n, end + after, int(starts[i + 1]) if i + 1 < len(starts) else n)
            e = np.column_stack([tr.err_pan[start:horizon], tr.err_tilt[start:horizon]])
            e0 = e[0]
            norm0 = float(np.hypot(*e0))
            along = e @ (e0 / norm0) if norm0 > 0 else np.zeros(len(e))
            outside = np.flatnonzero(np.hypot(e[:, 0], e[:, 1]) > SETTLE_WINDOW_RAD)
            if outside.size == 0:
                settle: float | None = 0.0
            elif outside[-1] + 1 < len(e):
                settle = float((outside[-1] + 1) * result.period_s)
            else:
                settle = None
            rows.append(
                {
                    "eye": name,
                    "onset_s": float(result.t[start]),
                    "amplitude_deg": float(np.hypot(dp, dt_)),
                    "duration_s": float((end - start) * result.period_s),
                    "peak_speed_deg_s": float(np.max(speed)),
                    "overshoot_deg": float(max(0.0, -np.degrees(np.min(along)))),
                    "settle_s": settle,
                }
            )
    return rows


def finished_saccade_table(result: SimResult) -> list[dict[str, Any]]:
    """:func:`saccade_table` rows less each eye's last one if the run ends in it (a saccade
    cut by the end of the run has no true amplitude or duration: the main sequence leaves it
    out). Saccades refused at onset have no row in either: no tick is spent in them."""
    rows = saccade_table(result)
    out = []
    for name, tr in result.eyes.items():
        mine = [r for r in rows if r["eye"] == name]
        if mine and len(tr.mode) and tr.mode[-1] == Mode.SACCADE.value:
            mine = mine[:-1]
        out += mine
    return out


def peak_speed_model(amplitude: np.ndarray, v: float, c: float) -> np.ndarray:
    """The main sequence's saturating curve ``V (1 - exp(-A / C))`` (deg/s from deg)."""
    return v * -np.expm1(-amplitude / c)


def fit_peak_speed(amp: np.ndarray, peak: np.ndarray) -> tuple[float | None, float | None]:
    """``V`` (deg/s) and ``C`` (deg) of :func:`peak_speed_model` fitted to peak speeds against
    amplitudes (scipy ``curve_fit``, V, C > 0); None, None with fewer than 3 saccades, no spread
    of amplitudes, or a fit that fails."""
    amp = np.asarray(amp, dtype=float)
    peak = np.asarray(peak, dtype=float)
    if len(amp) < 3 or np.ptp(amp) <= 0 or np.any(amp <= 0):
        return None, None
    from scipy.optimize import curve_fit

    p0 = [max(float(np.max(peak)), 1e-6), max(float(np.median(amp)), 1e-6)]
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            popt, _ = curve_fit(
                peak_speed_model,
                amp,
                peak,
                p0=p0,
                bounds=([1e-9, 1e-9], [np.inf, np.inf]),
                maxfev=20000,
            )
    except (RuntimeError, ValueError, TypeError, FloatingPointError):
        return None, None
    v, c = float(popt[0]), float(popt[1])
    if not (math.isfinite(v) and math.isfinite(c)):
        return None, None
    return v, c


def direction_change_times(scenario: Scenario, result: SimResult, eye: str) -> np.ndarray:
    """Times (s) where the primary target's pan rate, seen from ``eye``, changes sign."""
    pan = result.eyes[eye].target_pan
    rate = np.gradient(pan, result.period_s)
    s = np.sign(rate)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    return np.asarray(result.t[idx + 1])


LIMIT_TOLERANCE = 1e-6  # relative: what the float arithmetic of a unit at its bound may add


def _axis_motion(
    scenario: Scenario, result: SimResult, eye: str
) -> list[tuple[AxisPlant, float, float]]:
    """Per axis (pan, tilt): the modelled axis, the largest rate and the largest acceleration
    (rad/s, rad/s^2) of the simulated unit, read from the trace's true rates (see
    :func:`unit_motion`)."""
    tr = result.eyes[eye]
    plant = scenario.plant
    step = max(scenario.actuator.resolution_rad, 1e-12)
    out = []
    for axis, angle, r in ((plant.pan, tr.pan, tr.pan_rate), (plant.tilt, tr.tilt, tr.tilt_rate)):
        rate = float(np.max(np.abs(r))) if r.size else 0.0
        stop = (angle[1:] >= axis.angle_max_rad - step) | (angle[1:] <= axis.angle_min_rad + step)
        dv = np.abs(np.diff(r))[~stop]
        accel = float(np.max(dv)) / result.period_s if dv.size else 0.0
        out.append((axis, rate, accel))
    return out


def unit_motion(scenario: Scenario, result: SimResult, eye: str) -> dict[str, float]:
    """The simulated unit's largest rate (deg/s) and acceleration (deg/s^2: the rate's change
    over each period, a servo's lag averaged over the period as its bound is stated), over
    both axes. A period that ends on a hard stop (the range end, where the rate is set to
    zero) is not the drive's acceleration and is left out."""
    motion = _axis_motion(scenario, result, eye)
    return {
        "max_rate_deg_s": math.degrees(max(m[1] for m in motion)),
        "max_accel_deg_s2": math.degrees(max(m[2] for m in motion)),
    }


def within_unit_limits(scenario: Scenario, result: SimResult, eye: str) -> bool:
    """Whether the simulated unit's rate and acceleration stayed within its true bounds (the
    plant's, scaled by ``[actuator]``) on both axes, to :data:`LIMIT_TOLERANCE`."""
    a = scenario.actuator
    slack = 1.0 + LIMIT_TOLERANCE
    return all(
        rate <= axis.max_rate_rad_s * a.rate_scale * slack
        and accel <= axis.max_accel_rad_s2 * a.accel_scale * slack
        for axis, rate, accel in _axis_motion(scenario, result, eye)
    )


def _value(check: Check, scenario: Scenario, result: SimResult, eye: str) -> Any:
    if check is Check.WITHIN_UNIT_LIMITS:
        return within_unit_limits(scenario, result, eye)
    sacc = result.saccades(eye)
    if check in (Check.MAX_SACCADES, Check.MIN_SACCADES):
        return len(sacc)
    if check is Check.MIN_IN_WINDOW_FRACTION:
        return round(result.in_window_fraction(eye), 4)
    if check is Check.LOST:
        return result.lost(eye)
    if check is Check.FINAL_MODE:
        return result.final_mode(eye)
    if check in (Check.MIN_SACCADE_RATE_HZ, Check.MAX_SACCADE_RATE_HZ):
        return round(len(sacc) / result.sim_time_s, 4)
    if check is Check.SACCADES_NEAR_DIRECTION_CHANGES_S:
        # tracking saccades: those fired because pursuit failed
        sacc = [tr for tr in sacc if tr.cause == "pursuit_failed"]
        changes = direction_change_times(scenario, result, eye)
        if not sacc:
            return None
        if changes.size == 0:
            return float("inf")
        return round(max(float(np.min(np.abs(changes - tr.time_s))) for tr in sacc), 4)
    if check is Check.SACCADES_REACQUIRE:
        trs = result.transitions_of(eye)
        outs = [
            trs[i + 1].cause if i + 1 < len(trs) else "end"
            for i, tr in enumerate(trs)
            if tr.target == "reacquire"
        ]
        return all(o in ("found", "end") for o in outs) and bool(sacc)
    if check is Check.MAX_SACCADE_OVERSHOOT_DEG or check is Check.MAX_SACCADE_DURATION_S:
        col = "overshoot_deg" if check is Check.MAX_SACCADE_OVERSHOOT_DEG else "duration_s"
        vals = [r[col] for r in saccade_table(result) if r["eye"] == eye]
        return round(max(vals), 4) if vals else 0.0
    if check is Check.LOST_AFTER_SACCADE:
        n = 0
        for tr in result.transitions_of(eye):
            if tr.target == "saccade":
                n += 1
            if tr.cause in LOST_CAUSES:
                return n
        return None
    raise AssertionError(f"unhandled check {check}")


def _passed(check: Check, value: Any, limit: Any) -> bool:
    if check in (
        Check.MAX_SACCADES,
        Check.MAX_SACCADE_RATE_HZ,
        Check.MAX_SACCADE_OVERSHOOT_DEG,
        Check.MAX_SACCADE_DURATION_S,
    ):
        return bool(value <= limit)
    if check in (Check.MIN_SACCADES, Check.MIN_IN_WINDOW_FRACTION, Check.MIN_SACCADE_RATE_HZ):
        return bool(value >= limit)
    if check in (
        Check.LOST,
        Check.FINAL_MODE,
        Check.SACCADES_REACQUIRE,
        Check.LOST_AFTER_SACCADE,
        Check.WITHIN_UNIT_LIMITS,
    ):
        return bool(value == limit)
    if check is Check.SACCADES_NEAR_DIRECTION_CHANGES_S:
        return value is not None and bool(value <= limit)
    raise AssertionError(f"unhandled check {check}")


# ------------------------------------------------------------------ head metrics
def forward_components(scenario: Scenario, result: SimResult) -> dict[str, np.ndarray]:
    """Per eye and tick, the forward/backward component of its line of sight (head frame X
    of the camera's direction: +1 straight ahead, -1 straight behind)."""
    out = {}
    for spec in scenario.eyes:
        tr = result.eyes[spec.name]
        out[spec.name] = forward_component_array(spec.mount, tr.pan, tr.tilt)
    return out


def _pearson(a: np.ndarray, b: np.ndarray) -> float | None:
    if a.size < 3:
        return None
    sa, sb = float(np.std(a)), float(np.std(b))
    if sa < 1e-12 or sb < 1e-12:
        return None
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))


def _edges(mode: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Onset ticks (first tick in the saccade mode) and exit ticks (first tick after it)."""
    s = (mode == Mode.SACCADE.value).astype(int)
    d = np.diff(np.r_[0, s, 0])
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def sync_saccade_lags(result: SimResult) -> tuple[int, int]:
    """The largest onset lag and the largest landing lag (ticks) between the first two eyes'
    saccades that start while the coordinator is synchronous, read from the trace: for each
    such saccade of either eye, the distance to the nearest saccade onset (landing) of the
    other eye, counted only when the other eye was not scanning then (a scanning eye is being
    sent back to the target, not tracking it). 0 and 0: every synchronous saccade is joint."""
    names = list(result.eyes)[:2]
    coord = result.coordination
    if len(names) < 2 or coord is None or coord.size == 0:
        return 0, 0
    edges = {n: _edges(result.eyes[n].mode) for n in names}
    on_lag = land_lag = 0
    for a, b in (names, names[::-1]):
        on_a, off_a = edges[a]
        on_b, off_b = edges[b]
        mode_b = result.eyes[b].mode
        for k0, k1 in zip(on_a, off_a, strict=True):
            if coord[k0] != 1 or mode_b[k0 - 1 if k0 > 0 else 0] == Mode.SCAN.value:
                continue
            on_lag = max(on_lag, int(np.min(np.abs(on_b - k0))) if on_b.size else len(coord))
            land_lag = max(land_lag, int(np.min(np.abs(off_b - k1))) if off_b.size else len(coord))
    return on_lag, land_lag


def head_metrics(scenario: Scenario, result: SimResult) -> dict[str, Any] | None:
    """The head-level figures of a run of two eyes or more (None for one eye): time in each
    coordination region, Pearson's correlation of the first two eyes' forward/backward
    components over the ticks both scan, time to the first detection by any eye, the largest
    synchronous onset and landing lags (:func:`sync_saccade_lags`), the fraction of ticks on
    which both eyes see the target, and the binocular range error (RMS, metres)."""
    names = list(result.eyes)
    if len(names) < 2:
        return None
    coord = result.coordination if result.coordination is not None else np.array([], dtype=int)
    Ts = result.period_s
    fb = forward_components(scenario, result)
    a, b = result.eyes[names[0]], result.eyes[names[1]]
    both_scan = (a.mode == Mode.SCAN.value) & (b.mode == Mode.SCAN.value)
    corr = _pearson(fb[names[0]][both_scan], fb[names[1]][both_scan])
    first = [
        tr.time_s
        for tr in result.transitions
        if tr.eye in result.eyes and tr.cause in ("detected_track", "detected_far")
    ]
    on_lag, land_lag = sync_saccade_lags(result)
    rmse = None
    if result.range_estimate_m is not None and result.range_estimate_m.size:
        e = result.range_estimate_m - result.range_truth_m
        rmse = float(np.sqrt(np.mean(e * e)))
    return {
        "time_in_coordination_s": {
            "independent": round(float(np.sum(coord == 0) * Ts), 4),
            "synchronous": round(float(np.sum(coord == 1) * Ts), 4),
        },
        "scan_forward_backward_correlation": None if corr is None else round(corr, 4),
        "time_to_first_detection_s": None if not first else round(min(first), 4),
        "sync_saccade_onset_max_lag_ticks": on_lag,
        "sync_saccade_landing_max_lag_ticks": land_lag,
        "binocular_overlap_fraction": round(float(np.mean(a.visible & b.visible)), 4),
        "range_estimate_rmse_m": None if rmse is None else round(rmse, 5),
        "final_coordination": Region(int(coord[-1])).label
        if coord.size and coord[-1] >= 0
        else None,
    }


def _head_value(check: Check, head: dict[str, Any]) -> Any:
    if check is Check.MAX_TIME_TO_FIRST_DETECTION_S:
        return head["time_to_first_detection_s"]
    if check is Check.MIN_TIME_SYNCHRONOUS_S:
        return head["time_in_coordination_s"]["synchronous"]
    if check in (Check.MAX_SCAN_CORRELATION, Check.MIN_SCAN_CORRELATION):
        return head["scan_forward_backward_correlation"]
    if check is Check.SYNCHRONOUS_SACCADES_TOGETHER:
        return (
            head["sync_saccade_onset_max_lag_ticks"] == 0
            and head["sync_saccade_landing_max_lag_ticks"] == 0
        )
    if check is Check.MAX_RANGE_RMSE_M:
        return head["range_estimate_rmse_m"]
    if check is Check.FINAL_COORDINATION:
        return head["final_coordination"]
    raise AssertionError(f"unhandled head check {check}")


def _head_passed(check: Check, value: Any, limit: Any) -> bool:
    if value is None:  # no detection, no scanning together, no range: not shown
        return False
    if check in (
        Check.MAX_TIME_TO_FIRST_DETECTION_S,
        Check.MAX_SCAN_CORRELATION,
        Check.MAX_RANGE_RMSE_M,
    ):
        return bool(value <= limit)
    if check in (Check.MIN_TIME_SYNCHRONOUS_S, Check.MIN_SCAN_CORRELATION):
        return bool(value >= limit)
    return bool(value == limit)


def check_expectations(scenario: Scenario, result: SimResult) -> list[CheckResult]:
    out = []
    head = None
    for exp in scenario.expectations:
        if exp.check in HEAD_CHECKS:
            if head is None:
                head = head_metrics(scenario, result) or {}
            value = _head_value(exp.check, head) if head else None
            out.append(
                CheckResult(
                    exp.check.value,
                    "head",
                    _head_passed(exp.check, value, exp.limit),
                    value,
                    exp.limit,
                )
            )
            continue
        for eye in result.eyes:
            value = _value(exp.check, scenario, result, eye)
            out.append(
                CheckResult(
                    exp.check.value, eye, _passed(exp.check, value, exp.limit), value, exp.limit
                )
            )
    return out


def summary(scenario: Scenario, result: SimResult, checks: list[CheckResult]) -> dict[str, Any]:
    """The ``--json`` object of ``oculomotor run``."""
    eyes = {}
    for eye in result.eyes:
        eyes[eye] = {
            "saccades": len(result.saccades(eye)),
            "saccades_refused": len(result.refused_saccades(eye)),
            "in_window_fraction": round(result.in_window_fraction(eye), 4),
            "lost": result.lost(eye),
            "time_in_mode_s": {k: round(v, 4) for k, v in result.time_in_mode_s(eye).items()},
            "final_mode": result.final_mode(eye),
            "transitions": len(result.transitions_of(eye)),
            "frames_processed": dict(result.frames_processed.get(eye, {})),
            **{k: round(x, 4) for k, x in unit_motion(scenario, result, eye).items()},
        }
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "passed": all(c.passed for c in checks),
        "sim_time_s": round(result.sim_time_s, 4),
        "wall_time_s": round(result.wall_time_s, 4),
        "eyes": eyes,
        "head": head_metrics(scenario, result),
        "expectations": [c.as_dict() for c in checks],
        "transitions": [
            {
                "tick": tr.tick,
                "time_s": round(tr.time_s, 6),
                "eye": tr.eye,
                "source": tr.source,
                "target": tr.target,
                "cause": tr.cause,
                "numbers": tr.numbers,
            }
            for tr in result.transitions
        ],
    }


__all__ = [
    "CheckResult",
    "Expectation",
    "check_expectations",
    "finished_saccade_table",
    "fit_peak_speed",
    "head_metrics",
    "peak_speed_model",
    "saccade_table",
    "summary",
]
