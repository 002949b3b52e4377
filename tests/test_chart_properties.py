"""The eye chart and the head chart against a small reference model, over random sequences
of guard outcomes (Hypothesis ``RuleBasedStateMachine``).

Each step draws what the guards see, per eye: whether the camera shows the target and where
(none, near the image centre, elsewhere in the image), whether the pursuit law is feasible,
and what the saccade law says (landed, under way, no landing). The eyes are real
:class:`~oculomotor.automaton.eye.Eye` objects over stub laws that answer those draws; the head
is a real :class:`~oculomotor.automaton.head.HeadCoordinator` whose every transition is also
sent to an instance of the python-statemachine head chart (which refuses any the chart lacks).

The reference model is written here from docs/design.md, section 6, not from the code: the allowed
``(mode, event) -> mode`` table, and what each transition needs of the tick's draws. The
profile is derandomised so CI runs the same sequences every time.
"""

from __future__ import annotations

import math

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule
from test_eye import BEHAVIOR, FAR, PLANT, SEEN, TS, stubs

from oculomotor import AxisState, Eye, EyeState, Mode
from oculomotor.automaton.chart import Region
from oculomotor.automaton.eye import Tracker
from oculomotor.automaton.head import HeadCoordinator
from oculomotor.control.law import LawStatus
from oculomotor.models.head import Mount

SCAN, PURSUIT, SACCADE, REACQUIRE = "scan", "smooth_pursuit", "saccade", "reacquire"

# The reference table (docs/design.md, section 6): (source, event) -> target.
REFERENCE = {
    (SCAN, "detected_track"): PURSUIT,
    (SCAN, "detected_far"): SACCADE,
    (PURSUIT, "pursuit_failed"): SACCADE,
    (SACCADE, "landed"): REACQUIRE,
    (SACCADE, "unreachable"): SCAN,
    (SACCADE, "saccade_timeout"): REACQUIRE,
    (REACQUIRE, "found"): PURSUIT,
    (REACQUIRE, "seen_far"): SACCADE,
    (REACQUIRE, "not_found"): SCAN,
    # a coordinator's: hand-over or joining a synchronous saccade
    (SCAN, "cued"): SACCADE,
    (PURSUIT, "cued"): SACCADE,
    (REACQUIRE, "cued"): SACCADE,
}
LANDINGS = ("landed", "saccade_timeout")
SACCADE_SOURCES = {src for (src, _), tgt in REFERENCE.items() if tgt == SACCADE}

VIEW = st.sampled_from(("none", "near", "far"))
SACC = st.sampled_from((LawStatus.LANDED, LawStatus.OPTIMAL, LawStatus.INFEASIBLE))
OBS = {"none": None, "near": SEEN, "far": FAR}

PROFILE = settings(
    max_examples=40,
    stateful_step_count=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)


class SpiedTracker(Tracker):
    """A tracker that records every update it makes with an image, with the eye's mode and
    whether a scan move was under way (read off the eye's memory)."""

    def __init__(self, *a, **kw):
        self.image_uses: list[tuple[int, str, bool]] = []  # (tick, mode, scan move under way)
        self.memory = None
        super().__init__(*a, **kw)

    def update(self, track, state, obs):
        m = self.memory
        if obs is not None:
            self.image_uses.append((m.frame.tick, m.mode.label, not m.scan.landed))
        super().update(track, state, obs)


class SpiedEye(Eye):
    """An eye whose tracker records every update it makes with an image."""

    def __init__(self, name, behavior, laws, **kw):
        spy = SpiedTracker(behavior, (laws.pan.model, laws.tilt.model))
        super().__init__(name, behavior, laws, tracker=spy, **kw)
        spy.memory = self.memory
        self.image_uses = spy.image_uses


def make_eye(name: str, start: Mode):
    s = stubs()
    e = SpiedEye(
        name, BEHAVIOR, s.laws, start=start, field_of_view_rad=PLANT.camera.field_of_view_rad
    )
    if start is Mode.SMOOTH_PURSUIT:
        e.start_on_target((0.01, 0.0), (0.0, 0.0))
    log: list = []
    e.subscribe(log.append)
    return e, s, log


