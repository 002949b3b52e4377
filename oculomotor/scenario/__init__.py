"""Plant, behaviour and scenario files: a declarative schema and the loaders built on it."""

from oculomotor.scenario.loader import (
    check_file,
    load_behavior,
    load_plant,
    load_scenario,
    resolve_reference,
)

__all__ = ["check_file", "load_behavior", "load_plant", "load_scenario", "resolve_reference"]
