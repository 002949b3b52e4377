"""An eye's memory: plain records, one per concern, that the guards and actions read and write.

Nothing here computes: :mod:`~oculomotor.automaton.eye.tracker` keeps the track,
:mod:`~oculomotor.automaton.eye.guards` and :mod:`~oculomotor.automaton.eye.actions` decide and
act on these records, :mod:`~oculomotor.automaton.eye.engine` runs a frame over them. The
records are mutable on purpose (an eye steps 30 times a second per simulated second, and a new
record per change would cost more than the step itself); each field says what it means.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from oculomotor.automaton.chart import Mode, Transition
from oculomotor.automaton.eye.records import EyeHooks, EyeState, Observation
from oculomotor.automaton.eye.unit import UnitPredictor
from oculomotor.models.estimator import KalmanState


@dataclass(slots=True)
class TrackMemory:
    """The target track: one Kalman state ``[angle, rate, accel]`` per axis (pan, tilt), unit
    frame, now; None on both axes when the eye has no track.

    With a camera's latency the filter runs at the capture time of the last image
    (``lagged``) and ``kf`` is its prediction to now; without latency the two are one.
    ``candidate``: a measurement the gate refused (an outlier, or the first frame of a jump:
    a second one near it is a jump); ``refused``: measurements refused in a row.
    """

    kf: list[KalmanState | None] = field(default_factory=lambda: [None, None])
    lagged: list[KalmanState | None] = field(default_factory=lambda: [None, None])
    candidate: tuple[float, float] | None = None
    refused: int = 0


@dataclass(slots=True)
class SaccadeMemory:
    """The ballistic prediction and the saccade's clock.

    ``pred``: the predicted target ``(angle, rate)`` per axis; ``vbar``: the target model's
    input per axis the prediction and the saccade law use; ``accel_ticks``: frames the
    saccade still holds the acceleration estimate; ``ticks``: frames since the onset;
    ``planned``: frames to landing planned at the onset (-1 before the first plan);
    ``count``: saccades started in the run; ``landed``: per axis, whether it has reached its
    landing set in this saccade (pursuit on the prediction holds it there since); ``due``:
    per axis, whether the last frame's input was to land it on this frame (horizon 1).
    """

    pred: list[tuple[float, float]] = field(default_factory=lambda: [(0.0, 0.0), (0.0, 0.0)])
    vbar: list[float] = field(default_factory=lambda: [0.0, 0.0])
    accel_ticks: int = 0
    ticks: int = 0
    planned: int = 0
    count: int = 0
    landed: list[bool] = field(default_factory=lambda: [False, False])
    due: list[bool] = field(default_factory=lambda: [False, False])


@dataclass(slots=True)
class PursuitMemory:
    """``coasted``: frames of pursuit on the prediction alone (no image)."""

    coasted: int = 0


@dataclass(slots=True)
class ReacquireMemory:
    """``ticks``: frames of this reacquire; ``seen``: how many of them showed the target
    (``seen_tick``: the last one counted, so a frame counts once); ``found_at``: where the
    target was found (unit-frame angles), kept for the pursuit it starts."""

    ticks: int = 0
    seen: int = 0
    seen_tick: int = -1
    found_at: tuple[float, float] | None = None


@dataclass(slots=True)
class ScanMemory:
    """``goal``: the fixation being moved to or dwelt on (unit frame); ``landed``: the move
    there is done (the eye dwells and takes images in); ``dwell_ticks``: frames dwelt;
    ``fix_index``: the policy's fixation count; ``handovers``: the coordinator's look-ats,
    ``(tick, goal, numbers)``."""

    goal: tuple[float, float] = (0.0, 0.0)
    landed: bool = False
    dwell_ticks: int = 0
    fix_index: int = 0
    handovers: list[tuple[int, tuple[float, float], dict]] = field(default_factory=list)


@dataclass(slots=True)
class FrameMemory:
    """The frame under way, between :meth:`Eye.update` and :meth:`Eye.act`.

    ``real``: the unit's state as it reports it now; ``state``: the state the frame's
    command will meet (``real`` carried over the unit's measured command delay, see
    :mod:`~oculomotor.automaton.eye.unit`), which guards and laws see;
    ``capture``: the unit's state when the frame's image was taken (the camera's latency
    ago; None before that much history); ``pending``: a lazy source's observation, taken in
    (called) only if the eye uses the frame; ``taken``: the observation taken in;
    ``estimated``: the frame has gone into the estimate; ``hooks``: the coordinator's, for
    this frame; ``transitions``: this frame's; ``last_tick``: the tick of the frame before
    (-1 before the first).
    """

    tick: int = 0
    last_tick: int = -1
    time_s: float = 0.0
    state: EyeState | None = None
    real: EyeState | None = None
    capture: EyeState | None = None
    obs: Observation | None = None
    pending: Callable[[], Observation | None] | None = None
    taken: Observation | None = None
    estimated: bool = False
    microsteps: int = 0
    hooks: EyeHooks | None = None
    open: bool = False
    cause: str = ""
    cause_numbers: dict[str, object] = field(default_factory=dict)
    transitions: list[Transition] = field(default_factory=list)


@dataclass(slots=True)
class EyeMemory:
    """Everything an eye remembers between frames, and the frame under way."""

    mode: Mode
    track: TrackMemory = field(default_factory=TrackMemory)
    saccade: SaccadeMemory = field(default_factory=SaccadeMemory)
    pursuit: PursuitMemory = field(default_factory=PursuitMemory)
    reacquire: ReacquireMemory = field(default_factory=ReacquireMemory)
    scan: ScanMemory = field(default_factory=ScanMemory)
    frame: FrameMemory = field(default_factory=FrameMemory)
    unit: UnitPredictor | None = None
    frames_processed: dict[str, int] = field(default_factory=lambda: {m.label: 0 for m in Mode})
