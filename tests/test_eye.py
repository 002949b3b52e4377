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
    kw.setdefault("field_of_view_rad", PLANT.camera.field_of_view_rad)
    e = Eye("left", BEHAVIOR, s.laws, start=start, **kw)
    log: list = []
    e.subscribe(log.append)
    return e, s, log


def tracking_eye() -> tuple[Eye, Stubs, list]:
    e, s, log = eye(Mode.SMOOTH_PURSUIT)
    e.start_on_target((0.01, 0.0), (0.0, 0.0))
    return e, s, log


def into_saccade(e: Eye, s: Stubs) -> None:
    """Pursuit fails (the target left the window): the eye starts a saccade; the saccade law
    is told not to have landed yet."""
    s.saccade.status = LawStatus.OPTIMAL
    s.saccade.horizon = 3
    s.pursuit.status = LawStatus.INFEASIBLE
    e.step(0, 0.0, state(), SEEN)
    s.pursuit.status = LawStatus.OPTIMAL
    assert e.mode is Mode.SACCADE


def test_guards_are_bound_to_the_charts_events():
    table = EyeChart.guard_table()
    assert [ev for ev, _ in table[Mode.SCAN]] == [
        Event.DETECTED_TRACK,
        Event.DETECTED_FAR,
        Event.CUED,
    ]
    assert {ev for row in table.values() for ev, _ in row} == set(Event)

    def blink(e, m, state, obs):  # a guard for an event the chart does not have
        return None

    with pytest.raises(TypeError, match="blink"):
        Eye("x", BEHAVIOR, stubs().laws, field_of_view_rad=(1.0, 0.8), guards={"blink": blink})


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


def test_pursuit_rides_out_a_few_frames_without_the_target_then_fails():
    e, s, log = tracking_eye()
    s.saccade.status = LawStatus.OPTIMAL
    coast = BEHAVIOR.estimator.coast_frames
    assert coast >= 1
    for k in range(coast):  # a dropped frame, a blink: pursuit goes on, on the prediction
        e.step(k, k * TS, state(), None)
        assert e.mode is Mode.SMOOTH_PURSUIT
    e.step(coast, coast * TS, state(), SEEN)  # seen again: the count starts over
    for k in range(coast + 1, 2 * coast + 1):
        e.step(k, k * TS, state(), None)
        assert e.mode is Mode.SMOOTH_PURSUIT
    e.step(2 * coast + 1, (2 * coast + 1) * TS, state(), None)
    assert e.mode is Mode.SACCADE
    assert log[0].cause == "pursuit_failed" and log[0].numbers["visible"] is False


def test_pursuit_does_not_coast_on_a_prediction_it_no_longer_trusts():
    from oculomotor.models.estimator import KalmanState

    e, s, log = tracking_eye()
    s.saccade.status = LawStatus.OPTIMAL
    # a track whose angle is uncertain beyond a third of the window
    sigma = BEHAVIOR.pursuit.window_rad / 2
    vague = KalmanState(np.array([0.01, 0.0, 0.0]), np.diag([sigma**2, 1e-4, 1.0]))
    e.memory.track.kf = [vague, vague]
    e.step(0, 0.0, state(), None)
    assert e.mode is Mode.SACCADE and log[0].numbers["visible"] is False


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


def test_axes_that_land_on_different_frames_land_the_saccade():
    # each axis its own saccade law: pan reaches its landing set first and is pushed out of
    # it again (pursuit on the prediction holds it near, not in), then tilt reaches its own
    pursuit = StubLaw()
    sac = {n: StubLaw(status=LawStatus.OPTIMAL, horizon=3, n_params=5) for n in ("pan", "tilt")}
    axes = [
        AxisLaws(n, tracking_model(getattr(PLANT, n), TS, 4.0), pursuit, sac[n])
        for n in ("pan", "tilt")
    ]
    fov = PLANT.camera.field_of_view_rad
    e = Eye("left", BEHAVIOR, UnitLaws(*axes), start=Mode.SMOOTH_PURSUIT, field_of_view_rad=fov)
    log: list = []
    e.subscribe(log.append)
    e.start_on_target((0.01, 0.0), (0.0, 0.0))
    pursuit.status = LawStatus.INFEASIBLE
    e.step(0, 0.0, state(), SEEN)
    pursuit.status = LawStatus.OPTIMAL
    assert e.mode is Mode.SACCADE
    sac["pan"].status = LawStatus.LANDED
    e.step(1, TS, state(), None)
    assert e.mode is Mode.SACCADE  # tilt has not landed
    n_pan = len(sac["pan"].calls)
    sac["pan"].status, sac["tilt"].status = LawStatus.OPTIMAL, LawStatus.LANDED
    e.step(2, 2 * TS, state(), None)
    assert [t.cause for t in log] == ["pursuit_failed", "landed"]
    assert e.mode is Mode.REACQUIRE
    # once landed, pan is held by pursuit on the prediction: its saccade law is not asked
    assert len(sac["pan"].calls) == n_pan


