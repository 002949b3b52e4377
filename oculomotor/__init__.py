"""oculomotor: hybrid-automaton oculomotor control for a robotic chameleon head.

Typical use::

    import oculomotor
    sc = oculomotor.load_scenario("scenarios/paper/sinusoid-0.10hz.toml")
    result = oculomotor.simulate(sc)
"""

from oculomotor.automaton.chart import Event, Mode, Region, Transition, head_chart
from oculomotor.automaton.eye import AxisState, ChartEngine, Command, Eye, EyeState, Observation
from oculomotor.automaton.head import CoordinationTuning, HeadCoordinator
from oculomotor.automaton.head_scan import ChameleonScan, ConjugateScan, HeadView, YokedScan
from oculomotor.automaton.scan import ScanPolicy
from oculomotor.control.law import AxisLaws, UnitLaws
from oculomotor.control.laws import Backend, build_laws
from oculomotor.errors import ConfigError, ControllerBuildError, OculomotorError, SimulationError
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
    "head_chart",
    "ideal_sources",
    "scenario_laws",
    "simulate",
]

from oculomotor.scenario import check_file, load_behavior, load_plant, load_scenario

__all__ += ["check_file", "load_behavior", "load_plant", "load_scenario"]

__version__ = "0.1.0"
