"""The eye statechart: modes and discrete transitions (python-statemachine ``StateChart``).

The chart is the one statement of the topology: which events leave which mode, in which order
their guards are tried (:meth:`EyeChart.guard_table`, read from the chart's own transitions).
The eye owns the guard *predicates* (one per event, checked against this table when the eye is
built) and sends an event only when a guard fires: one ``send`` costs ~0.1 ms, an event per
tick would dominate a fast simulation. Every transition reaches the listener passed in.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from statemachine import State, StateChart


class Mode(enum.IntEnum):
    SCAN = 0
    SMOOTH_PURSUIT = 1
    SACCADE = 2
    REACQUIRE = 3

    @property
    def label(self) -> str:
        return self.name.lower()


class Event(enum.Enum):
    DETECTED_TRACK = "detected_track"  # scan -> smooth_pursuit (pursuit feasible)
    DETECTED_FAR = "detected_far"  # scan -> saccade toward the target
    PURSUIT_FAILED = "pursuit_failed"  # smooth_pursuit -> saccade
    LANDED = "landed"  # saccade -> reacquire (predicted state in T_set)
    UNREACHABLE = "unreachable"  # saccade -> scan (no landing possible: known at onset)
    SACCADE_TIMEOUT = "saccade_timeout"  # saccade -> reacquire (not landed when planned)
    FOUND = "found"  # reacquire -> smooth_pursuit (seen, and pursuit feasible there)
    SEEN_FAR = "seen_far"  # reacquire -> saccade (seen elsewhere in the image: go to it)
    NOT_FOUND = "not_found"  # reacquire -> scan (expected area first)


@dataclass(frozen=True)
class Transition:
    """One recorded discrete transition."""

    tick: int
    time_s: float
    eye: str
    source: str
    target: str
    cause: str
    numbers: dict[str, Any] = field(default_factory=dict)


class EyeChart(StateChart):
    """scan -> (smooth_pursuit | saccade); smooth_pursuit -> saccade -> (reacquire | scan);
    reacquire -> (smooth_pursuit | saccade | scan)."""

    catch_errors_as_events = False  # a broken guard must raise, not read as false
    allow_event_without_transition = False

    scan = State(initial=True)
    smooth_pursuit = State()
    saccade = State()
    reacquire = State()

    detected_track = scan.to(smooth_pursuit)
    detected_far = scan.to(saccade)
    pursuit_failed = smooth_pursuit.to(saccade)
    landed = saccade.to(reacquire)
    unreachable = saccade.to(scan)
    saccade_timeout = saccade.to(reacquire)
    found = reacquire.to(smooth_pursuit)
    seen_far = reacquire.to(saccade)
    not_found = reacquire.to(scan)

    def __init__(self, on_change: Callable[[str, str, str], None], start: Mode = Mode.SCAN):
        self._on_change = on_change
        super().__init__(start_value=start.label)

    @classmethod
    def guard_table(cls) -> dict[Mode, tuple[tuple[Event, Mode], ...]]:
        """Per mode, its outgoing ``(event, target mode)`` in declaration order (the order
        their guards are tried), read from the chart's transitions."""
        return {
            Mode[state.id.upper()]: tuple(
                (Event(t.event), Mode[t.target.id.upper()]) for t in state.transitions
            )
            for state in cls.states
        }

    def on_transition(self, event: str, source: State, target: State) -> None:
        self._on_change(event, source.id, target.id)

    @property
    def mode(self) -> Mode:
        (value,) = tuple(self.configuration_values)
        return Mode[str(value).upper()]
