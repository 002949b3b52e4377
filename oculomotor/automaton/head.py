"""The head coordinator: two (or more) eyes in parallel with the coordination region
``independent`` / ``synchronous`` (docs/design.md, section 6;
:func:`~oculomotor.automaton.chart.head_chart` states the topology).

Per frame (:meth:`HeadCoordinator.step`): every eye's :meth:`~oculomotor.automaton.eye.Eye.update`
(measurement, estimate, its own guards, asking the coordinator through the
:class:`~oculomotor.automaton.eye.EyeHooks` it is handed), then the coordinator, then every
eye's :meth:`~oculomotor.automaton.eye.Eye.finish`. The coordinator:

- *independent*: each eye scans with the head's scan policy and saccades on its own timing
  (a yoked policy keeps the eyes' fixations in step). While one eye pursues the target and
  another scans, the scanning eye is sent to it (:meth:`~oculomotor.automaton.eye.Eye.look_at`:
  a scan move to where the tracking eye's line of sight puts the target, at the last
  binocular range or ``handover_range_m``), re-aimed every ``handover_retry_s`` while it moves;
  on its fixation the eye detects the target itself.
- *independent -> synchronous* (``both_tracking``) when every eye pursues the target.
- *synchronous*: saccades are joint. When any eye starts one (its pursuit failed, or it saw
  the target elsewhere on reacquiring), every other eye that pursues or reacquires starts one
  on the same tick (event ``cued``); no eye leaves a saccade until every eye in one may, so
  they land on the same tick: the common horizon is the larger of the eyes' minimum
  horizons, the faster eye waiting on its landing set (blind, on its prediction). An eye
  that lost the target scans and is sent back to it as above.
- *synchronous -> independent* (``both_lost``) when no eye has the target (all scan).

The region changes only when no eye is in a saccade (``both_tracking`` needs every eye in
pursuit, ``both_lost`` every eye scanning). Coordination changes reach the listeners as
:class:`~oculomotor.automaton.chart.Transition` records with ``eye = "head"``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from oculomotor.automaton.chart import Event, HeadEvent, Mode, Region, Transition, head_chart
from oculomotor.automaton.config import CoordinationTuning
from oculomotor.automaton.eye import Eye, EyeState, EyeStep, Observation
from oculomotor.errors import ConfigError, SimulationError
from oculomotor.models.geometry import Ray, gaze, point_at_range, triangulate, unit_angles
from oculomotor.models.head import Mount

# Frames of estimates kept before the range is triangulated anyway (bounds the memory).
RANGE_PENDING = 256

HEAD = "head"  # the ``eye`` of the coordinator's transition records


def report_frames(
    eyes: Sequence[Eye],
    time_s: float,
    states: Sequence[EyeState],
    records: Sequence[EyeStep],
    taken_so_far: dict[str, int],
) -> None:
    """Tell a scan policy that learns from frames (one with ``see``: the belief scan) each
    eye's frame: its pose when the image was taken, whether the eye took the frame in (not in
    a saccade or a scan move: its count of frames taken in moved; ``taken_so_far`` keeps the
    counts between frames) and what it saw. Other policies are not asked."""
    for eye, state, rec in zip(eyes, states, records, strict=True):
        see = getattr(eye.scan, "see", None)
        if see is None:
            continue
        count = sum(eye.frames_processed.values())
        taken = count != taken_so_far.get(eye.name, 0)
        taken_so_far[eye.name] = count
        capture = eye.memory.frame.capture
        see(time_s, state if capture is None else capture, taken, rec.observation)


class HeadCoordinator:
    """Steps a head's eyes frame by frame and coordinates them (see the module)."""

    def __init__(
        self,
        eyes: Sequence[Eye],
        mounts: Sequence[Mount],
        tuning: CoordinationTuning = CoordinationTuning(),
        *,
        yoked: bool = False,
        mirror_chart: bool = False,
    ):
        self.eyes = tuple(eyes)
        self.mounts = tuple(mounts)
        if len(self.eyes) != len(self.mounts):
            raise ConfigError(
                f"expected one mount per eye, got {len(self.mounts)} for {len(self.eyes)}",
                key="mounts",
            )
        self.tuning = tuning
        self.yoked = yoked
        self.region = Region.INDEPENDENT
        self.chart_class = head_chart(tuple(e.name for e in self.eyes))
        table = self.chart_class.coordination_table()
        # indexed by the region (an int: a dict keyed by an enum hashes it in Python)
        self._guards = tuple(
            tuple((ev, getattr(self, f"_guard_{ev.value}"), tgt) for ev, tgt in table[region])
            if region in table
            else ()
            for region in sorted(Region)
        )
        # mirror_chart: every eye and coordination transition is also sent to an instance of
        # the head chart, which refuses any the chart does not have (tests, LIBRARY engine)
        self.chart = self.chart_class() if mirror_chart else None
        if self.chart is not None:
            self.chart.set_configuration({e.name: e.mode for e in self.eyes}, self.region)
        self._listeners: list[Callable[[Transition], None]] = []
        self._tick = 0
        self._time = 0.0
        self._ready: dict[str, tuple[Event, dict]] = {}
        self._started: list[str] = []
        self._retry_at: dict[str, int] = {}
        self._waiting: set[str] = set()
        self._released: set[str] = set()
        # the last binocular range (both eyes pursuing), triangulated when asked for: the
        # estimates of each frame since are kept (see range_m)
        self._range_m: float | None = None
        self._range_pending: list[tuple[Any, Any]] = []
        self._index = {e.name: i for i, e in enumerate(self.eyes)}
        # read every frame: each eye's memory (its mode) and the hand-over's retry period
        self._memories = tuple(e.memory for e in self.eyes)
        self._retry_every = tuple(
            max(1, round(tuning.handover_retry_s / e.period_s)) for e in self.eyes
        )
        self._frames_taken: dict[str, int] = {}  # frames each eye had taken in (see policies)
        for eye in self.eyes:
            eye.subscribe(self._on_eye)

    # ------------------------------------------------------------------ public API
    def subscribe(self, listener: Callable[[Transition], None]) -> None:
        """Call ``listener`` with every coordination transition (``eye = "head"``)."""
        self._listeners.append(listener)

    def step(
        self,
        tick: int,
        time_s: float,
        states: Sequence[EyeState],
        observations: Sequence[Observation | Callable[[], Observation | None] | None],
    ) -> list[EyeStep]:
        """One frame of every eye (in the head's order): their records (each with its
        command)."""
        self._tick, self._time = tick, time_s
        # a landing the coordinator holds stays ready until the release, even if the held
        # eye's own landing test no longer holds on a later frame (it keeps moving while it
        # waits): otherwise two eyes that land a frame apart could take turns being ready and
        # never be ready together
        ready = self._ready
        if ready:
            for eye in self.eyes:
                if eye.mode is not Mode.SACCADE:
                    ready.pop(eye.name, None)
        self._started.clear()
        for eye, state, obs in zip(self.eyes, states, observations, strict=True):
            eye.update(tick, time_s, state, obs, hooks=self)
        if self.tuning.enabled:
            if self.region is Region.SYNCHRONOUS:
                self._join_onsets()
                self._join_exits()
            self._coordinate(states)
        records = [eye.finish(state) for eye, state in zip(self.eyes, states, strict=True)]
        report_frames(self.eyes, time_s, states, records, self._frames_taken)
        return records

    # ------------------------------------------------------------------ eye hooks (EyeHooks)
    def _on_eye(self, tr: Transition) -> None:
        if tr.target == Mode.SACCADE.label:
            self._started.append(tr.eye)
        if self.chart is not None:
            self.chart.send(self.chart.eye_event(tr.eye, Event(tr.cause)))

    def hold_exit(self, eye: str, event: Event, numbers: dict) -> bool:
        """Synchronous: an eye's saccade ends only when every eye in one may end theirs
        (:meth:`_join_exits` releases them together); its landing is kept ready until then."""
        if self.region is not Region.SYNCHRONOUS or not self.tuning.enabled:
            return False
        if eye not in self._ready or event is Event.SACCADE_TIMEOUT:
            self._ready[eye] = (event, numbers)
        return True

    def leave_fixation(self, eye: str) -> bool:
        """Yoked scanning: an eye moves on from a fixation once every scanning eye has
        dwelt on its own (the last to finish releases the others, which follow next frame).
        Unyoked eyes move on when their own dwell ends."""
        if not self.yoked:
            return True
        if eye in self._released:
            self._released.discard(eye)
            return True
        scanning = [e for e in self.eyes if e.mode is Mode.SCAN]
        if self.region is Region.SYNCHRONOUS or len(scanning) < len(self.eyes):
            return True
        self._waiting.add(eye)
        if all(e.name in self._waiting for e in scanning):
            self._released |= self._waiting - {eye}
            self._waiting.clear()
            return True
        return False

    # ------------------------------------------------------------------ synchronous
    def _join_onsets(self) -> None:
        """Every eye that pursues or reacquires starts a saccade on the tick another did."""
        if not self._started:
            return
        first = self._started[0]
        for eye in self.eyes:
            if eye.mode in (Mode.SMOOTH_PURSUIT, Mode.REACQUIRE):
                eye.cue(None, joins=first)  # and its guards run again on this frame

    def _join_exits(self) -> None:
        in_saccade = [e for e in self.eyes if e.mode is Mode.SACCADE]
        if not in_saccade:
            return
        ready = self._ready
        timed_out = any(ev is Event.SACCADE_TIMEOUT for ev, _ in ready.values())
        if not timed_out and not all(e.name in ready for e in in_saccade):
            return
        for eye in in_saccade:
            event, numbers = ready.pop(eye.name, (Event.SACCADE_TIMEOUT, {}))
            eye.release(event, **numbers, together=len(in_saccade))

    # ------------------------------------------------------------------ regions, hand-over
    def _coordinate(self, states: Sequence[EyeState]) -> None:
        if len(self.eyes) < 2:
            return
        for event, guard, target in self._guards[self.region]:
            numbers = guard()
            if numbers is not None:
                self._change(event, target, numbers)
                break
        if self.region is Region.SYNCHRONOUS:
            self._update_range(states)
        self._hand_over(states)

    def _all_in(self, mode: Mode) -> bool:
        # a loop, not all() over a generator: asked on every frame
        for m in self._memories:  # noqa: SIM110
            if m.mode is not mode:
                return False
        return True

    def _guard_both_tracking(self) -> dict | None:
        if self._all_in(Mode.SMOOTH_PURSUIT):
            return {"eyes": len(self.eyes)}
        return None

    def _guard_both_lost(self) -> dict | None:
        if self._all_in(Mode.SCAN):
            return {"eyes": len(self.eyes)}
        return None

    def _change(self, event: HeadEvent, target: Region, numbers: dict[str, Any]) -> None:
        if any(e.mode is Mode.SACCADE for e in self.eyes):
            raise SimulationError(
                f"head: '{event.value}' in the middle of a saccade at tick {self._tick}"
            )
        source, self.region = self.region, target
        if self.chart is not None:
            self.chart.send(event.value)
        record = Transition(
            self._tick, self._time, HEAD, source.label, target.label, event.value, numbers
        )
        for listener in self._listeners:
            listener(record)

    def _ray(self, i: int, state: EyeState) -> Ray | None:
        """Eye ``i``'s line of sight to the target it estimates (head frame)."""
        est = self.eyes[i].target_estimate()
        return None if est is None else self._ray_of(i, est)

    def _ray_of(self, i: int, est: Any) -> Ray:
        """Eye ``i``'s line of sight along its estimate ``est`` (pan, tilt) (head frame)."""
        mount = self.mounts[i]
        return Ray(mount.position_m, gaze(mount, est[0].angle_rad, est[1].angle_rad))

    def _ray_of_track(self, i: int, kf: Any) -> Ray:
        """Eye ``i``'s line of sight along its track's filter states ``kf`` (pan, tilt)."""
        mount = self.mounts[i]
        return Ray(mount.position_m, gaze(mount, kf[0].angle, kf[1].angle))

    def _update_range(self, states: Sequence[EyeState]) -> None:
        """Keep the first two eyes' estimates of a frame on which both pursue (their range
        is triangulated only when :attr:`range_m` is read, which a hand-over alone does)."""
        m0, m1 = self._memories[0], self._memories[1]
        if m0.mode is not Mode.SMOOTH_PURSUIT or m1.mode is not Mode.SMOOTH_PURSUIT:
            return
        # each eye's (pan, tilt) filter states (immutable; the track's list is not: it may be
        # updated in place), read in range_m
        a0, a1 = m0.track.kf
        b0, b1 = m1.track.kf
        if a0 is None or a1 is None or b0 is None or b1 is None:
            return
        pending = self._range_pending
        pending.append(((a0, a1), (b0, b1)))
        if len(pending) >= RANGE_PENDING:
            _ = self.range_m

    @property
    def range_m(self) -> float | None:
        """The binocular range of the last frame on which both eyes pursued and their lines
        of sight triangulate (None: none yet), as if triangulated on every such frame."""
        pending = self._range_pending
        if pending:
            for a, b in reversed(pending):  # the latest that triangulates
                tri = triangulate(self._ray_of_track(0, a), self._ray_of_track(1, b))
                if tri is not None:
                    self._range_m = tri.range_m
                    break
            pending.clear()
        return self._range_m

    def _target_for(self, j: int, i: int, states: Sequence[EyeState]) -> tuple[float, float] | None:
        """Where eye ``j`` should look to see the target eye ``i`` tracks (unit frame of
        ``j``): along ``i``'s line of sight, at the last binocular range (else the tuning's)."""
        ray = self._ray(i, states[i])
        if ray is None:
            return None
        r = self.range_m if self.range_m is not None else self.tuning.handover_range_m
        return unit_angles(self.mounts[j], point_at_range(ray, r))

    def _hand_over(self, states: Sequence[EyeState]) -> None:
        memories = self._memories
        i = next((k for k, m in enumerate(memories) if m.mode is Mode.SMOOTH_PURSUIT), -1)
        if i < 0:
            return
        every = self._retry_every[i]
        for j, eye in enumerate(self.eyes):
            if memories[j].mode is not Mode.SCAN or self._retry_at.get(eye.name, -1) > self._tick:
                continue
            self._retry_at[eye.name] = self._tick + every
            goal = self._target_for(j, i, states)
            pose = None if goal is None else eye.view_pose(goal)
            if pose is not None:
                eye.look_at(pose, handover_from=self.eyes[i].name)
