"""One eye: its records, memory, tracker, guards, actions, engine and facade.

- :mod:`.records`: what an eye takes and gives (state, observation, command, step record) and
  the coordinator's hooks protocol;
- :mod:`.memory`: what it remembers, as plain records;
- :mod:`.tracker`: the target track (Kalman filter) and the ballistic target model;
- :mod:`.lawbank`: its laws, memoised per frame;
- :mod:`.guards` / :mod:`.actions`: one guard per chart event, the modes' entry actions and
  laws, all functions of (parts, memory, state, observation);
- :mod:`.engine`: the run-to-completion frame;
- :mod:`.facade`: :class:`Eye`, the API.
"""

from oculomotor.automaton.eye.engine import MAX_MICROSTEPS, ChartEngine
from oculomotor.automaton.eye.facade import Eye
from oculomotor.automaton.eye.guards import GUARDS, Guard
from oculomotor.automaton.eye.records import (
    AXES,
    AxisState,
    Command,
    EyeHooks,
    EyeState,
    EyeStep,
    Observation,
    SensorModel,
    TargetEstimate,
)
from oculomotor.automaton.eye.tracker import Tracker, kalman_config

__all__ = [
    "AXES",
    "GUARDS",
    "MAX_MICROSTEPS",
    "AxisState",
    "ChartEngine",
    "Command",
    "Eye",
    "EyeHooks",
    "EyeState",
    "EyeStep",
    "Guard",
    "Observation",
    "SensorModel",
    "TargetEstimate",
    "Tracker",
    "kalman_config",
]
