"""Values set over a scenario's files before they are checked: ``key = value`` pairs whose keys
are the dotted paths the loader's own errors use.

A key names a value in the scenario file (``targets[0].azimuth.frequency_hz``,
``scenario.seed``, ``head.eyes[1].pan_deg``) or, through the prefixes ``behavior.`` and
``plant.``, in the behaviour or plant file the scenario names
(``behavior.pursuit.v_max_deg_s2``, ``plant.axes.pan.max_accel_steps_s2``). The value replaces
the file's (or fills a key the file leaves out) in the file's data, after its ``base`` is
merged, and the whole file is then checked as usual: a key the schema does not know, or a value
of the wrong type or range, is the same :class:`~oculomotor.errors.ConfigError` a file with that
value would raise. That is how ``oculomotor sweep`` varies a parameter without writing files.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from oculomotor.errors import ConfigError

__all__ = ["FILES", "Override", "apply_overrides", "parse_key", "parse_overrides"]

# Where an override applies: the scenario file itself, or the file it names under [head].
FILES = ("scenario", "behavior", "plant")
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


@dataclass(frozen=True)
class Override:
    """One value set over a file: ``file`` is one of :data:`FILES`, ``path`` the keys and list
    indices inside that file, ``key`` the text the user gave (for messages)."""

    key: str
    file: str
    path: tuple[str | int, ...]
    value: Any


def parse_key(key: str) -> tuple[str, tuple[str | int, ...]]:
    """``"behavior.pursuit.v_max_deg_s2"`` -> ``("behavior", ("pursuit", "v_max_deg_s2"))``;
    ``"targets[0].azimuth.kind"`` -> ``("scenario", ("targets", 0, "azimuth", "kind"))``."""
    if not isinstance(key, str) or not key:
        raise ConfigError(
            f"expected a dotted key such as targets[0].azimuth.frequency_hz, got {key!r}",
            key="key",
        )
    path: list[str | int] = []
    for part in key.split("."):
        m = _PART.fullmatch(part)
        if m is None:
            raise ConfigError(
                f"expected a dotted key of names and [index] parts (e.g. "
                f"targets[0].azimuth.frequency_hz), got {key!r} (bad part {part!r})",
                key=key,
            )
        path.append(m.group(1))
        path.extend(int(i) for i in _INDEX.findall(m.group(2)))
    file = "scenario"
    if path[0] in ("behavior", "plant"):
        file = str(path[0])
        path = path[1:]
        if not path:
            raise ConfigError(
                f"expected a key inside the {file} file after '{file}.', got {key!r}", key=key
            )
    return file, tuple(path)


def parse_overrides(pairs: Mapping[str, Any] | Iterable[tuple[str, Any]] | None) -> list[Override]:
    """``{key: value}`` (or pairs) -> checked :class:`Override` records, in order."""
    if pairs is None:
        return []
    if isinstance(pairs, str | bytes) or not isinstance(pairs, Mapping | Iterable):
        raise ConfigError(
            f"expected a mapping of dotted keys to values, or (key, value) pairs, got "
            f"{type(pairs).__name__} {pairs!r:.60}",
            key="overrides",
        )
    items = pairs.items() if isinstance(pairs, Mapping) else pairs
    out = []
    for i, pair in enumerate(items):
        if not isinstance(pair, tuple | list) or len(pair) != 2:
            raise ConfigError(
                f"expected a (key, value) pair, got {type(pair).__name__} {pair!r:.60}",
                key=f"overrides[{i}]",
            )
        key, value = pair
        file, path = parse_key(key)
        out.append(Override(key, file, path, value))
    return out


def apply_overrides(
    data: dict[str, Any], overrides: Iterable[Override], file: str, where: str
) -> dict[str, Any]:
    """A copy of a file's ``data`` with the overrides meant for ``where`` (one of
    :data:`FILES`) set. Missing tables on the way are created (the schema then says whether
    they may exist); a list index past the end, or a path through a plain value, is an error
    naming the override's key and the file."""
    mine = [o for o in overrides if o.file == where]
    if not mine:
        return data
    out = copy.deepcopy(data)
    for o in mine:
        node: Any = out
        for i, step in enumerate(o.path):
            last = i == len(o.path) - 1
            here = _shown(o.path[:i]) or "the top level"
            if isinstance(step, int):
                if not isinstance(node, list):
                    raise ConfigError(
                        f"expected {here} to be an array of tables for index [{step}], got "
                        f"{type(node).__name__}",
                        file=file,
                        key=o.key,
                    )
                if step >= len(node):
                    raise ConfigError(
                        f"expected an index below {len(node)} ({here} has {len(node)} entries), "
                        f"got [{step}]",
                        file=file,
                        key=o.key,
                    )
                if last:
                    node[step] = o.value
                else:
                    node = node[step]
                continue
            if not isinstance(node, dict):
                raise ConfigError(
                    f"expected {here} to be a table holding '{step}', got {type(node).__name__}",
                    file=file,
                    key=o.key,
                )
            if last:
                node[step] = o.value
            else:
                node = node.setdefault(step, {})
    return out


def _shown(path: tuple[str | int, ...]) -> str:
    text = ""
    for step in path:
        text += f"[{step}]" if isinstance(step, int) else (f".{step}" if text else step)
    return text
