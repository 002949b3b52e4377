"""Issue 27, class 4: the Python API checks its arguments' types and protocols where they enter.

Every case hands one wrong object to a public function (or builds a scenario with one through
``dataclasses.replace``) and expects a ConfigError, also a ValueError, whose key is the
argument's name, not a TypeError, AttributeError, KeyError or OverflowError from deep inside.
"""

from __future__ import annotations

import dataclasses
import io
import math
from pathlib import Path

import pytest

import oculomotor
from oculomotor.control.cache import DiskCache
from oculomotor.errors import ConfigError
from oculomotor.sim.parts import BaseSink

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml"
SC = dataclasses.replace(oculomotor.load_scenario(SCENARIO), duration_s=0.4)
EYE = SC.eyes[0].name
B = SC.behavior
R = dataclasses.replace


class NanSource:
    """A source whose camera sees the target at NaN image errors."""

    def observe(self, scene, pose):
        return oculomotor.Observation(math.nan, 0.0)


class InfTuple:
    def observe(self, scene, pose):
        return (0.0, math.inf)


class Junk:
    def observe(self, scene, pose):
        return "junk"


def _simulate(**kw):
    # online laws: no cache is needed to reach the check, and none is written
    return oculomotor.simulate(SC, backend="online", **kw)


CASES = {
    # dataclasses.replace'd scenario objects
    "eyes None": (lambda: R(SC, eyes=None), "head.eyes"),
    "eyes of names": (lambda: R(SC, eyes=("left",)), "head.eyes[0]"),
    "eyes a dict": (lambda: R(SC, eyes={"left": SC.eyes[0]}), "head.eyes"),
    "expectations of ints": (lambda: R(SC, expectations=(1,)), "expect[0]"),
    "expectations a string": (lambda: R(SC, expectations="max_saccades"), "expect"),
    "targets None": (lambda: R(SC, targets=None), "targets"),
    "targets a generator": (lambda: R(SC, targets=iter(SC.targets)), "targets"),
    # simulate
    "sinks of object()": (lambda: _simulate(sinks=[object()]), "sinks[0]"),
    "sinks 5": (lambda: _simulate(sinks=5), "sinks"),
    "sinks one sink, not a list": (lambda: _simulate(sinks=BaseSink()), "sinks"),
    "sources of object()": (lambda: _simulate(sources={EYE: object()}), "sources['left']"),
    "sources a list": (lambda: _simulate(sources=[NanSource()]), "sources"),
    "source returns NaN": (lambda: _simulate(sources={EYE: NanSource()}), "sources['left']"),
    "source returns inf": (lambda: _simulate(sources={EYE: InfTuple()}), "sources['left']"),
    "source returns junk": (lambda: _simulate(sources={EYE: Junk()}), "sources['left']"),
    "scan object()": (lambda: _simulate(scan=object()), "scan"),
    "cache a path string": (lambda: oculomotor.simulate(SC, cache="some/dir"), "cache"),
    "stream 5": (lambda: _simulate(stream=5), "stream"),
    "engine unknown": (lambda: _simulate(engine="fast"), "engine"),
    "laws 5": (lambda: oculomotor.simulate(SC, laws=5), "laws"),
    "scenario a path": (lambda: oculomotor.simulate(str(SCENARIO)), "scenario"),
    # build_laws
    "build_laws(None, ...)": (
        lambda: oculomotor.build_laws(None, B.pursuit, B.saccade, backend="online"),
        "plant",
    ),
    "build_laws swapped tunings": (
        lambda: oculomotor.build_laws(SC.plant, B.saccade, B.pursuit, backend="online"),
        "pursuit",
    ),
    "build_laws plant and pursuit swapped": (
        lambda: oculomotor.build_laws(B.pursuit, SC.plant, B.saccade, backend="online"),
        "plant",
    ),
    "build_laws saccade None": (
        lambda: oculomotor.build_laws(SC.plant, B.pursuit, None, backend="online"),
        "saccade",
    ),
    "build_laws cache a string": (
        lambda: oculomotor.build_laws(SC.plant, B.pursuit, B.saccade, cache="x"),
        "cache",
    ),
    "build_laws stream 5": (
        lambda: oculomotor.build_laws(SC.plant, B.pursuit, B.saccade, stream=5),
        "stream",
    ),
    # load_scenario
    "load_scenario(overrides=5)": (
        lambda: oculomotor.load_scenario(SCENARIO, overrides=5),
        "overrides",
    ),
    "load_scenario(overrides='a=1')": (
        lambda: oculomotor.load_scenario(SCENARIO, overrides="scenario.seed=1"),
        "overrides",
    ),
    "load_scenario(overrides=['a'])": (
        lambda: oculomotor.load_scenario(SCENARIO, overrides=["scenario.seed"]),
        "overrides[0]",
    ),
    "load_scenario(overrides={5: 1})": (
        lambda: oculomotor.load_scenario(SCENARIO, overrides={5: 1}),
        "key",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES), ids=sorted(CASES))
def test_a_wrong_argument_is_a_config_error_naming_it(case):
    make, key = CASES[case]
    with pytest.raises(ConfigError) as info:
        make()
    assert isinstance(info.value, ValueError)
    assert info.value.key == key, str(info.value)
    assert "expected" in str(info.value)


@pytest.fixture(scope="module")
def result():
    return oculomotor.simulate(SC, backend="online", stream=None)


@pytest.mark.parametrize(
    "accessor",
    ["in_window_fraction", "time_in_mode_s", "final_mode", "saccades", "lost", "transitions_of"],
)
@pytest.mark.parametrize("eye", ["nose", 5, None])
def test_a_result_accessor_names_an_unknown_eye(result, accessor, eye):
    with pytest.raises(ConfigError) as info:
        getattr(result, accessor)(eye)
    assert info.value.key == "eye"
    assert "'left'" in str(info.value)


def test_the_right_arguments_still_run(result):
    """The checks refuse nothing a correct call passes: a sink that does not subclass
    BaseSink, a stream that is a text file, a list of sinks, sources from ideal_sources."""
    seen = []

    class Sink:
        def on_start(self, info):
            seen.append("start")

        def on_tick(self, tick):
            pass

        def on_transition(self, tr):
            pass

        def on_end(self):
            seen.append("end")

    again = oculomotor.simulate(
        SC,
        backend="online",
        sinks=[Sink()],
        sources=oculomotor.ideal_sources(SC),
        stream=io.StringIO(),
        engine="table",
    )
    assert seen == ["start", "end"]
    assert again.in_window_fraction(EYE) == result.in_window_fraction(EYE)
    assert result.transitions_of("head") == []  # the coordinator's name is a known one
    assert R(SC, eyes=list(SC.eyes)).eyes == SC.eyes  # a list is taken, kept as a tuple


def test_a_disk_cache_is_accepted(tmp_path):
    """A DiskCache passes the cache check (the online backend reads none)."""
    laws = oculomotor.build_laws(
        SC.plant, B.pursuit, B.saccade, backend="online", cache=DiskCache(tmp_path)
    )
    assert isinstance(laws, oculomotor.UnitLaws)
