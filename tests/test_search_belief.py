"""The belief scan (``[scan] policy = "belief"``, issue 26): its belief, its decisions, and what
it does to a search against the heuristics.

Fast tests drive the policy alone (:func:`looks`: each fixation reached at its closed-form
minimum time, then its dwell's frames reported as seen with nothing in them); the search tests
run the study's scenarios on a few placements (the 48-placement figures are the README's,
from ``oculomotor study search``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from oculomotor.automaton.belief import move_time_s
from oculomotor.automaton.belief_scan import BeliefEye, BeliefScan
from oculomotor.automaton.eye import AxisState, EyeState
from oculomotor.errors import ConfigError
from oculomotor.models.geometry import gaze, sight, to_camera
from oculomotor.scenario.loader import load_behavior, load_scenario
from oculomotor.sim.run import preflight

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "studies" / "search-random.toml"
CHAMELEON = ROOT / "scenarios" / "studies" / "search-chameleon.toml"


def _policies(path: Path, behavior: str, **scan) -> tuple[object, dict[str, BeliefEye]]:
    sc = load_scenario(path, {"head.behavior": behavior})
    policy = sc.behavior.scan
    if scan:
        from dataclasses import replace

        policy = replace(policy, **scan)
    _head, per_eye, _ = preflight(sc, policy)
    return sc, per_eye  # type: ignore[return-value]


def _state(pan: float, tilt: float) -> EyeState:
    return EyeState(AxisState(pan, 0.0), AxisState(tilt, 0.0))


def looks(per_eye: dict[str, BeliefEye], n: int) -> dict[str, list[tuple[float, float]]]:
    """``n`` fixations per eye, the eyes deciding in turn as their dwells end: each move takes
    its closed-form minimum time, each dwell's frames are seen with nothing in them."""
    eyes = list(per_eye.values())
    period = eyes[0].period_s
    frames = max(1, round(eyes[0].dwell_s / period))
    out: dict[str, list[tuple[float, float]]] = {e.name: [] for e in eyes}
    free_at = {e.name: 0.0 for e in eyes}  # when each eye's dwell ends
    pose = {e.name: (0.0, 0.0) for e in eyes}
    index = {e.name: 0 for e in eyes}
    t = 0.0
    while min(len(v) for v in out.values()) < n:
        eye = min(eyes, key=lambda e: free_at[e.name])
        t = max(t, free_at[eye.name])
        eye.see(t, _state(*pose[eye.name]), False, None)
        goal = eye.fixation(eye.name, index[eye.name])
        index[eye.name] += 1
        out[eye.name].append(goal)
        move = max(
            float(move_time_s(ax, np.array(g - p), period))
            for ax, g, p in zip(eye.axes, goal, pose[eye.name], strict=True)
        )
        for k in range(frames):  # the dwell, frame by frame (the other eye's frames too)
            eye.see(t + move + k * period, _state(*goal), True, None)
        pose[eye.name] = goal
        free_at[eye.name] = t + move + frames * period
    return out


def _azimuths(sc, per_eye, fixations) -> np.ndarray:
    mounts = {e.name: e.mount for e in sc.build_head().eyes}
    az = []
    for name, fx in fixations.items():
        for p, t in fx:
            g = gaze(mounts[name], p, t)
            az.append(math.degrees(math.atan2(g[1], g[0])))
    return np.array(az)


# ---------------------------------------------------------------- the belief itself
def test_seeing_nothing_moves_mass_out_of_the_view_and_seeing_the_target_into_it():
    _, per_eye = _policies(PAPER, "paper-belief")
    eye = per_eye["left"]
    b = eye.shared.belief
    view = b.footprints[0].detection(0.0, 0.0) > 0.5
    before_in, before_out = b.mass[view].sum(), b.mass[~view].sum()
    eye.see(0.0, _state(0.0, 0.0), True, None)
    assert b.mass[view].sum() < 0.2 * before_in  # p = 0.9 at the centre of the view
    assert b.mass[~view].sum() > before_out  # Bayes: the rest is more likely now
    assert b.absent + b.mass.sum() == pytest.approx(1.0)
    eye.see(1 / 30, _state(0.0, 0.0), True, (0.1, 0.0))  # seen 5.7 deg right of centre
    near = np.argmax(b.mass)
    assert b.present() == pytest.approx(1.0)
    assert abs(math.degrees(b.az[near]) - 5.7) <= 5.0 and abs(math.degrees(b.el[near])) <= 5.0


def test_mass_reappears_where_nothing_was_seen_at_the_appearance_rate():
    _, per_eye = _policies(PAPER, "paper-belief", diffusion_rad_s=0.0)  # appearance alone
    eye = per_eye["left"]
    b = eye.shared.belief
    view = b.footprints[0].detection(0.0, 0.0) > 0.5
    for k in range(5):
        eye.see(k / 30, _state(0.0, 0.0), True, None)
    emptied = b.mass[view].sum()
    eye.see(5.0, _state(0.0, 0.0), False, None)  # 5 s later, nothing taken in meanwhile
    assert b.mass[view].sum() > 5 * emptied


