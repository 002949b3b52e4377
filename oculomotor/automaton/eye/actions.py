"""The eye's actions: what entering a mode does, and each mode's law for one frame.

Functions of the eye's fixed parts and its memory, like the guards
(:mod:`~oculomotor.automaton.eye.guards`); :func:`act` returns the frame's command.
"""

from __future__ import annotations

import math

from oculomotor.automaton.chart import Mode
from oculomotor.automaton.eye.lawbank import PURSUIT, SACCADE
from oculomotor.automaton.eye.memory import EyeMemory
from oculomotor.automaton.eye.parts import EyeParts
from oculomotor.automaton.eye.records import AXES, Command, EyeHooks, EyeState
from oculomotor.control.law import LawStatus
from oculomotor.errors import SimulationError


def start_saccade(e: EyeParts, m: EyeMemory, with_accel: bool) -> None:
    """Set the ballistic prediction from the track: ``v_bar`` is the estimated input of the
    target model, held for ``accel_horizon_s`` (then the target coasts, see
    :func:`act_ballistic`). The acceleration comes from a pursuit's long track only
    (``with_accel``): a track of a frame or two, after a detection or a reacquire, knows a
    position and roughly a rate, and an acceleration differenced from it would send a long
    saccade far past the target."""
    s = m.saccade
    for i in range(2):
        kf = m.track.kf[i]
        if kf is None:
            raise SimulationError(f"eye '{e.name}': a saccade needs a target estimate")
        s.pred[i] = (kf.angle, kf.rate)
        accel = kf.accel if with_accel else 0.0
        s.vbar[i] = accel + e.tracker.predictors[i].leak * kf.rate
    horizon = e.behavior.estimator.accel_horizon_s
    s.accel_ticks = max(1, math.ceil(horizon / e.period_s - 1e-9)) if with_accel else 0


def vbar_numbers(m: EyeMemory) -> dict[str, object]:
    """The saccade's target-model input per axis (deg/s^2), as transitions record it."""
    v = m.saccade.vbar
    return {f"{ax}_v_bar_deg_s2": round(math.degrees(v[i]), 4) for i, ax in enumerate(AXES)}


def search_sigma(e: EyeParts) -> tuple[float, float]:
    """How uncertain the expected area may be and still be searched: a quarter of the field
    of view (so +-2 sigma fits in one view), else the pursuit window."""
    fov = e.field_of_view_rad
    if fov is None:
        w = e.behavior.pursuit.window_rad
        return w, w
    return fov[0] / 4.0, fov[1] / 4.0


def next_scan_goal(e: EyeParts, m: EyeMemory) -> tuple[float, float]:
    """The expected area while the track still says where the target is (its angle's
    standard deviation within :func:`search_sigma`), else the policy's next fixation."""
    kf0, kf1 = m.track.kf
    if kf0 is not None and kf1 is not None and e.tracker.knows_where(m.track, search_sigma(e)):
        return e.clip((kf0.angle, kf1.angle))
    e.tracker.clear(m.track)  # the track says nothing any more: a detection starts afresh
    return e.scan.fixation(e.name, m.scan.fix_index)


def enter(e: EyeParts, m: EyeMemory, mode: Mode) -> None:
    """What entering ``mode`` does to the memory."""
    if mode is Mode.SACCADE:
        s = m.saccade
        s.count += 1
        s.ticks = 0
        s.planned = -1
        s.landed[0] = s.landed[1] = False
        s.due[0] = s.due[1] = False
    elif mode is Mode.REACQUIRE:
        r = m.reacquire
        r.ticks = 0
        r.seen = 0
        r.seen_tick = -1
    elif mode is Mode.SMOOTH_PURSUIT and m.reacquire.found_at is not None:
        # Found after a ballistic saccade: restart the filter at the measured angle with the
        # predicted rate and input (the ballistic prediction is the best prior).
        pred, vbar, at = m.saccade.pred, m.saccade.vbar, m.reacquire.found_at
        rates = (pred[0][1], pred[1][1])
        accels = tuple(vbar[i] - e.tracker.predictors[i].leak * rates[i] for i in range(2))
        e.tracker.restart(m.track, at, rates, accels, captured=True)  # type: ignore[arg-type]
        m.reacquire.found_at = None
    elif mode is Mode.SCAN:
        # Start with the target's expected area: the track keeps predicting (no image during
        # scan moves) and is searched while it still says where the target is (see
        # next_scan_goal); then the policy's fixations.
        sc = m.scan
        sc.goal = next_scan_goal(e, m)
        sc.landed = False
        sc.dwell_ticks = 0
    elif mode is Mode.SMOOTH_PURSUIT:
        m.pursuit.coasted = 0


def act(e: EyeParts, m: EyeMemory, state: EyeState, hooks: EyeHooks | None) -> Command:
    """The current mode's law for this frame: the command it gives."""
    mode = m.mode
    if mode is Mode.SMOOTH_PURSUIT:
        return act_pursuit(e, m, state)
    if mode is Mode.SACCADE or mode is Mode.REACQUIRE:
        return act_ballistic(e, m, state)
    return act_scan(e, m, state, hooks)


