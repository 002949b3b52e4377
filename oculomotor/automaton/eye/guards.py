"""The eye's guards: one predicate per event of the chart, as functions of the eye's fixed
parts, its memory, the unit's state and what the frame shows.

A guard returns the numbers to record with the transition when it holds, else None. The chart
states which events leave which mode and in which order they are tried
(:meth:`~oculomotor.automaton.chart.EyeChart.guard_table`); :func:`bind_guards` pairs them with
:data:`GUARDS` and refuses a table that names an event without a guard or a guard without an
event. ``obs`` is None when the frame showed nothing or the eye is ballistic (it takes no
image in a saccade or a scan move).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

from oculomotor.automaton.chart import Event, Mode
from oculomotor.automaton.eye.lawbank import PURSUIT, SACCADE
from oculomotor.automaton.eye.memory import EyeMemory
from oculomotor.automaton.eye.parts import EyeParts
from oculomotor.automaton.eye.records import AXES, EyeState, Observation
from oculomotor.control.law import LawStatus
from oculomotor.errors import SimulationError
from oculomotor.models import kinematics as kin

Guard = Callable[[EyeParts, EyeMemory, EyeState, "Observation | None"], "dict | None"]


def track_numbers(e: EyeParts, m: EyeMemory, state: EyeState) -> dict[str, object]:
    """The tracking error and its rate per axis (degrees), as transitions record them."""
    out: dict[str, object] = {}
    for i, ax in enumerate(AXES):
        kf = m.track.kf[i]
        if kf is None:
            raise SimulationError(f"eye '{e.name}': no target estimate in {m.mode.label}")
        cam = state[i]
        out[f"{ax}_error_deg"] = round(math.degrees(kf.angle - cam[0]), 4)
        out[f"{ax}_error_rate_deg_s"] = round(math.degrees(kf.rate - cam[1]), 4)
    return out


def landable(e: EyeParts, m: EyeMemory, state: EyeState) -> bool:
    """Whether a saccade to the track (as one started now would predict it) can land: a
    target seen where the unit cannot go (beyond its range, or outrunning it) is watched, not
    chased with a saccade refused every frame."""
    for i in range(2):
        kf = m.track.kf[i]
        if kf is None:
            return False
        cam = state[i]
        vbar = e.tracker.predictors[i].leak * kf.rate
        p = (cam[0], cam[1], kf.angle - cam[0], kf.rate - cam[1], vbar)
        if e.laws.call(SACCADE, i, p)[1].status is LawStatus.INFEASIBLE:
            return False
    return True


def detected_track(
    e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None
) -> dict | None:
    if obs is None or m.track.kf[0] is None or not e.laws.pursuit_feasible(m.track.kf, state):
        return None
    return track_numbers(e, m, state)


def detected_far(
    e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None
) -> dict | None:
    if obs is None or m.track.kf[0] is None or not landable(e, m, state):
        return None
    return track_numbers(e, m, state)


def pursuit_failed(
    e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None
) -> dict | None:
    # with a noisy camera: feasible at a state the estimate cannot be told from
    plausible, doubt = e.laws.pursuit_plausible, e.tracker.doubt_sigma
    if obs is None and m.pursuit.coasted <= e.behavior.estimator.coast_frames:
        # A frame without the target: pursue the prediction while it is still good (a
        # dropped frame or a blink is not a lost target).
        w = e.behavior.pursuit.window_rad / 3.0
        if plausible(m.track.kf, state, doubt) and e.tracker.knows_where(m.track, (w, w)):
            return None
    elif obs is not None and plausible(m.track.kf, state, doubt):
        return None
    return {"visible": obs is not None, **track_numbers(e, m, state)}


def landed(e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None) -> dict | None:
    # an axis that has reached its landing set stays landed (held there by pursuit): the two
    # axes need not be in theirs on the same frame
    # (or missed it by a little where pursuit can take over, LawBank.missed_landing)
    s = m.saccade
    short = 0
    for i in range(2):
        if s.landed[i]:
            continue
        if e.laws.saccade_to(i, state[i], s.pred[i], s.vbar[i])[1].status is LawStatus.LANDED:
            continue
        if not e.laws.missed_landing(i, state[i], s.pred[i], s.due[i]):
            return None
        short += 1
    return {"ticks": s.ticks, "short_axes": short} if short else {"ticks": s.ticks}


def unreachable(e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None) -> dict | None:
    # only at onset: a plan made then stays reachable under the model it was made with
    s = m.saccade
    if s.ticks > 0:
        return None
    for i, ax in enumerate(AXES):
        if e.laws.saccade_to(i, state[i], s.pred[i], s.vbar[i])[1].status is LawStatus.INFEASIBLE:
            return {"axis": ax, **track_numbers(e, m, state)}
    return None


def saccade_timeout(
    e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None
) -> dict | None:
    s = m.saccade
    limit = s.planned + e.behavior.saccade_timeout_s / e.period_s
    if s.planned >= 0 and s.ticks >= limit:
        return {"ticks": s.ticks, "planned_ticks": s.planned}
    return None


def found(e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None) -> dict | None:
    r_mem = m.reacquire
    tick = m.frame.tick
    if obs is not None and r_mem.seen_tick != tick:
        r_mem.seen += 1
        r_mem.seen_tick = tick
    r = e.behavior.reacquire_radius_rad
    if obs is None or abs(obs.d_psi_rad) > r or abs(obs.d_theta_rad) > r:
        return None
    # the image was taken the camera's latency ago; pursuit acts when its command does
    capture = m.frame.capture or m.frame.real or state
    seen = kin.target_angles(obs.d_psi_rad, obs.d_theta_rad, capture[0][0], capture[1][0])
    ahead = (e.tracker.latency + e.tracker.lead) * e.period_s
    for i in range(2):  # pursuit must hold the target where it was found (now)
        cam = state[i]
        rate = m.saccade.pred[i][1]
        angle = float(seen[i]) + ahead * rate if ahead else float(seen[i])
        p = (cam[0], cam[1], angle - cam[0], rate - cam[1])
        if not e.laws.call(PURSUIT, i, p)[1].feasible:
            return None
    r_mem.found_at = seen
    return {"ticks": r_mem.ticks, **track_numbers(e, m, state)}


def seen_far(e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None) -> dict | None:
    # Seen away from where the saccade put it: a new saccade to it, once two frames have
    # shown it (the filter, which takes every reacquire frame, then knows how it moves; from
    # one frame a moving target would be chased to where it was).
    if obs is None or m.reacquire.seen < 2:
        return None
    return {
        "ticks": m.reacquire.ticks,
        "d_psi_deg": round(math.degrees(obs.d_psi_rad), 4),
        "d_theta_deg": round(math.degrees(obs.d_theta_rad), 4),
    }


def cued(e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None) -> dict | None:
    return None  # a coordinator's event (Eye.cue), never the eye's own


def not_found(e: EyeParts, m: EyeMemory, state: EyeState, obs: Observation | None) -> dict | None:
    if m.reacquire.ticks >= e.behavior.reacquire_frames:
        return {"ticks": m.reacquire.ticks}
    return None


GUARDS: dict[Event, Guard] = {
    Event.DETECTED_TRACK: detected_track,
    Event.DETECTED_FAR: detected_far,
    Event.PURSUIT_FAILED: pursuit_failed,
    Event.LANDED: landed,
    Event.UNREACHABLE: unreachable,
    Event.SACCADE_TIMEOUT: saccade_timeout,
    Event.FOUND: found,
    Event.SEEN_FAR: seen_far,
    Event.CUED: cued,
    Event.NOT_FOUND: not_found,
}


def bind_guards(
    table: Mapping[Mode, tuple[tuple[Event, Mode], ...]],
    overrides: Mapping[Event | str, Guard] | None = None,
) -> dict[Mode, tuple[tuple[Event, Guard], ...]]:
    """Each mode's (event, guard) pairs in the chart's order: :data:`GUARDS` with
    ``overrides`` (keyed by event or its name) in their place. A guard for an event the chart
    does not have, or an event without a guard, is a :class:`TypeError`."""
    guards: dict[str, Guard] = {ev.value: g for ev, g in GUARDS.items()}
    for key, g in (overrides or {}).items():
        guards[key.value if isinstance(key, Event) else str(key)] = g
    events = {ev.value for row in table.values() for ev, _ in row}
    missing = sorted(events - set(guards))
    extra = sorted(set(guards) - events)
    if missing or extra:
        raise TypeError(
            f"guards must match the chart's events; missing {missing}, not in the chart {extra}"
        )
    return {mode: tuple((ev, guards[ev.value]) for ev, _ in row) for mode, row in table.items()}
