"""The eye statechart: modes and discrete transitions (python-statemachine ``StateChart``).

The chart is the one statement of the topology: which events leave which mode, in which order
their guards are tried (:meth:`EyeChart.guard_table`, read from the chart's own transitions).
The eye owns the guard *predicates* (one per event, checked against this table when the eye is
built) and sends an event only when a guard fires: one ``send`` costs ~0.1 ms, an event per
tick would dominate a fast simulation. Every transition reaches the listener passed in.
"""

from __future__ import annotations

import enum
import functools
import re
import types
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, cast

from statemachine import State, StateChart

from oculomotor.errors import ConfigError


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
    # scan | smooth_pursuit | reacquire -> saccade: sent by a head coordinator only (a hand-over
    # to the target another eye tracks, or joining a synchronous saccade); no guard fires it
    CUED = "cued"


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
    reacquire -> (smooth_pursuit | saccade | scan); ``cued`` (a coordinator's) -> saccade."""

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
    cued = scan.to(saccade) | smooth_pursuit.to(saccade) | reacquire.to(saccade)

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


class Region(enum.IntEnum):
    """The head coordinator's region (docs/design.md, section 6)."""

    INDEPENDENT = 0  # each eye scans and saccades on its own timing
    SYNCHRONOUS = 1  # both eyes on one target: saccades start and land together

    @property
    def label(self) -> str:
        return self.name.lower()


class HeadEvent(enum.Enum):
    BOTH_TRACKING = "both_tracking"  # independent -> synchronous: both eyes pursue the target
    BOTH_LOST = "both_lost"  # synchronous -> independent: neither eye has it (both scan)


def _ident(name: str) -> str:
    out = re.sub(r"\W", "_", name)
    return out if out and not out[0].isdigit() else f"eye_{out}"


RESERVED_NAMES = ("coordination", "head")  # the head chart's own states


def check_eye_names(names: Sequence[str]) -> tuple[str, ...]:
    """The chart state prefixes of eyes named ``names``, or the ConfigError (key
    ``head.eyes``) of names that do not stay distinct as chart state names (``a-b`` and
    ``a_b`` are one) or take one of :data:`RESERVED_NAMES`. The scenario checks its eyes
    with this when it is built, so ``oculomotor check`` refuses what a run would."""
    prefixes = tuple(_ident(n) for n in names)
    if len(set(prefixes)) != len(prefixes) or set(RESERVED_NAMES) & set(prefixes):
        raise ConfigError(
            f"expected eye names that stay distinct as chart state names (letters, digits and "
            f"_; not {' or '.join(map(repr, RESERVED_NAMES))}), got {list(names)}",
            key="head.eyes",
        )
    return prefixes


@functools.lru_cache(maxsize=32)
def head_chart(eyes: Sequence[str]) -> type[HeadChartBase]:
    """The head statechart for eyes named ``eyes``: one region per eye (the
    :class:`EyeChart` topology, states and events prefixed with the eye's name, which
    python-statemachine needs unique across the chart) in parallel with the coordination
    region ``independent`` / ``synchronous``. Built from :class:`EyeChart`'s own transitions,
    so the two charts cannot disagree; :meth:`HeadChart.eye_table` and
    :meth:`HeadChart.coordination_table` read the topology back."""
    names = tuple(eyes)
    prefixes = check_eye_names(names)
    table = EyeChart.guard_table()

    def eye_region(prefix: str) -> type:
        def body(ns: dict[str, Any]) -> None:
            states = {m: State(m.label, initial=m is Mode.SCAN) for m in Mode}
            for m, st in states.items():
                ns[f"{prefix}_{m.label}"] = st
            by_event: dict[Event, Any] = {}
            for mode, row in table.items():
                for ev, target in row:
                    t = states[mode].to(states[target])
                    by_event[ev] = t if ev not in by_event else by_event[ev] | t
            for ev, t in by_event.items():
                ns[f"{prefix}_{ev.value}"] = t

        return types.new_class(prefix, (State.Compound,), exec_body=body)

    def coordination(ns: dict[str, Any]) -> None:
        ind = State("independent", initial=True)
        syn = State("synchronous")
        ns["independent"], ns["synchronous"] = ind, syn
        ns[HeadEvent.BOTH_TRACKING.value] = ind.to(syn)
        ns[HeadEvent.BOTH_LOST.value] = syn.to(ind)

    def top(ns: dict[str, Any]) -> None:
        for prefix in prefixes:
            ns[prefix] = eye_region(prefix)
        ns["coordination"] = types.new_class(
            "coordination", (State.Compound,), exec_body=coordination
        )

    def chart(ns: dict[str, Any]) -> None:
        ns["catch_errors_as_events"] = False
        ns["allow_event_without_transition"] = False
        ns["eyes"] = names
        ns["prefixes"] = dict(zip(names, prefixes, strict=True))
        ns["head"] = types.new_class("head", (State.Parallel,), exec_body=top)

    return cast(
        type[HeadChartBase], types.new_class("HeadChart", (HeadChartBase,), exec_body=chart)
    )


class HeadChartBase(StateChart):
    """Base of the classes :func:`head_chart` makes (they add the states)."""

    eyes: ClassVar[tuple[str, ...]] = ()
    prefixes: ClassVar[dict[str, str]] = {}

    @classmethod
    def _region(cls, name: str) -> Any:
        (top,) = cls.states
        for region in top.states:
            if region.id == name:
                return region
        raise KeyError(name)

    @classmethod
    def eye_table(cls, eye: str) -> dict[Mode, tuple[tuple[Event, Mode], ...]]:
        """The eye region's ``(event, target)`` per mode, as :meth:`EyeChart.guard_table`."""
        prefix = cls.prefixes[eye]
        n = len(prefix) + 1
        return {
            Mode[state.id[n:].upper()]: tuple(
                (Event(t.event[n:]), Mode[t.target.id[n:].upper()]) for t in state.transitions
            )
            for state in cls._region(prefix).states
        }

    @classmethod
    def coordination_table(cls) -> dict[Region, tuple[tuple[HeadEvent, Region], ...]]:
        return {
            Region[state.id.upper()]: tuple(
                (HeadEvent(t.event), Region[t.target.id.upper()]) for t in state.transitions
            )
            for state in cls._region("coordination").states
        }

    def set_configuration(self, modes: dict[str, Mode], region: Region) -> None:
        """Put the chart in the given eye modes and region (e.g. eyes that start in pursuit)."""
        ids = {"head", "coordination", region.label}
        for eye, mode in modes.items():
            prefix = self.prefixes[eye]
            ids |= {prefix, f"{prefix}_{mode.label}"}
        self.current_state_value = ids

    def eye_event(self, eye: str, event: Event) -> str:
        return f"{self.prefixes[eye]}_{event.value}"

    def modes(self) -> dict[str, Mode]:
        """Each eye's mode in the chart's configuration (exactly one per eye, or an error)."""
        values = {str(v) for v in self.configuration_values}
        out = {}
        for eye, prefix in self.prefixes.items():
            mine = [v for v in values if v.startswith(prefix + "_")]
            modes = [Mode[v[len(prefix) + 1 :].upper()] for v in mine]
            if len(modes) != 1:
                raise AssertionError(f"eye {eye!r} is in {sorted(mine)}, not in one mode")
            out[eye] = modes[0]
        return out

    def region(self) -> Region:
        values = {str(v) for v in self.configuration_values}
        regions = [r for r in Region if r.label in values]
        if len(regions) != 1:
            raise AssertionError(f"the coordination region is {regions}, not one")
        return regions[0]
