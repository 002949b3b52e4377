"""Where plant, behaviour and scenario files are found.

Why this module: a scenario names its plant and behaviour by bare name
(``plant = "ptu-d46-17.5-lab"``). Looking only beside the scenario meant that a scenario outside
the checkout could not name the project's own plants, and that ``pip install .`` (no checkout)
had none at all. So the top-level ``plants/``, ``behaviors/`` and ``scenarios/`` folders are also
shipped in the wheel, as the package data of ``oculomotor._shipped.plants``, ``.behaviors`` and
``.scenarios`` (``pyproject.toml`` maps those packages onto the folders, so the files exist
once), and a bare name is searched beside the scenario, then on ``$OCULOMOTOR_PATH``, then among
the shipped files (see :func:`resolve_reference`).

An editable install (``pip install -e .``) cannot import those packages: setuptools' editable
finder does not serve a namespace package mapped outside the package tree, and Python 3.11's
``importlib.resources`` refuses its placeholder path. There the shipped files are the checkout's
own folders, which :func:`shipped_dir` returns instead.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import importlib.util
import os
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

from oculomotor.errors import ConfigError
from oculomotor.values import describe

__all__ = [
    "ENV_VAR",
    "KINDS",
    "resolve_reference",
    "search_path",
    "shipped_dir",
    "shipped_files",
]

PathLike = str | os.PathLike[str]
ENV_VAR = "OCULOMOTOR_PATH"
KINDS = ("plants", "behaviors", "scenarios")
REFERENCE_KINDS = {"plants": "plant", "behaviors": "behavior"}
PACKAGE = "oculomotor._shipped"
# The source checkout holding this file (oculomotor/scenario/paths.py), for editable installs.
CHECKOUT = Path(__file__).resolve().parents[2]

# Shipped files inside a zip are extracted once and kept until the interpreter exits.
_extracted = contextlib.ExitStack()
atexit.register(_extracted.close)


def _check_kind(kind: str, kinds: tuple[str, ...] | dict[str, str] = KINDS) -> None:
    if kind not in kinds:
        raise ValueError(f"kind must be one of {list(kinds)}, got {kind!r}")


@functools.cache
def _shipped_root(kind: str) -> Traversable | None:
    package = f"{PACKAGE}.{kind}"
    try:
        root = resources.files(package)
    except (ModuleNotFoundError, NotADirectoryError):
        pass
    else:
        if isinstance(root, Path):
            return root
        # A package without __init__.py (these) comes as a MultiplexedPath over its folders;
        # when that is one folder on disk (a normal install), return it as a plain Path.
        spec = importlib.util.find_spec(package)
        where = list(spec.submodule_search_locations or []) if spec else []
        folders = [Path(p) for p in where if Path(p).is_dir()]
        return folders[0] if len(folders) == 1 else root
    folder = CHECKOUT / kind
    if (CHECKOUT / "pyproject.toml").is_file() and folder.is_dir():
        return folder
    return None


def shipped_dir(kind: str) -> Traversable:
    """The folder of shipped files of ``kind`` ("plants", "behaviors" or "scenarios"): the
    package data of ``oculomotor._shipped.<kind>``, or the checkout's ``<kind>/`` folder in an
    editable install. A :class:`~pathlib.Path` unless the package is not plain files on disk
    (e.g. zipped). Raises FileNotFoundError when neither is there."""
    _check_kind(kind)
    root = _shipped_root(kind)
    if root is None:
        raise FileNotFoundError(
            f"no shipped {kind}: package {PACKAGE}.{kind} is not installed and {CHECKOUT} is not "
            "a source checkout"
        )
    return root


def _as_path(item: Traversable) -> Path:
    """A shipped file as a real file-system path (extracted if the package is zipped)."""
    if isinstance(item, Path):
        return item
    return _extracted.enter_context(resources.as_file(item))


def _tomls(folder: Traversable) -> list[Traversable]:
    found: list[Traversable] = []
    for child in folder.iterdir():
        if child.is_dir():
            found.extend(_tomls(child))
        elif child.is_file() and child.name.endswith(".toml"):
            found.append(child)
    return found


def shipped_files(kind: str) -> list[Path]:
    """Every shipped ``.toml`` file of ``kind``, sub-folders included, sorted by path."""
    return sorted(_as_path(item) for item in _tomls(shipped_dir(kind)))


def _shipped_names(kind: str) -> str:
    try:
        folder = shipped_dir(kind)
    except FileNotFoundError as exc:
        return str(exc)
    names = sorted(
        c.name.removesuffix(".toml")
        for c in folder.iterdir()
        if c.is_file() and c.name.endswith(".toml")
    )
    return f"shipped {kind}: {', '.join(names) if names else '(none)'}"


def search_path() -> list[Path]:
    """The folders of ``$OCULOMOTOR_PATH`` (``os.pathsep``-separated, empty entries ignored),
    made absolute, in order."""
    entries = os.environ.get(ENV_VAR, "").split(os.pathsep)
    return [Path(e).expanduser().absolute() for e in entries if e.strip()]


def _is_path(ref: str) -> bool:
    return ref.endswith(".toml") or any(s in ref for s in ("/", os.sep, os.altsep or "/"))


def resolve_reference(kind: str, ref: str, scenario_path: PathLike) -> Path:
    """The file a scenario's ``head.plant`` (``kind="plants"``) or ``head.behavior``
    (``kind="behaviors"``) names; the first that exists wins.

    - A reference ending in ``.toml`` or containing a path separator is a path relative to the
      scenario file's folder (or absolute).
    - A bare name ``NAME`` is looked up as ``<dir>/<kind>/NAME.toml`` for ``<dir>`` the scenario's
      folder, then each of its parents; then, for each folder ``<entry>`` of
      ``$OCULOMOTOR_PATH``, as ``<entry>/<kind>/NAME.toml`` and ``<entry>/NAME.toml``; then as
      the shipped ``<kind>/NAME.toml`` (:func:`shipped_dir`).

    A missing file raises :class:`ConfigError` (key ``head.plant`` or ``head.behavior``) listing
    every place tried and the shipped names.
    """
    _check_kind(kind, REFERENCE_KINDS)
    what = REFERENCE_KINDS[kind]
    key = f"head.{what}"
    if not isinstance(ref, str) or not ref.strip():
        raise ConfigError(
            f"expected a file name or path, got {describe(ref)}", file=str(scenario_path), key=key
        )
    base = Path(scenario_path).absolute().parent
    tried: list[Path]
    notes: list[str]
    shipped: Traversable | None
    if _is_path(ref):
        tried, notes, shipped = [base / ref], [], None
    else:
        tried, notes, shipped = _bare_name_places(kind, ref, base)
    for candidate in tried:
        if candidate.is_file():
            return candidate
    places = [str(p) for p in tried]
    if shipped is not None:
        if shipped.is_file():
            return _as_path(shipped)
        places.append(f"{shipped} (shipped)")
    notes.append(_shipped_names(kind))
    raise ConfigError(
        f"{what} file {ref!r} not found; tried: {', '.join(places)}; {'; '.join(notes)}",
        file=str(scenario_path),
        key=key,
    )


def _bare_name_places(
    kind: str, ref: str, base: Path
) -> tuple[list[Path], list[str], Traversable | None]:
    """Where a bare name is looked for, in order: the files beside the scenario and on
    ``$OCULOMOTOR_PATH``, notes on the ``$OCULOMOTOR_PATH`` entries that are not folders, and
    the shipped file (None when nothing is shipped)."""
    name = f"{ref}.toml"
    tried = [d / kind / name for d in (base, *base.parents)]
    notes: list[str] = []
    entries = search_path()
    if not entries:
        notes.append(f"${ENV_VAR} is {'empty' if ENV_VAR in os.environ else 'not set'}")
    for entry in entries:
        if entry.is_dir():
            tried += [entry / kind / name, entry / name]
        else:
            state = "is not a folder" if entry.exists() else "does not exist"
            notes.append(f"${ENV_VAR} entry {entry} {state}")
    try:
        return tried, notes, shipped_dir(kind) / name
    except FileNotFoundError:
        return tried, notes, None
