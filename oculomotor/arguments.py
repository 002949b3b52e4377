"""Checks of the Python API's arguments at its boundary.

A wrong object handed to :func:`~oculomotor.simulate` or
:func:`~oculomotor.control.laws.build_laws` used to travel until something deep inside called a
method it lacks (``AttributeError: 'object' object has no attribute 'on_start'``) or iterated
it (``TypeError: 'int' object is not iterable``), far from the call that was wrong and naming
none of its arguments. These helpers check a value where it enters, by type or by the methods
its protocol asks for, and raise a :class:`~oculomotor.errors.ConfigError` (also a
``ValueError``) whose key is the argument's name, saying what was expected and what came.

Protocols are checked by their methods (duck typing, as the loop itself uses them), never by
``isinstance`` of a base class: a sink need not subclass :class:`~oculomotor.sim.parts.BaseSink`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from oculomotor.errors import ConfigError
from oculomotor.progress import STDERR

__all__ = [
    "CheckedSource",
    "described",
    "expect_finite",
    "expect_instance",
    "expect_mapping",
    "expect_methods",
    "expect_sequence",
    "expect_stream",
]


def described(value: object) -> str:
    """A short description of what came: its type and, for a small value, its repr."""
    text = repr(value)
    kind = type(value).__name__
    return f"{kind} {text}" if len(text) <= 60 and not text.startswith("<") else kind


def expect_instance(
    value: object, types: type | tuple[type, ...], name: str, what: str | None = None
) -> Any:
    """``value`` itself if it is an instance of ``types``, else a ConfigError naming ``name``
    (``what`` says what was expected, default the types' names)."""
    kinds = types if isinstance(types, tuple) else (types,)
    # a bool is an int to isinstance; only a declared bool may be one
    if isinstance(value, kinds) and not (isinstance(value, bool) and bool not in kinds):
        return value
    if what is None:
        what = " or ".join(t.__name__ for t in kinds)
    raise ConfigError(f"expected {what}, got {described(value)}", key=name)


def expect_methods(value: object, methods: Iterable[str], name: str, what: str) -> Any:
    """``value`` itself if it has every one of ``methods`` as a callable attribute (the
    protocol ``what`` names), else a ConfigError naming ``name`` and the methods missing."""
    missing = [m for m in methods if not callable(getattr(value, m, None))]
    if missing:
        raise ConfigError(
            f"expected {what} (with {', '.join(m + '()' for m in missing)}), got "
            f"{described(value)}",
            key=name,
        )
    return value


def expect_mapping(value: object, name: str, what: str) -> Mapping[Any, Any]:
    """``value`` if it is a mapping (of ``what``), else a ConfigError naming ``name``."""
    if not isinstance(value, Mapping):
        raise ConfigError(f"expected a mapping of {what}, got {described(value)}", key=name)
    return value


def expect_sequence(value: object, name: str, what: str) -> tuple[Any, ...]:
    """``value`` as a tuple if it is a list or tuple (of ``what``), else a ConfigError naming
    ``name``; a string, a mapping, a set or a generator is refused (no order, or read once)."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"expected a list or tuple of {what}, got {described(value)}", key=name)
    return tuple(value)


def expect_stream(value: object, name: str = "stream") -> Any:
    """A progress stream: None (silent), :data:`~oculomotor.progress.STDERR`, or an object
    with ``write()`` and ``flush()`` (a text file)."""
    if value is None or value is STDERR:
        return value
    return expect_methods(value, ("write", "flush"), name, "None, STDERR or a text stream")


def expect_finite(values: Sequence[float], name: str, what: str) -> None:
    """Every number of ``values`` finite (the numbers of ``what``), else a ConfigError naming
    ``name``."""
    for x in values:
        if not (isinstance(x, int | float) and math.isfinite(x)):
            raise ConfigError(f"expected finite numbers in {what}, got {list(values)}", key=name)


class CheckedSource:
    """A measurement source handed in from Python, its every answer checked: ``None`` (no
    detection) or two finite image errors (radians). A NaN would otherwise reach the filter
    and the laws as a ``ValueError`` naming their variables, not the source; the check costs
    two ``isfinite`` per frame and is put only around sources the caller gave."""

    def __init__(self, source: object, name: str):
        self._source = expect_methods(source, ("observe",), name, "a measurement source")
        self._name = name

    def observe(self, scene: Any, pose: Any) -> Any:
        return self._checked(self._source.observe(scene, pose))

    def _checked(self, obs: Any) -> Any:
        if obs is None:
            return None
        if callable(obs):  # a lazy answer (the frame processed if the eye takes it in)
            return lambda: self._checked(obs())
        try:
            a, b = obs
            ok = math.isfinite(a) and math.isfinite(b)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ConfigError(
                f"expected observe() to return None or an Observation of two finite image "
                f"errors (rad), got {described(obs)}",
                key=self._name,
            )
        return obs

    def __getattr__(self, name: str) -> Any:
        """What else the source offers (``lazy``, its frames); its ``capture`` checked too."""
        attr = getattr(self._source, name)
        if name == "capture" and callable(attr):
            return lambda scene, pose: self._checked(attr(scene, pose))
        return attr
