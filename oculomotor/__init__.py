"""oculomotor: hybrid-automaton oculomotor control for a robotic chameleon head.

Typical use::

    import oculomotor
    sc = oculomotor.load_scenario("scenarios/paper/sinusoid-0.10hz.toml")
    result = oculomotor.simulate(sc)
"""

from typing import TYPE_CHECKING

from oculomotor._lazy import attach

if TYPE_CHECKING:
    from oculomotor.automaton.chart import Event, Mode, Region, Transition, head_chart
    from oculomotor.automaton.eye import AxisState, ChartEngine, Command, Eye, EyeState, Observation
    from oculomotor.automaton.head import CoordinationTuning, HeadCoordinator
    from oculomotor.automaton.head_scan import ChameleonScan, ConjugateScan, HeadView, YokedScan
    from oculomotor.automaton.scan import ScanPolicy
    from oculomotor.control.law import AxisLaws, UnitLaws
    from oculomotor.control.laws import Backend, build_laws
    from oculomotor.errors import (
        ConfigError,
        ControllerBuildError,
        OculomotorError,
        SimulationError,
    )
    from oculomotor.scenario import check_file, load_behavior, load_plant, load_scenario
    from oculomotor.sim.loop import EyeSlot, HeadLoop
    from oculomotor.sim.parts import (
        BaseSink,
        EyePose,
        EyeTick,
        IdealSource,
        RunInfo,
        Scene,
        SceneAt,
        SimClock,
        SimulatedUnit,
        Tick,
        WallClock,
    )
    from oculomotor.sim.result import SimResult
    from oculomotor.sim.run import ideal_sources, scenario_laws, simulate
else:  # type checkers read the imports above; at run time the names come on first use
    __getattr__, __dir__ = attach(
        __name__,
        {
            "oculomotor.automaton.chart": ("Event", "Mode", "Region", "Transition", "head_chart"),
            "oculomotor.automaton.eye": (
                "AxisState",
                "ChartEngine",
                "Command",
                "Eye",
                "EyeState",
                "Observation",
            ),
            "oculomotor.automaton.head": ("CoordinationTuning", "HeadCoordinator"),
            "oculomotor.automaton.head_scan": (
                "ChameleonScan",
                "ConjugateScan",
                "HeadView",
                "YokedScan",
            ),
            "oculomotor.automaton.scan": ("ScanPolicy",),
            "oculomotor.control.law": ("AxisLaws", "UnitLaws"),
            "oculomotor.control.laws": ("Backend", "build_laws"),
            "oculomotor.errors": (
                "ConfigError",
                "ControllerBuildError",
                "OculomotorError",
                "SimulationError",
            ),
            "oculomotor.sim.loop": ("EyeSlot", "HeadLoop"),
            "oculomotor.sim.parts": (
                "BaseSink",
                "EyePose",
                "EyeTick",
                "IdealSource",
                "RunInfo",
                "Scene",
                "SceneAt",
                "SimClock",
                "SimulatedUnit",
                "Tick",
                "WallClock",
            ),
            "oculomotor.sim.result": ("SimResult",),
            "oculomotor.sim.run": ("ideal_sources", "scenario_laws", "simulate"),
            "oculomotor.scenario": ("check_file", "load_behavior", "load_plant", "load_scenario"),
        },
    )

__all__ = [
    "AxisLaws",
    "AxisState",
    "Backend",
    "BaseSink",
    "ChameleonScan",
    "ChartEngine",
    "Command",
    "ConfigError",
    "ConjugateScan",
    "ControllerBuildError",
    "CoordinationTuning",
    "Event",
    "Eye",
    "EyePose",
    "EyeSlot",
    "EyeState",
    "EyeTick",
    "HeadCoordinator",
    "HeadLoop",
    "HeadView",
    "IdealSource",
    "Mode",
    "Observation",
    "OculomotorError",
    "Region",
    "RunInfo",
    "ScanPolicy",
    "Scene",
    "SceneAt",
    "SimClock",
    "SimResult",
    "SimulatedUnit",
    "SimulationError",
    "Tick",
    "Transition",
    "UnitLaws",
    "WallClock",
    "YokedScan",
    "build_laws",
    "check_file",
    "head_chart",
    "ideal_sources",
    "load_behavior",
    "load_plant",
    "load_scenario",
    "scenario_laws",
    "simulate",
]


__version__ = "0.1.0"
