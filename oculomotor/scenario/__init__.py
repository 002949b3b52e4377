"""Plant, behaviour and scenario files: a declarative schema, the loaders built on it, and where
the files are found (beside the scenario, on ``$OCULOMOTOR_PATH``, or shipped with the package)."""

from oculomotor.scenario.loader import (
    check_file,
    load_behavior,
    load_plant,
    load_scenario,
    resolve_reference,
)
from oculomotor.scenario.paths import search_path, shipped_dir, shipped_files

__all__ = [
    "check_file",
    "load_behavior",
    "load_plant",
    "load_scenario",
    "resolve_reference",
    "search_path",
    "shipped_dir",
    "shipped_files",
]
