"""A unit slower than its model (issue 22): a saccade that the model says lands on this frame,
and does not, is handed to pursuit where pursuit can take it (``LawBank.missed_landing``).

Before, the minimum-time law, asked again from just outside the landing set, landed it on the
set's edge once more, frame after frame ("one frame to go" seven times with a servo 10 %
slower than its model), while the ballistic prediction drifted from the real target; the
landing then came 1.5 deg and 14 deg/s off, and the two-unit scenario lost its eyes with
``lag_scale`` 1.1, 1.2 and 1.3. On the real units of ``oculomotor hw`` the same happens
whenever a frame's command reaches the unit late."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import oculomotor
from oculomotor.control.cache import DiskCache
from oculomotor.pipeline import RunPlan
from oculomotor.sim.run import scenario_laws

ROOT = Path(__file__).resolve().parents[1]
TWO_UNITS = ROOT / "scenarios" / "hw" / "two-units-sinusoid.toml"


@pytest.fixture(scope="module")
def laws():
    return scenario_laws(oculomotor.load_scenario(TWO_UNITS), "explicit", DiskCache(), None)


def _run(laws, **overrides):
    sc = oculomotor.load_scenario(TWO_UNITS, overrides)
    return RunPlan(sc, laws=laws, notes=None, stream=None).run()


@pytest.mark.parametrize("lag", [1.1, 1.2, 1.3])
def test_a_servo_slower_than_its_model_keeps_both_eyes_on_target(laws, lag):
    report = _run(laws, **{"actuator.lag_scale": lag})
    failed = [(c.check, c.eye, c.value) for c in report.checks if not c.passed]
    assert report.passed, failed
    short = [t for t in report.result.transitions if "short_axes" in t.numbers]
    assert short, "no landing was missed: the case no longer tests the rule"


def test_a_unit_as_its_model_never_misses_a_landing(laws):
    report = _run(laws)
    assert report.passed
    assert not [t for t in report.result.transitions if "short_axes" in t.numbers]


def test_missed_landing_only_when_due_and_pursuit_can_take_it(laws):
    from oculomotor.automaton.eye.lawbank import LawBank

    bank = LawBank("left", laws.axes)
    cam = (0.0, math.radians(10.0))
    near = (math.radians(0.7), math.radians(11.5))  # just outside T_set (0.5 deg, 1 deg/s)
    far = (math.radians(20.0), math.radians(10.0))
    assert not bank.missed_landing(0, cam, near, due=False)
    bank.clear()
    assert bank.missed_landing(0, cam, near, due=True)
    bank.clear()
    assert not bank.missed_landing(0, cam, far, due=True)  # outside pursuit's feasible set