def test_reacquire_takes_the_target_wherever_it_is_in_the_image():
    e, s, log = tracking_eye()
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    e.step(1, TS, state(), None)  # landed; nothing in this frame
    assert e.mode is Mode.REACQUIRE
    s.saccade.status = LawStatus.OPTIMAL  # the new saccade has somewhere to go
    e.step(2, 2 * TS, state(), FAR)  # seen, outside the reacquire radius ...
    assert e.mode is Mode.REACQUIRE  # ... once: one frame tells where, not how it moves
    e.step(3, 3 * TS, state(), FAR)  # twice: a saccade to it
    assert e.mode is Mode.SACCADE
    assert [t.cause for t in log][-2:] == ["landed", "seen_far"]
    assert log[-1].numbers["d_psi_deg"] == pytest.approx(10.0, abs=1e-6)
    est = e.target_estimate()
    assert est is not None and est[0].angle_rad == pytest.approx(FAR.d_psi_rad, abs=1e-3)
    # the new saccade lands at once (stub) and this time the target is near the centre
    s.saccade.status = LawStatus.LANDED
    e.step(4, 4 * TS, state(), SEEN)
    assert e.mode is Mode.SMOOTH_PURSUIT


def test_found_only_where_pursuit_can_hold_it():
    e, s, log = tracking_eye()
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    s.pursuit.status = LawStatus.INFEASIBLE  # near the centre, but pursuit cannot take it
    e.step(1, TS, state(), SEEN)
    assert e.mode is Mode.REACQUIRE and "found" not in [t.cause for t in log]
    s.saccade.status = LawStatus.OPTIMAL
    e.step(2, 2 * TS, state(), SEEN)  # seen twice: a saccade to it, not pursuit
    assert e.mode is Mode.SACCADE and log[-1].cause == "seen_far"


def test_an_unreachable_saccade_is_refused_at_onset():
    e, s, log = tracking_eye()
    s.pursuit.status = LawStatus.INFEASIBLE
    s.saccade.status, s.saccade.horizon = LawStatus.INFEASIBLE, None
    e.step(0, 0.0, state(), SEEN)
    assert [t.cause for t in log] == ["pursuit_failed", "unreachable"]
    assert e.mode is Mode.SCAN and log[-1].tick == 0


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
    est = e.target_estimate()
    assert est is not None  # the track goes on predicting while it is searched for
    s.saccade.calls.clear()
    s.saccade.status = LawStatus.OPTIMAL
    e.step(k, k * TS, state(), None)
    # the first scan move goes to the target's expected angle, not to a fixation
    assert s.saccade.calls[0][2] == pytest.approx(est[0].angle_rad, abs=1e-9)
    assert abs(est[0].angle_rad) < 0.1


def test_the_expected_area_is_searched_only_while_the_track_knows_where():
    from oculomotor.models.estimator import KalmanState

    e, s, log = tracking_eye()
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    fov_h, fov_v = PLANT.camera.field_of_view_rad
    vague = KalmanState(np.array([0.3, 0.0, 0.0]), np.diag([(fov_h / 3) ** 2, 1e-4, 1.0]))
    k = 1
    while e.mode is not Mode.SCAN:
        e.memory.track.kf = [vague, vague]  # the track has lost what it knew
        e.step(k, k * TS, state(), None)
        k += 1
    assert e.target_estimate() is None  # dropped: the policy's fixations instead
    s.saccade.calls.clear()
    e.step(k, k * TS, state(), None)
    first = e.scan.fixation("left", 0)
    assert s.saccade.calls[0][2] == pytest.approx(first[0], abs=1e-9)


def test_saccade_timeout_counts_from_the_planned_landing():
    e, s, log = tracking_eye()
    into_saccade(e, s)  # the stub plans 3 frames
    n = 3 + math.ceil(BEHAVIOR.saccade_timeout_s / TS - 1e-9)
    for k in range(1, n + 2):
        e.step(k, k * TS, state(), None)
        if e.mode is not Mode.SACCADE:
            break
    assert log[1].cause == "saccade_timeout"
    assert log[1].numbers["ticks"] == n and log[1].numbers["planned_ticks"] == 3


def test_zeno_loop_is_an_error():
    def always(e, m, state, obs):  # pursuit -> saccade -> reacquire -> pursuit -> ...
        return {}

    s = stubs()
    restless = {Event.PURSUIT_FAILED: always, Event.LANDED: always, Event.FOUND: always}
    e = Eye("left", BEHAVIOR, s.laws, start=Mode.SMOOTH_PURSUIT,
            field_of_view_rad=PLANT.camera.field_of_view_rad, guards=restless)  # fmt: skip
    e.start_on_target((0.01, 0.0), (0.0, 0.0))
    with pytest.raises(SimulationError, match="Zeno"):
        e.step(0, 0.0, state(), SEEN)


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


