"""The eye driven through its public API (step, send, subscribe, mode) with stub laws.

One test per event of the chart and per guard outcome, including the ones only scenarios
reached before (detected_far, saccade_timeout, found / not_found after a saccade, a Zeno
loop). The stub laws answer what each test tells them, so every guard is forced both ways.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from oculomotor import (
    AxisLaws,
    AxisState,
    Event,
    Eye,
    EyeState,
    Mode,
    Observation,
    SimulationError,
    UnitLaws,
)
from oculomotor.automaton.chart import EyeChart
from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.models.plant import tracking_model
from oculomotor.scenario import load_behavior, load_plant

ROOT = Path(__file__).resolve().parents[1]
PLANT = load_plant(ROOT / "plants" / "ptu-d46-17.5-lab.toml")
BEHAVIOR = load_behavior(ROOT / "behaviors" / "paper.toml")
TS = PLANT.camera.period_s


@dataclass
class StubLaw:
    """Answers ``(u, LawInfo(status, horizon, 0))`` and keeps every parameter it saw."""

    status: LawStatus = LawStatus.OPTIMAL
    u: float = 0.25
    horizon: int | None = 2
    n_params: int = 4
    calls: list[np.ndarray] = field(default_factory=list)

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        self.calls.append(np.array(p))
        u = 0.0 if self.status is LawStatus.LANDED else self.u
        return u, LawInfo(self.status, self.horizon, 0.0)


@dataclass
class Stubs:
    pursuit: StubLaw
    saccade: StubLaw
    laws: UnitLaws


def stubs() -> Stubs:
    pursuit = StubLaw()
    saccade = StubLaw(status=LawStatus.LANDED, horizon=0, n_params=5)
    axes = []
    for name in ("pan", "tilt"):
        model = tracking_model(getattr(PLANT, name), TS, 4.0)
        axes.append(AxisLaws(name, model, pursuit, saccade))
    return Stubs(pursuit, saccade, UnitLaws(axes[0], axes[1]))


def state(pan: float = 0.0, tilt: float = 0.0, rate: float = 0.0) -> EyeState:
    return EyeState(AxisState(pan, rate), AxisState(tilt, 0.0))


SEEN = Observation(math.radians(1.0), math.radians(0.5))  # inside the reacquire radius
FAR = Observation(math.radians(10.0), 0.0)  # in the image, outside the reacquire radius


def eye(start: Mode = Mode.SCAN, **kw) -> tuple[Eye, Stubs, list]:
    s = stubs()
    e = Eye("left", BEHAVIOR, s.laws, start=start, **kw)
    log: list = []
    e.subscribe(log.append)
    return e, s, log


def tracking_eye() -> tuple[Eye, Stubs, list]:
    e, s, log = eye(Mode.SMOOTH_PURSUIT)
    e.start_on_target((0.01, 0.0), (0.0, 0.0))
    return e, s, log


def into_saccade(e: Eye, s: Stubs) -> None:
    """Pursuit fails (target out of view): the eye starts a saccade; the saccade law is told
    not to have landed yet."""
    s.saccade.status = LawStatus.OPTIMAL
    s.saccade.horizon = 3
    e.step(0, 0.0, state(), None)
    assert e.mode is Mode.SACCADE


def test_guards_are_bound_to_the_charts_events():
    table = EyeChart.guard_table()
    assert [ev for ev, _ in table[Mode.SCAN]] == [Event.DETECTED_TRACK, Event.DETECTED_FAR]
    assert {ev for row in table.values() for ev, _ in row} == set(Event)

    class Extra(Eye):
        def _guard_blink(self, state, obs):  # an event the chart does not have
            return None

    with pytest.raises(TypeError, match="blink"):
        Extra("x", BEHAVIOR, stubs().laws)


def test_scan_ignores_images_while_it_moves_then_detects_and_tracks():
    e, s, log = eye()
    s.saccade.status = LawStatus.OPTIMAL  # still moving to the first fixation
    e.step(0, 0.0, state(), SEEN)
    assert e.mode is Mode.SCAN and e.target_estimate() is None  # ballistic: image unused
    s.saccade.status = LawStatus.LANDED  # on the fixation: the frame counts
    e.step(1, TS, state(), None)
    e.step(2, 2 * TS, state(), SEEN)
    assert e.mode is Mode.SMOOTH_PURSUIT
    (tr,) = log
    assert (tr.source, tr.target, tr.cause, tr.tick) == (
        "scan",
        "smooth_pursuit",
        "detected_track",
        2,
    )
    assert tr.numbers["pan_error_deg"] == pytest.approx(1.0, abs=1e-3)


def test_detected_far_when_pursuit_cannot_take_it():
    e, s, log = eye()
    e.step(0, 0.0, state(), None)  # lands on the fixation (stub: LANDED)
    s.pursuit.status = LawStatus.INFEASIBLE
    s.saccade.status, s.saccade.horizon = LawStatus.OPTIMAL, 3
    cmd = e.step(1, TS, state(), FAR)
    assert e.mode is Mode.SACCADE and cmd.mode is Mode.SACCADE
    assert [t.cause for t in log] == ["detected_far"]
    assert "pan_v_bar_deg_s2" in log[0].numbers
    assert cmd.horizon_pan == 3 and cmd.u_pan == s.saccade.u


def test_pursuit_follows_the_law_and_holds_when_infeasible():
    e, s, log = tracking_eye()
    cmd = e.step(0, 0.0, state(), SEEN)
    assert e.mode is Mode.SMOOTH_PURSUIT and not log
    assert (cmd.u_pan, cmd.u_tilt) == (s.pursuit.u, s.pursuit.u)
    assert (cmd.horizon_pan, cmd.horizon_tilt) == (-1, -1)


def test_pursuit_failed_when_infeasible():
    e, s, log = tracking_eye()
    s.pursuit.status = LawStatus.INFEASIBLE
    s.saccade.status = LawStatus.OPTIMAL
    e.step(0, 0.0, state(), SEEN)
    assert e.mode is Mode.SACCADE
    assert log[0].cause == "pursuit_failed" and log[0].numbers["visible"] is True


def test_pursuit_failed_when_the_target_is_not_seen():
    e, s, log = tracking_eye()
    s.saccade.status = LawStatus.OPTIMAL
    e.step(0, 0.0, state(), None)
    assert e.mode is Mode.SACCADE
    assert log[0].cause == "pursuit_failed" and log[0].numbers["visible"] is False


def test_a_saccade_uses_no_measurement():
    runs = []
    for obs in (None, FAR):
        e, s, _ = tracking_eye()
        into_saccade(e, s)
        for k in range(1, 6):
            e.step(k, k * TS, state(), obs)
        runs.append(e.target_estimate())
        assert all(len(c) == 5 for c in s.saccade.calls)
    assert runs[0] == runs[1]


def test_landed_then_found():
    e, s, log = tracking_eye()
    into_saccade(e, s)
    e.step(1, TS, state(), None)
    assert e.mode is Mode.SACCADE
    s.saccade.status = LawStatus.LANDED
    e.step(2, 2 * TS, state(), SEEN)  # lands, and the frame shows the target near the centre
    assert [t.cause for t in log] == ["pursuit_failed", "landed", "found"]
    assert e.mode is Mode.SMOOTH_PURSUIT
    est = e.target_estimate()
    assert est is not None and est[0].angle_rad == pytest.approx(SEEN.d_psi_rad, abs=1e-3)


def test_reacquire_waits_for_a_target_inside_its_radius():
    e, s, _log = tracking_eye()
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    e.step(1, TS, state(), FAR)
    assert e.mode is Mode.REACQUIRE  # seen, but outside the reacquire radius: not found yet
    e.step(2, 2 * TS, state(), SEEN)
    assert e.mode is Mode.SMOOTH_PURSUIT


def test_not_found_returns_to_scan_at_the_expected_area():
    e, s, log = tracking_eye()
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    k = 1
    while e.mode is not Mode.SCAN:
        e.step(k, k * TS, state(), None)
        k += 1
        assert k < 10
    assert [t.cause for t in log] == ["pursuit_failed", "landed", "not_found"]
    assert log[-1].numbers["ticks"] == BEHAVIOR.reacquire_frames
    s.saccade.calls.clear()
    s.saccade.status = LawStatus.OPTIMAL
    e.step(k, k * TS, state(), None)
    # the first scan move goes to the target's predicted angle (0.01 rad), not a fixation
    assert s.saccade.calls[0][2] == pytest.approx(0.01, abs=1e-3)


def test_saccade_timeout():
    e, s, log = tracking_eye()
    into_saccade(e, s)
    n = round(BEHAVIOR.saccade_timeout_s / TS)
    for k in range(1, n + 2):
        e.step(k, k * TS, state(), None)
        if e.mode is not Mode.SACCADE:
            break
    assert log[1].cause == "saccade_timeout" and log[1].numbers["ticks"] == n


def test_zeno_loop_is_an_error():
    e, s, _ = tracking_eye()
    s.pursuit.status = LawStatus.INFEASIBLE  # pursuit fails at once ...
    s.saccade.status = LawStatus.LANDED  # ... the saccade lands at once ...
    with pytest.raises(SimulationError, match="Zeno"):
        e.step(0, 0.0, state(), SEEN)  # ... and reacquire finds it at once, again and again


def test_send_refuses_an_event_the_mode_does_not_take():
    e, _, _ = eye()
    with pytest.raises(SimulationError, match="not allowed in mode 'scan'"):
        e.send(Event.LANDED)


def test_a_coordinator_can_send_events():
    e, _s, log = tracking_eye()
    e.send(Event.PURSUIT_FAILED, by="coordinator")
    assert e.mode is Mode.SACCADE and log[0].numbers["by"] == "coordinator"


def test_a_scan_policy_plugs_in():
    class TwoPoints:
        dwell_s = 0.0

        def fixation(self, eye: str, index: int) -> tuple[float, float]:
            return ((0.3, 0.0), (-0.3, 0.1))[index % 2]

    e, s, _ = eye(scan=TwoPoints())
    e.step(0, 0.0, state(), None)
    e.step(1, TS, state(), None)
    first, second = s.saccade.calls[0], s.saccade.calls[2]  # pan's calls, ticks 0 and 1
    assert first[2] == pytest.approx(0.3) and second[2] == pytest.approx(-0.3)


def test_a_jump_of_the_target_restarts_the_estimate_instead_of_inventing_a_speed():
    e, s, _ = tracking_eye()
    e.start_on_target((0.0, 0.0), (0.2, 0.0))  # moving at 0.2 rad/s
    e.step(0, 0.0, state(), Observation(0.0, 0.0))  # where the track expects it
    est = e.target_estimate()
    assert est is not None and est[0].rate_rad_s == pytest.approx(0.2, abs=0.02)
    jump = math.radians(5.0)
    s.pursuit.status = LawStatus.INFEASIBLE  # out of the window: pursuit fails, a saccade starts
    s.saccade.status = LawStatus.OPTIMAL
    e.step(1, TS, state(), Observation(jump, 0.0))
    est = e.target_estimate()
    assert est is not None
    assert est[0].angle_rad == pytest.approx(jump, abs=1e-6)
    assert est[0].rate_rad_s == 0.0 and est[0].accel_rad_s2 == 0.0  # no speed from the jump
    assert e.mode is Mode.SACCADE


def test_a_small_surprise_is_motion_not_a_jump():
    e, _, _ = tracking_eye()
    e.start_on_target((0.0, 0.0), (0.0, 0.0))
    e.step(0, 0.0, state(), Observation(math.radians(1.0), 0.0))  # under the 1.5 deg threshold
    est = e.target_estimate()
    assert est is not None and est[0].rate_rad_s > 0.05  # the filter attributes it to motion