def test_bad_values_name_their_key():
    with pytest.raises(ConfigError, match=r"scan\.horizon"):
        BeliefScan(horizon=0)
    with pytest.raises(ConfigError, match=r"scan\.detection_probability"):
        BeliefScan(detection_probability=1.5)
    with pytest.raises(ConfigError, match="prior_azimuth_deg"):
        BeliefScan(prior_azimuth_rad=(1.0, 0.5))
    with pytest.raises(ConfigError, match=r"scan\.cell_deg.*quarter"):
        _policies(PAPER, "paper-belief", cell_rad=math.radians(20.0))


def test_a_behaviour_file_with_a_bad_belief_key_is_refused(tmp_path):
    f = tmp_path / "b.toml"
    f.write_text(
        (ROOT / "behaviors" / "paper-belief.toml")
        .read_text()
        .replace("horizon = 2", "horizon = 9")
        .replace('base = "paper"', f'base = "{ROOT / "behaviors" / "paper.toml"}"')
    )
    with pytest.raises(ConfigError, match=r"horizon.*\[1, 4\]"):
        load_behavior(f)


# ---------------------------------------------------------------- decisions
def test_a_left_prior_shifts_the_fixations_left():
    sc, uniform = _policies(PAPER, "paper-belief")
    _, left = _policies(
        PAPER, "paper-belief", prior_azimuth_rad=(math.radians(20), math.radians(160))
    )
    a_uniform = _azimuths(sc, uniform, looks(uniform, 8))
    a_left = _azimuths(sc, left, looks(left, 8))
    # head frame: +azimuth is left
    assert np.mean(a_left > 0) >= 0.9
    assert np.mean(a_left) > np.mean(a_uniform) + 30.0


def test_decisions_cost_under_5_ms_at_the_99th_percentile_with_two_eyes():
    for path, behavior in ((PAPER, "paper-belief"), (CHAMELEON, "chameleon-head-belief")):
        _, per_eye = _policies(path, behavior)
        looks(per_eye, 60)
        # CPU time: on a machine shared with other work the wall time adds preemption
        costs = np.concatenate([e.costs_s[1:] for e in per_eye.values()])
        assert np.percentile(costs, 99) <= 5e-3, (behavior, np.percentile(costs, 99))


# ---------------------------------------------------------------- searches
def _rig_run(path: Path, overrides: dict):
    import os

    from oculomotor.control.cache import DiskCache
    from oculomotor.sim.parts import SimClock
    from oculomotor.sim.run import build_rig, run_rig

    sc = load_scenario(path, overrides)
    cache = DiskCache(os.environ["OCULOMOTOR_CACHE"]) if "OCULOMOTOR_CACHE" in os.environ else None
    rig = build_rig(sc, cache=cache, stream=None)
    res = run_rig(rig, SimClock(rig.period_s, rig.n_ticks)).result
    return sc, rig, res


def test_a_target_appearing_where_an_eye_just_looked_is_found_by_the_next_look():
    from oculomotor.research.metrics import detection_times

    hidden = {"head.behavior": "paper-belief", "scenario.duration_s": 4.0,
              "targets[0].elevation.at_s": 100.0}  # fmt: skip
    sc, rig, _ = _rig_run(PAPER, hidden)
    left = rig.slots[0].eye.scan
    # a fixation the left eye dwelt on and left after 2 s: where it just looked
    (t_left, _), (_, goal) = next(
        (b, a) for a, b in zip(left.history, left.history[1:], strict=False) if b[0] and b[0] > 2.0
    )
    g = gaze(rig.slots[0].mount, *goal)
    az, el = math.degrees(math.atan2(g[1], g[0])), math.degrees(math.asin(g[2]))
    appear = t_left + 0.1
    seen = {
        "head.behavior": "paper-belief",
        "scenario.duration_s": appear + 10.0,
        "targets[0].azimuth.center_deg": az,
        "targets[0].azimuth.amplitude_deg": 0.5,
        "targets[0].elevation.at_s": appear,
        "targets[0].elevation.step_deg": el + 85.0,
    }
    sc, rig, res = _rig_run(PAPER, seen)
    d = detection_times(sc, res)[0]
    assert d.detected_s is not None, "never found"
    # the first fixation after it appeared that has it in its image (either eye)
    target = sc.targets[0].point(np.array([appear + 0.5]))[0]
    first, start = math.inf, math.inf
    for slot in rig.slots:
        hist = slot.eye.scan.history
        for (t0, fix), (t1, _) in zip(hist, [*hist[1:], (float(res.t[-1]), None)], strict=True):
            if t0 is None or t1 < appear:
                continue
            u = np.asarray(sight(slot.mount, tuple(target)))
            cx, cy, cz = to_camera(fix[0], fix[1], *u)
            half_h, half_v = (math.tan(0.5 * f) for f in sc.plant.camera.field_of_view_rad)
            if cx > 0 and abs(cy) <= half_h * cx and abs(cz) <= half_v * cx:
                if t0 < start:  # the earliest such look of the eyes
                    first, start = t1, t0  # decided at t0, that dwell ends at t1
                break
    assert first < math.inf, "no eye looked there again"
    # found on that look: after it was chosen, before the eye moved on
    assert start <= d.detected_s <= first + 1 / 30, (start, d.detected_s, first)


