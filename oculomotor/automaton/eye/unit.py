"""What the eye knows of its own unit: the modelled dynamics, the commands still on their way,
and how long a command takes to act (measured, not assumed).

A real pan-tilt unit acts on a command a frame or two after it is given (the serial line, the
controller's own cycle), which no plant file states and which a pursuit loop tuned without it
does not survive (a 10 deg sinusoid at 0.45 Hz is lost with one frame). :class:`UnitPredictor`
measures the delay online: every frame it compares the rates the unit reports with what the
modelled axes (:class:`~oculomotor.models.plant.AxisSim`) would have reached under each
candidate delay ``0..MAX_DELAY_FRAMES`` from the last state and the commands given, and keeps
the candidate with the least recent squared error (forgetting factor :data:`FORGET`); it moves
to another only when that one explains the rates clearly better than the current one and than
no model at all (its error below :data:`SWITCH_RATIO` of the current one's and of the rates'
own recent changes), and the current one is visibly wrong (:data:`NOISE_FLOOR`). A candidate is
judged on commands actually given only (not on the frames before the first), so a unit that
does not move at all is not taken for a slow one. With a delay ``d`` the eye acts on the
state its new command will meet, the reported state carried ``d`` frames on through the
commands still pending (a Smith predictor), and its tracker predicts the target as far ahead.

A unit that is its model (every simulated run without ``[actuator]``) has a zero error at
delay 0 on every frame; the predictor then does nothing at all, and such runs are unchanged.
"""

from __future__ import annotations

from collections import deque

from oculomotor.automaton.eye.records import AxisState, EyeState
from oculomotor.models.plant import AxisPlant, AxisSim
from oculomotor.values import AxisKind

MAX_DELAY_FRAMES = 3
# Recent errors weigh most: a factor 0.95 per frame forgets half in ~14 frames (0.45 s at 30 Hz).
FORGET = 0.95
# Another delay is taken only if its recent squared error is below this fraction of the
# current one's, and the current one's above the floor (rad^2/s^2, ~0.03 deg/s rms): rates that
# the model explains to within a unit's quantisation are not evidence of a delay.
SWITCH_RATIO = 0.25
NOISE_FLOOR = 3e-7


class UnitPredictor:
    """The modelled unit of one eye, its pending commands and its measured command delay
    (see the module). ``axes``: the modelled pan and tilt axes; ``period_s``: the frame."""

    __slots__ = ("delay", "errors", "history", "holds", "prev", "signal", "sims")

    def __init__(self, axes: tuple[AxisPlant, AxisPlant], period_s: float):
        self.sims = (AxisSim(axes[0], period_s), AxisSim(axes[1], period_s))
        self.holds = tuple(a.kind is AxisKind.VELOCITY_SERVO for a in axes)
        self.history: deque[tuple[float, float]] = deque(maxlen=MAX_DELAY_FRAMES + 1)
        self.errors = [0.0] * (MAX_DELAY_FRAMES + 1)
        self.prev: EyeState | None = None
        self.signal = 0.0  # the rates' recent squared changes: what no model at all misses
        self.delay = 0

    def _command(self, back: int, state: EyeState) -> tuple[float, float]:
        """The command given ``back`` frames before the last one, or what the unit does
        before any command reached it (a servo holds its rate, an integrator coasts)."""
        h = self.history
        if back < len(h):
            return h[-1 - back]
        return (
            state[0][1] if self.holds[0] else 0.0,
            state[1][1] if self.holds[1] else 0.0,
        )

    def _error(self, prev: EyeState, now: EyeState, u: tuple[float, float]) -> float:
        pan, tilt = self.sims
        r0 = pan.step(prev[0][0], prev[0][1], u[0])[1]
        r1 = tilt.step(prev[1][0], prev[1][1], u[1])[1]
        return (0.0 + (now[0][1] - r0) ** 2) + (now[1][1] - r1) ** 2

    def observe(self, state: EyeState) -> EyeState:
        """Take in the state the unit reports now; the state the next command will meet."""
        prev = self.prev
        self.prev = state
        h = self.history
        if prev is not None and h:
            errs = self.errors
            e0 = self._error(prev, state, h[-1])  # _command(0, prev): the last one given
            # every candidate judged on the same frames, each explained by commands given
            if (e0 > 0.0 or self.delay) and len(self.history) > MAX_DELAY_FRAMES:
                for d in range(len(errs)):
                    e = e0 if d == 0 else self._error(prev, state, self._command(d, prev))
                    errs[d] = FORGET * errs[d] + e
                change = (state[0][1] - prev[0][1]) ** 2 + (state[1][1] - prev[1][1]) ** 2
                self.signal = FORGET * self.signal + change
                best = min(range(len(errs)), key=errs.__getitem__)
                cur = errs[self.delay]
                bar = SWITCH_RATIO * min(cur, self.signal)
                if best != self.delay and cur > NOISE_FLOOR and errs[best] < bar:
                    self.delay = best
        return self.ahead(state) if self.delay else state

    def ahead(self, state: EyeState) -> EyeState:
        """``state`` carried over the commands still pending (the measured delay)."""
        d = self.delay
        if d == 0:
            return state
        (pa, pr), (ta, tr) = state
        for back in range(d - 1, -1, -1):
            u = self._command(back, state)
            pa, pr, _ = self.sims[0].step(pa, pr, u[0])
            ta, tr, _ = self.sims[1].step(ta, tr, u[1])
        return EyeState(AxisState(pa, pr), AxisState(ta, tr))

    def push(self, u_pan: float, u_tilt: float) -> None:
        """The command given this frame."""
        self.history.append((u_pan, u_tilt))
