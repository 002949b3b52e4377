"""oculomotor: hybrid-automaton oculomotor control for a robotic chameleon head.

Typical use::

    import oculomotor
    sc = oculomotor.load_scenario("scenarios/paper/sinusoid-0.10hz.toml")
    result = oculomotor.simulate(sc)
"""

from oculomotor.automaton.chart import Mode, Transition
from oculomotor.errors import ConfigError, ControllerBuildError, OculomotorError, SimulationError
from oculomotor.sim.result import SimResult
from oculomotor.sim.run import build_head_laws, online_laws, simulate

__all__ = [
    "ConfigError",
    "ControllerBuildError",
    "Mode",
    "OculomotorError",
    "SimResult",
    "SimulationError",
    "Transition",
    "build_head_laws",
    "online_laws",
    "simulate",
]

from oculomotor.scenario import check_file, load_behavior, load_plant, load_scenario

__all__ += ["check_file", "load_behavior", "load_plant", "load_scenario"]

__version__ = "0.1.0"