def test_chameleon_eyes_scan_apart_although_nothing_asks_for_it():
    from oculomotor.sim.metrics import head_metrics

    sc, _, res = _rig_run(
        ROOT / "scenarios" / "head" / "chameleon-head-search.toml",
        {"head.behavior": "chameleon-head-belief"},
    )
    h = head_metrics(sc, res)
    assert h is not None and h["scan_forward_backward_correlation"] < -0.3
    assert h["time_to_first_detection_s"] is not None


def _times_to_detection(path: Path, behaviors, placements: int, duration_s: float = 12.0):
    """Per behaviour, the time to detection (None: never) at each of ``placements`` study
    placements; each run stops at its first detection (what comes after is not measured)."""
    import os

    from oculomotor.control.cache import DiskCache
    from oculomotor.research.metrics import detection_times
    from oculomotor.research.studies import random_directions
    from oculomotor.sim.parts import BaseSink, SimClock
    from oculomotor.sim.run import build_rig, run_rig, scenario_laws

    class Found(BaseSink):
        found = False

        def on_transition(self, tr):
            self.found |= tr.cause in ("detected_track", "detected_far")

    cache = DiskCache(os.environ["OCULOMOTOR_CACHE"]) if "OCULOMOTOR_CACHE" in os.environ else None
    laws = None
    out: dict[str, list[float | None]] = {}
    for behavior in behaviors:
        out[behavior] = []
        for az in random_directions(placements):
            sc = load_scenario(path, {"head.behavior": behavior, "scenario.duration_s": duration_s,
                                      "targets[0].azimuth.center_deg": az})  # fmt: skip
            laws = laws or scenario_laws(sc, "explicit", cache, stream=None)
            rig = build_rig(sc, laws, stream=None)
            found = Found()
            clock = SimClock(rig.period_s, rig.n_ticks)
            res = run_rig(rig, clock, [found], stop=lambda f=found: "found" if f.found else None)
            out[behavior].append(detection_times(sc, res.result)[0].latency_s)
    return out


def _median_all(times) -> float:
    return float(np.median([math.inf if t is None else t for t in times]))


@pytest.mark.parametrize(("path", "head", "placements"), [(PAPER, "paper", 16),
                                                          (CHAMELEON, "chameleon", 8)])  # fmt: skip
def test_belief_search_is_30_percent_faster_than_the_best_heuristic(
    path, head, placements, monkeypatch
):
    """The median over every placement (a miss counted as never found) against the best
    heuristic's; the found count no lower than any heuristic's. (48 placements: the README's
    table, from ``oculomotor study search``.)"""
    from oculomotor.automaton.head_scan import ConjugateScan
    from oculomotor.research.studies import SEARCH_HEADS

    # the human's fixation points take 6 s to choose on the paper robot, the same each run
    memo: dict = {}
    plain = ConjugateScan.fixation_points

    def once(self, view):
        if (self, view) not in memo:
            memo[self, view] = plain(self, view)
        return memo[self, view]

    monkeypatch.setattr(ConjugateScan, "fixation_points", once)
    policies = SEARCH_HEADS[head][1]
    times = _times_to_detection(path, policies, placements)
    belief = times.pop(policies[-1])
    best = min(_median_all(t) for t in times.values())
    assert _median_all(belief) <= 0.7 * best, (belief, times)
    found = sum(t is not None for t in belief)
    assert found >= max(sum(t is not None for t in ts) for ts in times.values()), times


def test_a_lone_eye_is_told_its_frames_by_the_loop():
    """One eye, no coordinator: the loop reports its frames (a belief that heard nothing
    would count each dwell as seen empty and say so by ``looks == 0``)."""
    path = ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml"
    over = {"head.behavior": "paper-belief", "head.eyes[0].start": "scan",
            "scenario.duration_s": 3.0, "targets[0].elevation.value_deg": -80.0}  # fmt: skip
    _, rig, _ = _rig_run(path, over)
    eye = rig.slots[0].eye
    belief = eye.scan.shared.belief
    assert belief.looks == sum(eye.frames_processed.values()) > 0
    assert eye.scan.decisions >= 3
