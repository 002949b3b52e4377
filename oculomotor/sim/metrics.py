"""Scenario expectations (``[expect]``) checked against a run, and the run summary."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from oculomotor.automaton.chart import Mode
from oculomotor.sim.config import Check, Expectation, Scenario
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


def direction_change_times(scenario: Scenario, result: SimResult, eye: str) -> np.ndarray:
    """Times (s) where the primary target's pan rate, seen from ``eye``, changes sign."""
    pan = result.eyes[eye].target_pan
    rate = np.gradient(pan, result.period_s)
    s = np.sign(rate)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    return np.asarray(result.t[idx + 1])


def _value(check: Check, scenario: Scenario, result: SimResult, eye: str) -> Any:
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
    if check in (Check.LOST, Check.FINAL_MODE, Check.SACCADES_REACQUIRE, Check.LOST_AFTER_SACCADE):
        return bool(value == limit)
    if check is Check.SACCADES_NEAR_DIRECTION_CHANGES_S:
        return value is not None and bool(value <= limit)
    raise AssertionError(f"unhandled check {check}")


def check_expectations(scenario: Scenario, result: SimResult) -> list[CheckResult]:
    out = []
    for exp in scenario.expectations:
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
            "in_window_fraction": round(result.in_window_fraction(eye), 4),
            "lost": result.lost(eye),
            "time_in_mode_s": {k: round(v, 4) for k, v in result.time_in_mode_s(eye).items()},
            "final_mode": result.final_mode(eye),
            "transitions": len(result.transitions_of(eye)),
        }
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "passed": all(c.passed for c in checks),
        "sim_time_s": round(result.sim_time_s, 4),
        "wall_time_s": round(result.wall_time_s, 4),
        "eyes": eyes,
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


__all__ = ["CheckResult", "Expectation", "check_expectations", "saccade_table", "summary"]