def test_a_saccade_holds_the_acceleration_estimate_for_its_horizon_only():
    from oculomotor.models.estimator import KalmanState

    e, s, log = tracking_eye()
    accel, rate = 1.0, 0.5  # rad/s^2, rad/s: the track of a pursuit
    track = KalmanState(np.array([0.01, rate, accel]), np.diag([1e-8, 1e-4, 1e-2]))
    e.memory.track.kf = [track, track]
    s.pursuit.status = LawStatus.INFEASIBLE
    s.saccade.status, s.saccade.horizon = LawStatus.OPTIMAL, 20
    e.step(0, 0.0, state(), None)  # no image: the track predicts one period, then pursuit fails
    assert e.mode is Mode.SACCADE and log[-1].cause == "pursuit_failed"
    leak = 1.0 / BEHAVIOR.pursuit.target_speed_time_constant_s
    rate0 = rate + accel * TS
    assert e.memory.saccade.vbar[0] == pytest.approx(accel + leak * rate0)
    held = math.ceil(BEHAVIOR.estimator.accel_horizon_s / TS - 1e-9)
    vbars = []
    for k in range(1, held + 3):
        e.step(k, k * TS, state(), None)
        vbars.append(e.memory.saccade.vbar[0])
    # held over the horizon's predictor steps (ticks 0 .. held-1; the switch ends the last) ...
    assert all(v == pytest.approx(accel + leak * rate0) for v in vbars[: held - 2])
    assert vbars[held - 2] != pytest.approx(vbars[0])
    # ... then the target is predicted to coast: v_bar is the leak of the rate reached
    predicted_rate = e.memory.saccade.pred[0][1]
    assert vbars[-1] == pytest.approx(leak * predicted_rate)
    assert predicted_rate == pytest.approx(rate0 + accel * held * TS, rel=0.05)


def test_a_frame_returns_its_record():
    e, s, log = tracking_eye()
    rec = e.advance(0, 0.0, state(), SEEN)
    assert rec.tick == 0 and rec.observation == SEEN and rec.transitions == ()
    assert rec.command.mode is Mode.SMOOTH_PURSUIT and rec.command.u_pan == s.pursuit.u
    s.saccade.status, s.saccade.horizon = LawStatus.OPTIMAL, 3
    s.pursuit.status = LawStatus.INFEASIBLE  # pursuit fails on this frame: a saccade
    rec = e.advance(1, TS, state(), SEEN)
    assert [t.cause for t in rec.transitions] == ["pursuit_failed"]
    assert rec.transitions == tuple(log[-1:])  # the listeners saw the same records
    assert rec.command.mode is Mode.SACCADE and rec.command.horizon_pan == 3
    rec = e.advance(2, 2 * TS, state(), SEEN)
    assert rec.observation is None  # ballistic: the frame was not taken in


def test_a_lazy_frame_is_taken_in_only_when_used():
    e, s, _ = tracking_eye()
    calls = []

    def frame():
        calls.append(1)
        return SEEN

    assert e.advance(0, 0.0, state(), frame).observation == SEEN and calls == [1]
    s.saccade.status, s.pursuit.status = LawStatus.OPTIMAL, LawStatus.INFEASIBLE
    assert e.advance(1, TS, state(), frame).observation == SEEN  # taken in, then pursuit fails
    assert e.mode is Mode.SACCADE and calls == [1, 1]
    assert e.advance(2, 2 * TS, state(), frame).observation is None  # ballistic: not called
    assert calls == [1, 1]


class HoldingCoordinator:
    """Hooks that hold every saccade exit and keep scanning eyes on their fixation."""

    def __init__(self):
        self.asked: list[tuple[str, Event]] = []

    def hold_exit(self, eye, event, numbers):
        self.asked.append((eye, event))
        return True

    def leave_fixation(self, eye):
        return False


def test_a_coordinator_holds_and_releases_a_landing_through_its_hooks():
    e, s, _ = tracking_eye()
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    hooks = HoldingCoordinator()
    e.update(1, TS, state(), SEEN, hooks=hooks)
    assert e.mode is Mode.SACCADE and hooks.asked == [("left", Event.LANDED)]
    e.release(Event.LANDED, together=2)  # lands, then runs the new mode's guards at once
    rec = e.finish(state())
    assert [t.cause for t in rec.transitions] == ["landed", "found"]
    assert rec.transitions[0].numbers == {"together": 2}
    assert hooks.asked == [("left", Event.LANDED)]
    # without hooks the same landing is not held
    e2, s2, _ = tracking_eye()
    into_saccade(e2, s2)
    s2.saccade.status = LawStatus.LANDED
    assert e2.advance(1, TS, state(), SEEN).transitions[0].cause == "landed"