def _state() -> EyeState:
    return EyeState(AxisState(0.0, 0.0), AxisState(0.0, 0.0))


class EyeModel:
    """What the reference model checks of one eye's transitions on one tick."""

    def __init__(self, eye: SpiedEye, stub, log: list):
        self.eye, self.stub, self.log = eye, stub, log
        self.seen = 0
        # a coordinator holds a landing until every eye in a saccade has landed, and the held
        # landing stays ready even if the held eye's law no longer says landed on a later
        # frame: whether the law said so on some frame of the current saccade
        self.landed_in_saccade = False

    def draw(self, view: str, pursuit_ok: bool, sacc: LawStatus) -> None:
        self.view, self.pursuit_ok, self.sacc = view, pursuit_ok, sacc
        self.stub.pursuit.status = LawStatus.OPTIMAL if pursuit_ok else LawStatus.INFEASIBLE
        self.stub.saccade.status = sacc
        self.before = self.eye.mode.label
        self.n_log = len(self.log)
        self.n_uses = len(self.eye.image_uses)

    def check(
        self, tick: int, external: set[str] = frozenset(), held_landings: bool = False
    ) -> list:  # type: ignore[assignment]
        new = self.log[self.n_log :]
        mode = self.before
        held = held_landings and self.landed_in_saccade
        for tr in new:
            assert tr.tick == tick
            assert tr.source == mode, f"{tr} does not leave the mode the eye was in ({mode})"
            assert REFERENCE.get((tr.source, tr.cause)) == tr.target, f"not in the model: {tr}"
            if tr.cause == "cued":
                assert tr.cause in external, "only a coordinator cues an eye"
            if tr.target == SACCADE:
                assert tr.source in SACCADE_SOURCES
            if tr.cause == "found":
                # reacquire -> pursuit only with the target seen near the centre, pursuit feasible
                assert self.view == "near" and self.pursuit_ok, (tr, self.view, self.pursuit_ok)
            if tr.cause == "not_found":
                # else search: only after reacquire_frames frames without finding it
                assert tr.numbers["ticks"] >= BEHAVIOR.reacquire_frames
            if tr.cause == "landed":
                assert self.sacc is LawStatus.LANDED or held, (tr, self.sacc)
            if tr.cause == "unreachable":
                assert self.sacc is LawStatus.INFEASIBLE
            if tr.cause == "pursuit_failed":
                assert not self.pursuit_ok or self.view == "none"
            if tr.cause in ("detected_track", "detected_far", "seen_far"):
                assert self.view != "none", "a detection needs the target in the image"
            if tr.target == SACCADE:
                held = False  # a new saccade: its own landing has not been seen yet
            mode = tr.target
        assert self.eye.mode.label == mode
        self.landed_in_saccade = (
            mode == SACCADE and (held or self.sacc is LawStatus.LANDED)
        )
        # no measurement is used during a saccade (nor while a scan move is under way)
        for _tick, m, moving in self.eye.image_uses[self.n_uses :]:
            assert m != SACCADE, "an image was used in a saccade"
            assert not (m == SCAN and moving), "an image was used during a scan move"
        return new


class EyeChartMachine(RuleBasedStateMachine):
    """One eye, random guard outcomes: every transition is in the reference model."""

    @initialize(start=st.sampled_from((Mode.SCAN, Mode.SMOOTH_PURSUIT)))
    def start(self, start):
        self.eye, s, log = make_eye("left", start)
        self.model = EyeModel(self.eye, s, log)
        self.tick = 0

    @rule(view=VIEW, pursuit_ok=st.booleans(), sacc=SACC)
    def frame(self, view, pursuit_ok, sacc):
        self.model.draw(view, pursuit_ok, sacc)
        self.eye.step(self.tick, self.tick * TS, _state(), OBS[view])
        self.model.check(self.tick)
        self.tick += 1

    @invariant()
    def one_mode(self):
        if hasattr(self, "eye"):
            (value,) = tuple(self.eye.chart.configuration_values)  # exactly one
            assert str(value) == self.eye.mode.label


