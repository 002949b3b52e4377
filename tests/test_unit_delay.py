"""The eye measures its unit's command delay and acts on the state its command will meet
(:mod:`oculomotor.automaton.eye.unit`): against units simulated independently
(:class:`~oculomotor.sim.actuator.TrueUnit`), with the delays, commands and mismatches drawn."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import oculomotor
from oculomotor.automaton.chart import Mode
from oculomotor.automaton.eye import AxisState, Command, EyeState
from oculomotor.automaton.eye import unit as unit_mod
from oculomotor.automaton.eye.unit import MAX_DELAY_FRAMES, UnitPredictor
from oculomotor.scenario.model import ActuatorSpec
from oculomotor.sim.actuator import TrueUnit
from oculomotor.sim.parts import SimulatedUnit

ROOT = Path(__file__).resolve().parents[1]
SC = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.45hz.toml")
PLANT = SC.plant
TS = PLANT.camera.period_s
START = EyeState(AxisState(0.1, 0.2), AxisState(-0.05, -0.1))


@st.composite
def commands(draw):
    """Rate setpoints (rad/s) that keep changing, as a pursuing eye's do: a sinusoid of drawn
    amplitude and frequency per axis plus a random walk, 40-80 frames. They ask at most about
    3 rad/s^2, within even a 0.7-scaled unit's 3.7: a unit held at its acceleration bound lags
    its commands just as a late one does, and from its rates alone the two are one."""
    n = draw(st.integers(40, 80))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    t = np.arange(n) * TS
    out = []
    for _ in range(2):
        amp = draw(st.floats(0.1, 0.5))
        f = draw(st.floats(0.3, 0.9))
        walk = np.cumsum(rng.normal(0.0, draw(st.floats(0.0, 0.02)), n))
        out.append(amp * np.sin(2 * np.pi * f * t + rng.uniform(0, 6.3)) + walk)
    return list(zip(out[0].tolist(), out[1].tolist(), strict=True))


def _drive(unit, predictor: UnitPredictor, cmds) -> list[tuple[EyeState, EyeState]]:
    """Each frame: what the predictor says the next command will meet, and the state then."""
    seen = []
    for u_pan, u_tilt in cmds:
        state = unit.state()
        seen.append((state, predictor.observe(state)))
        predictor.push(u_pan, u_tilt)
        unit.apply(Command(Mode.SMOOTH_PURSUIT, u_pan, u_tilt, -1, -1))
    return seen


def _predictor() -> UnitPredictor:
    return UnitPredictor((PLANT.pan, PLANT.tilt), TS)


@settings(max_examples=25, deadline=None)
@given(cmds=commands())
def test_a_unit_that_is_its_model_is_never_taken_for_a_late_one(cmds):
    p = _predictor()
    for state, ahead in _drive(SimulatedUnit(PLANT, TS, START), p, cmds):
        assert ahead is state  # nothing predicted: the state is the state
    assert p.delay == 0


@settings(max_examples=25, deadline=None)
@given(
    cmds=commands(),
    delay=st.integers(1, MAX_DELAY_FRAMES),
    accel=st.sampled_from((0.7, 1.0, 1.2)),
)
def test_the_delay_is_measured_and_the_pending_commands_predicted(cmds, delay, accel):
    spec = ActuatorSpec(command_delay_frames=delay, accel_scale=accel, rate_scale=0.8)
    p = _predictor()
    seen = _drive(TrueUnit(PLANT, spec, TS, START), p, cmds)
    assert p.delay == delay
    if accel == 1.0:
        # the unit's own bounds are the model's but for the rate: once measured, the state a
        # command meets is the state the unit is in when it acts, to rounding, wherever the
        # rate stays under both bounds
        first = next(k for k in range(len(seen)) if seen[k][1] is not seen[k][0])
        for k in range(first + MAX_DELAY_FRAMES + 1, len(seen) - delay):
            then = seen[k + delay][0]
            if max(abs(then[0][1]), abs(seen[k][0][0][1])) < 0.8 * PLANT.pan.max_rate_rad_s:
                assert seen[k][1][0][0] == pytest.approx(then[0][0], abs=1e-3)


def test_a_unit_that_does_not_move_is_not_taken_for_a_slow_one():
    class Stuck:
        def state(self):
            return START

        def apply(self, command):
            return command.u_pan, command.u_tilt

    p = _predictor()
    rng = np.random.default_rng(3)
    _drive(Stuck(), p, [tuple(rng.uniform(-1, 1, 2)) for _ in range(60)])
    assert p.delay == 0


@pytest.mark.parametrize("delay", [1, 2])
def test_pursuit_holds_through_a_command_delay(delay, monkeypatch):
    sc = oculomotor.load_scenario(
        ROOT / "scenarios" / "paper" / "sinusoid-0.45hz.toml",
        {"actuator.command_delay_frames": delay},
    )
    res = oculomotor.simulate(sc, stream=None)
    assert res.in_window_fraction("left") >= 0.99 and not res.lost("left")
    assert len(res.saccades("left")) == 0  # as with a unit that acts at once
    # without measuring the delay (it never switches from 0) the same target is lost
    monkeypatch.setattr(unit_mod, "SWITCH_RATIO", 0.0)
    blind = oculomotor.simulate(sc, stream=None)
    assert blind.in_window_fraction("left") < 0.8
    assert math.isfinite(blind.in_window_fraction("left"))
