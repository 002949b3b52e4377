"""Plant, behaviour and scenario files: a declarative schema, the loaders built on it, and where
the files are found (beside the scenario, on ``$OCULOMOTOR_PATH``, or shipped with the package)."""

from typing import TYPE_CHECKING

from oculomotor._lazy import attach

if TYPE_CHECKING:
    from oculomotor.scenario.loader import (
        check_file,
        load_behavior,
        load_plant,
        load_scenario,
        resolve_reference,
    )
    from oculomotor.scenario.paths import search_path, shipped_dir, shipped_files
else:  # type checkers read the imports above; at run time the names come on first use
    __getattr__, __dir__ = attach(
        __name__,
        {
            "oculomotor.scenario.loader": (
                "check_file",
                "load_behavior",
                "load_plant",
                "load_scenario",
                "resolve_reference",
            ),
            "oculomotor.scenario.paths": ("search_path", "shipped_dir", "shipped_files"),
        },
    )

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