class HeadChartMachine(RuleBasedStateMachine):
    """Two eyes and the coordinator, random guard outcomes per eye."""

    @initialize(
        left=st.sampled_from((Mode.SCAN, Mode.SMOOTH_PURSUIT)),
        right=st.sampled_from((Mode.SCAN, Mode.SMOOTH_PURSUIT)),
    )
    def start(self, left, right):
        eyes, self.models = [], []
        for name, mode in (("left", left), ("right", right)):
            e, s, log = make_eye(name, mode)
            eyes.append(e)
            self.models.append(EyeModel(e, s, log))
        mounts = [Mount((0.0, 0.1, 0.0)), Mount((0.0, -0.1, 0.0))]
        self.head = HeadCoordinator(eyes, mounts, mirror_chart=True)
        self.head_log: list = []
        self.head.subscribe(self.head_log.append)
        self.tick = 0

    @rule(lv=VIEW, lp=st.booleans(), ls=SACC, rv=VIEW, rp=st.booleans(), rs=SACC)
    def frame(self, lv, lp, ls, rv, rp, rs):
        head = self.head
        region0 = head.region
        before = [e.mode.label for e in head.eyes]
        for m, draw in zip(self.models, ((lv, lp, ls), (rv, rp, rs)), strict=True):
            m.draw(*draw)
        n_head = len(self.head_log)
        state = _state()
        head.step(self.tick, self.tick * TS, [state, state], [OBS[lv], OBS[rv]])
        news = [m.check(self.tick, external={"cued"}, held_landings=True) for m in self.models]
        after = [e.mode.label for e in head.eyes]
        changes = self.head_log[n_head:]
        # the coordination region: the reference model's rule
        if region0 is Region.INDEPENDENT and all(a == PURSUIT for a in after):
            assert head.region is Region.SYNCHRONOUS
        elif region0 is Region.SYNCHRONOUS and all(a == SCAN for a in after):
            assert head.region is Region.INDEPENDENT
        else:
            assert head.region is region0
        # never in the middle of a saccade (a saccade that ended this tick has ended)
        if changes:
            assert SACCADE not in after, (before, after, changes)
        if region0 is Region.SYNCHRONOUS and head.region is Region.SYNCHRONOUS:
            onsets = [any(t.target == SACCADE for t in new) for new in news]
            # landings (a saccade refused at onset, `unreachable`, is no landing)
            exits = [any(t.cause in LANDINGS for t in new) for new in news]
            # each eye's mode once every eye has taken its own transitions of the tick (the
            # coordinator joins the eyes then, and then releases the landings it held): before
            # any cue or landing
            own = []
            for j, new in enumerate(news):
                mode = before[j]
                for t in new:
                    if t.cause == "cued" or t.cause in LANDINGS:
                        break
                    mode = t.target
                own.append(mode)
            for i, j in ((0, 1), (1, 0)):
                # a saccade onset pulls in the other eye if it pursues or reacquires
                if onsets[i] and own[j] in (PURSUIT, REACQUIRE):
                    assert onsets[j], (news, before)
                # an eye leaves a saccade only with every other eye that is in one
                if exits[i] and before[j] == SACCADE and after[j] == SACCADE:
                    raise AssertionError(f"landings apart: {news}")
        self.tick += 1

    @invariant()
    def chart_agrees(self):
        if hasattr(self, "head"):
            modes = self.head.chart.modes()  # exactly one mode per eye, or it raises
            assert {k: v.label for k, v in modes.items()} == {
                e.name: e.mode.label for e in self.head.eyes
            }
            assert self.head.chart.region() is self.head.region


TestEyeChart = EyeChartMachine.TestCase
TestEyeChart.settings = PROFILE
TestHeadChart = HeadChartMachine.TestCase
TestHeadChart.settings = PROFILE


def test_reference_model_is_the_charts():
    """The reference table and the chart's own agree (the model is not read from it)."""
    from oculomotor.automaton.chart import EyeChart, head_chart

    table = {
        (src.label, ev.value): tgt.label
        for src, row in EyeChart.guard_table().items()
        for ev, tgt in row
    }
    assert table == REFERENCE
    H = head_chart(("left", "right"))
    for eye in ("left", "right"):
        assert H.eye_table(eye) == EyeChart.guard_table()
    assert math.isfinite(TS)
