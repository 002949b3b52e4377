"""Public names of a package, imported on first use (PEP 562).

A package ``__init__`` that re-exported its names eagerly made ``import oculomotor.hw.d46``
(sans-IO, pure Python) load CasADi, numba, OpenCV and HiGHS, and ``oculomotor --help`` take a
second or more. With :func:`attach` the ``__init__`` states, name by name, the module each
public name lives in; a name's module is imported when the name is first read
(``oculomotor.simulate``, ``from oculomotor import simulate``), and the value is then kept in
the package's namespace so later reads cost nothing. ``__all__`` and ``dir()`` list the same
names as before. Type checkers do not run ``__getattr__``: each ``__init__`` also imports the
names under ``if TYPE_CHECKING:``, and a test holds that block and the table to the same names.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import Any


def attach(
    package: str, modules: Mapping[str, Sequence[str]]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``, whose public names are those ``modules``
    lists, each under the (absolute) module it lives in."""
    table = {name: module for module, names in modules.items() for name in names}

    def lazy_getattr(name: str) -> Any:
        try:
            module = table[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(module), name)
        sys.modules[package].__dict__[name] = value
        return value

    def lazy_dir() -> list[str]:
        # what an eager ``__init__`` listed: its public names, dunders and loaded submodules
        # (not the helpers the lazy one imports to set itself up)
        ns = sys.modules[package].__dict__
        kept = {k for k, v in ns.items() if k.startswith("__") or isinstance(v, ModuleType)}
        return sorted(kept | set(table))

    return lazy_getattr, lazy_dir
