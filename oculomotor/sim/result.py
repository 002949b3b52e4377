"""Run results as records of arrays, plus the transition list."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oculomotor.automaton.chart import Mode, Transition
from oculomotor.automaton.head import HEAD as COORDINATOR  # the coordinator's transitions
from oculomotor.errors import ConfigError

# The float arrays of an EyeTrace, in order (the trace sink's columns follow it).
FLOAT_FIELDS = (
    "pan",
    "tilt",
    "pan_rate",
    "tilt_rate",
    "target_pan",
    "target_tilt",
    "err_pan",
    "err_tilt",
    "u_pan",
    "u_tilt",
)


# The transition causes that mean the target is lost (the eye goes back to scanning).
LOST_CAUSES = frozenset(("not_found", "unreachable"))
# The cause of a saccade refused at onset (saccade -> scan on its first tick).
REFUSED_CAUSE = "unreachable"


@dataclass
class EyeTrace:
    """Per-tick arrays of one eye, all of shape (n_ticks,), radians and rad/s.

    ``err_*`` are the true global tracking errors (target angle minus camera angle) to the
    primary target; ``mode`` holds :class:`Mode` values; ``horizon_*`` the saccade's frames left
    to landing per axis (0 landed, -1 outside saccades).
    """

    pan: np.ndarray
    tilt: np.ndarray
    pan_rate: np.ndarray
    tilt_rate: np.ndarray
    target_pan: np.ndarray
    target_tilt: np.ndarray
    err_pan: np.ndarray
    err_tilt: np.ndarray
    u_pan: np.ndarray
    u_tilt: np.ndarray
    mode: np.ndarray
    visible: np.ndarray
    horizon_pan: np.ndarray
    horizon_tilt: np.ndarray

    @classmethod
    def empty(cls, n: int) -> EyeTrace:
        f = {k: np.zeros(n) for k in FLOAT_FIELDS}
        return cls(
            **f,
            mode=np.zeros(n, dtype=np.int8),
            visible=np.zeros(n, dtype=bool),
            horizon_pan=np.full(n, -1, dtype=np.int16),
            horizon_tilt=np.full(n, -1, dtype=np.int16),
        )

    def arrays(self) -> dict[str, np.ndarray]:
        return dict(self.__dict__)


@dataclass
class SimResult:
    scenario: str
    period_s: float
    window_rad: float
    t: np.ndarray
    eyes: dict[str, EyeTrace]
    transitions: list[Transition] = field(default_factory=list)
    wall_time_s: float = 0.0
    # the head coordinator's region per tick (Region values; -1 throughout without one)
    coordination: np.ndarray | None = None
    # binocular range: the ticks on which both eyes fixate the target (both in smooth pursuit,
    # both seeing it), the triangulated range and the true one (head centre, metres)
    range_ticks: np.ndarray | None = None
    range_estimate_m: np.ndarray | None = None
    range_truth_m: np.ndarray | None = None
    # frames each eye took in, per mode (a rendered source renders and searches exactly
    # these; none in a saccade)
    frames_processed: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def sim_time_s(self) -> float:
        return float(len(self.t) * self.period_s)

    def _trace(self, eye: str, *, head: bool = False) -> EyeTrace | None:
        """``eye``'s trace (None for the coordinator's name, ``"head"``, where ``head`` lets
        it be asked), or a ConfigError naming the argument and the eyes there are."""
        if isinstance(eye, str) and eye in self.eyes:
            return self.eyes[eye]
        if head and eye == COORDINATOR:
            return None
        known = [*self.eyes, COORDINATOR] if head else list(self.eyes)
        raise ConfigError(f"expected one of the run's eyes {known}, got {eye!r}", key="eye")

    def transitions_of(self, eye: str) -> list[Transition]:
        """``eye``'s transitions (``"head"``: the coordinator's)."""
        self._trace(eye, head=True)
        return [tr for tr in self.transitions if tr.eye == eye]

    def saccades(self, eye: str) -> list[Transition]:
        """Transitions into the saccade mode that the eye made (tracking saccades; scan moves
        are not counted, nor saccades refused at onset: :meth:`refused_saccades`)."""
        made, _ = self._saccades(eye)
        return made

    def refused_saccades(self, eye: str) -> list[Transition]:
        """Transitions into the saccade mode left on the same tick as ``unreachable`` (no
        landing possible, known at onset): the eye never moved ballistically, 0 s spent, so
        they are counted apart from :meth:`saccades`."""
        _, refused = self._saccades(eye)
        return refused

    def _saccades(self, eye: str) -> tuple[list[Transition], list[Transition]]:
        trs = self.transitions_of(eye)
        made, refused = [], []
        for i, tr in enumerate(trs):
            if tr.target != Mode.SACCADE.label:
                continue
            nxt = trs[i + 1] if i + 1 < len(trs) else None
            if nxt is not None and nxt.cause == REFUSED_CAUSE and nxt.tick == tr.tick:
                refused.append(tr)
            else:
                made.append(tr)
        return made, refused

    def lost(self, eye: str) -> bool:
        """Whether ``eye`` lost its target: not found after a saccade, or a saccade refused
        at onset because no landing was possible."""
        return any(tr.cause in LOST_CAUSES for tr in self.transitions_of(eye))

    def in_window_fraction(self, eye: str) -> float:
        tr = self._eye(eye)
        inside = (np.abs(tr.err_pan) <= self.window_rad) & (np.abs(tr.err_tilt) <= self.window_rad)
        return float(np.mean(inside))

    def time_in_mode_s(self, eye: str) -> dict[str, float]:
        modes = self._eye(eye).mode
        return {m.label: float(np.sum(modes == m.value) * self.period_s) for m in Mode}

    def final_mode(self, eye: str) -> str:
        return Mode(int(self._eye(eye).mode[-1])).label

    def _eye(self, eye: str) -> EyeTrace:
        tr = self._trace(eye)
        assert tr is not None  # only the coordinator's name has no trace
        return tr

    # ------------------------------------------------------------ as a table
    def to_arrow(self, metadata: dict[str, Any] | None = None) -> Any:
        """The run as a pyarrow Table, one row per eye and tick, the columns (and units) of
        ``oculomotor run --trace`` (:mod:`oculomotor.sim.frames`); ``metadata``
        (:func:`oculomotor.sim.frames.metadata_of` of the scenario) in its schema."""
        from oculomotor.sim.frames import result_table

        return result_table(self, metadata)

    def to_pandas(self, metadata: dict[str, Any] | None = None) -> Any:
        """:meth:`to_arrow` as a pandas DataFrame (``attrs``: the metadata); needs pandas
        (the ``[test]`` extra has it)."""
        try:
            import pandas  # noqa: F401
        except ImportError as exc:
            raise ImportError("to_pandas needs pandas: pip install pandas") from exc
        frame = self.to_arrow(metadata).to_pandas()
        frame.attrs = dict(metadata or {})
        return frame

    def to_polars(self, metadata: dict[str, Any] | None = None) -> Any:
        """:meth:`to_arrow` as a polars DataFrame; needs polars."""
        try:
            import polars
        except ImportError as exc:
            raise ImportError("to_polars needs polars: pip install polars") from exc
        return polars.from_arrow(self.to_arrow(metadata))