def act_pursuit(e: EyeParts, m: EyeMemory, state: EyeState) -> Command:
    """The robust pursuit law on both axes (the guard evaluated it at this estimate: its
    results are read back); an axis where it is infeasible holds."""
    laws = e.laws
    if laws.pursuit_plausible(m.track.kf, state, e.tracker.doubt_sigma):
        return Command(m.mode, laws.pursuit_input(0), laws.pursuit_input(1), -1, -1)
    us = [0.0, 0.0]
    for i in range(2):
        kf = m.track.kf[i]
        assert kf is not None  # pursuit_feasible raised otherwise
        cam = state[i]
        u, info = laws.call(PURSUIT, i, (cam[0], cam[1], kf.angle - cam[0], kf.rate - cam[1]))
        us[i] = u if info.feasible else laws.hold(i, cam)
    return Command(m.mode, us[0], us[1], -1, -1)


def act_ballistic(e: EyeParts, m: EyeMemory, state: EyeState) -> Command:
    """Saccade and reacquire: the minimum-time law to the predicted target (pursuit's once
    landed), and the prediction one period on."""
    laws, s = e.laws, m.saccade
    us = [0.0, 0.0]
    hz = [-1, -1]
    for i in range(2):
        cam = state[i]
        if not s.landed[i]:
            u, info = laws.saccade_to(i, cam, s.pred[i], s.vbar[i])
            s.landed[i] = info.status is LawStatus.LANDED or laws.missed_landing(
                i, cam, s.pred[i], s.due[i]
            )
            s.due[i] = info.horizon == 1 and info.feasible
        if s.landed[i]:
            # landed: pursuit on the prediction holds the axis (the landing set lies inside
            # pursuit's robust set) while the other axis lands
            angle, rate = s.pred[i]
            u, pinfo = laws.call(PURSUIT, i, (cam[0], cam[1], angle - cam[0], rate - cam[1]))
            if not pinfo.feasible:
                u = laws.hold(i, cam)
            hz[i] = 0
        elif info.feasible:
            hz[i] = info.horizon if info.horizon is not None else -1
        else:
            u = laws.hold(i, cam)
        us[i] = u
    advance_prediction(e, m)
    mode = m.mode
    if mode is Mode.SACCADE:
        if s.ticks == 0:
            s.planned = max(hz)
        s.ticks += 1
    else:
        m.reacquire.ticks += 1
    return Command(mode, us[0], us[1], hz[0], hz[1])


def advance_prediction(e: EyeParts, m: EyeMemory) -> None:
    """The ballistic prediction one period on (a saccade's or a reacquire's frame, or one the
    loop could not run)."""
    s = m.saccade
    for i in range(2):
        s.pred[i] = e.tracker.predictors[i].step(*s.pred[i], s.vbar[i])
    if m.mode is Mode.SACCADE and s.accel_ticks > 0:
        # the acceleration estimate is held for accel_horizon_s; after it the target is
        # predicted to coast at the rate reached (the saccade law plans again from there): a
        # constant acceleration extrapolated over a long saccade turns a braking target into
        # one that reverses and runs away
        s.accel_ticks -= 1
        if s.accel_ticks == 0:
            for i in range(2):
                s.vbar[i] = e.tracker.predictors[i].leak * s.pred[i][1]


def skip_frames(e: EyeParts, m: EyeMemory, state: EyeState, missed: int) -> None:
    """Frames the loop could not run (a real-time clock drops a frame already past): the
    time they took passes for the estimate and the ballistic prediction, which otherwise
    step one period a frame (two dropped frames at 38 deg/s showed pursuit a rate error of
    the target's whole rate, and the target was lost). The unit's rates are compared again
    from the next frame only (a change over several frames is no evidence of a delay)."""
    mode = m.mode
    for _ in range(missed):
        e.tracker.update(m.track, state, None)
        if mode is Mode.SACCADE or mode is Mode.REACQUIRE:
            advance_prediction(e, m)
    if mode is Mode.SACCADE:
        m.saccade.ticks += missed
    elif mode is Mode.REACQUIRE:
        m.reacquire.ticks += missed
    if m.unit is not None:
        m.unit.prev = None


def act_scan(e: EyeParts, m: EyeMemory, state: EyeState, hooks: EyeHooks | None) -> Command:
    """Scan: minimum-time moves between fixations with ``v_bar = 0``, then a dwell; the next
    fixation once the dwell is over (and the coordinator lets the eye go on)."""
    laws, sc = e.laws, m.scan
    goal = sc.goal
    us = [0.0, 0.0]
    landed_all = True
    for i in range(2):
        cam = state[i]
        x = (cam[0], cam[1], goal[i] - cam[0], -cam[1])
        u, info = laws.call(SACCADE, i, (*x, 0.0))
        if info.status is LawStatus.LANDED:
            u, pinfo = laws.call(PURSUIT, i, x)
            if not pinfo.feasible:
                u = laws.hold(i, cam)
        else:
            landed_all = False
            if not info.feasible:
                u = laws.hold(i, cam)
        us[i] = u
    if landed_all:
        sc.landed = True
    if sc.landed:
        sc.dwell_ticks += 1
        if sc.dwell_ticks * e.period_s >= e.scan.dwell_s and (
            hooks is None or hooks.leave_fixation(e.name)
        ):
            if m.track.kf[0] is None:
                sc.fix_index += 1
            sc.goal = next_scan_goal(e, m)
            sc.landed = False
            sc.dwell_ticks = 0
    return Command(m.mode, us[0], us[1], -1, -1)