def test_a_coordinator_keeps_a_scanning_eye_on_its_fixation():
    class Still:
        dwell_s = 0.0

        def fixation(self, eye, index):
            return ((0.0, 0.0), (0.3, 0.0))[index % 2]

    e, _, _ = eye(scan=Still())
    e.step(0, 0.0, state(), None)  # lands on the first fixation and moves on (no hooks)
    assert e.memory.scan.goal == (0.3, 0.0)
    e2, _, _ = eye(scan=Still())
    e2.update(0, 0.0, state(), None, hooks=HoldingCoordinator())
    e2.finish(state())
    assert e2.memory.scan.goal == (0.0, 0.0) and e2.memory.scan.landed  # held there


def test_stateful_laws_are_reset_once_per_run():
    from oculomotor.control.law import StatefulLaw, reset_laws

    @dataclass
    class Planner(StubLaw):
        resets: int = 0

        def reset(self) -> None:
            self.resets += 1

    planner = Planner(status=LawStatus.LANDED, horizon=0, n_params=5)
    s = stubs()
    axes = [
        AxisLaws(a.axis_name, a.model, a.pursuit, planner if a.axis_name == "pan" else a.saccade)
        for a in s.laws.axes
    ]
    laws = UnitLaws(*axes)
    assert isinstance(planner, StatefulLaw) and not isinstance(s.pursuit, StatefulLaw)
    assert reset_laws([laws, laws]) == 1  # shared by two eyes: reset once
    assert planner.resets == 1


def test_a_released_frame_runs_to_completion_without_being_held_again():
    from oculomotor.automaton.eye import GUARDS

    calls = {"found": 0}

    def found_second_time(e, m, st, obs):  # the first reacquire does not find it ...
        calls["found"] += 1
        return None if calls["found"] == 1 else GUARDS[Event.FOUND](e, m, st, obs)

    def seen_far_once(e, m, st, obs):  # ... but sees it elsewhere: a second saccade
        return {} if calls["found"] == 1 else None

    s = stubs()
    guards = {Event.FOUND: found_second_time, Event.SEEN_FAR: seen_far_once}
    e = Eye("left", BEHAVIOR, s.laws, start=Mode.SMOOTH_PURSUIT, guards=guards,
            field_of_view_rad=PLANT.camera.field_of_view_rad)  # fmt: skip
    e.start_on_target((0.01, 0.0), (0.0, 0.0))
    into_saccade(e, s)
    s.saccade.status = LawStatus.LANDED
    hooks = HoldingCoordinator()
    e.update(1, TS, state(), SEEN, hooks=hooks)
    e.release(Event.LANDED)  # the second saccade lands on this frame too, unheld
    rec = e.finish(state())
    assert [t.cause for t in rec.transitions] == ["landed", "seen_far", "landed", "found"]
    assert hooks.asked == [("left", Event.LANDED)]  # asked once, before the release


@pytest.mark.parametrize("mode", [Mode.SMOOTH_PURSUIT, Mode.SACCADE])
def test_frames_the_loop_could_not_run_pass_for_the_estimate(mode):
    """A real-time clock drops a frame already past (its tick numbers skip): the track and the
    ballistic prediction are carried over the frames missed, so a pursuit's estimate after
    the gap is the target's rate (one period's prediction for the two frames took the whole
    lead for a rate, ~3x the target's), and a saccade's prediction is where the target is."""
    rate = 0.3  # rad/s, constant: the target at rate * t, the unit still at 0
    e, s, _ = eye(Mode.SMOOTH_PURSUIT)
    e.start_on_target((0.0, 0.0), (rate, 0.0))
    if mode is Mode.SACCADE:
        s.saccade.status, s.saccade.horizon = LawStatus.OPTIMAL, 5
    for k in (0, 1, 2, 3, 6, 7):  # frames 4 and 5 dropped
        if k == 3 and mode is Mode.SACCADE:  # pursuit fails: ballistic, no image used
            s.pursuit.status = LawStatus.INFEASIBLE
        obs = Observation(rate * k * TS, 0.0)
        e.step(k, k * TS, state(), obs)
        s.pursuit.status = LawStatus.OPTIMAL
        est = e.target_estimate()
        assert est is not None
        assert est[0].angle_rad == pytest.approx(rate * k * TS, abs=1e-4), k
        if mode is Mode.SMOOTH_PURSUIT:
            assert est[0].rate_rad_s == pytest.approx(rate, rel=0.05), k
    if mode is Mode.SACCADE:
        assert e.mode is Mode.SACCADE
        assert e.memory.saccade.pred[0][0] == pytest.approx(rate * 8 * TS, abs=1e-4)
