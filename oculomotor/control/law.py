"""The one law interface shared by online and explicit controllers: ``law(p) -> (u, info)``."""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from oculomotor.models.plant import AxisPlant, TrackingModel


class LawStatus(enum.Enum):
    OPTIMAL = "optimal"  # a feasible optimum was applied
    LANDED = "landed"  # saccade: the state is already in T_set (N = 0)
    FALLBACK = "fallback"  # saccade: no horizon feasible, fallback law applied
    INFEASIBLE = "infeasible"
    FAILED = "failed"  # solver failure; u is a safe default (0 or hold)


class LawInfo(NamedTuple):
    """What a law says about its answer (a record; a named tuple because one is made on
    every law call, and a frozen dataclass costs several times as much to build).

    ``horizon`` is the saccade horizon used (0 when landed), or the pursuit horizon.
    """

    status: LawStatus
    horizon: int | None
    cost: float

    @property
    def feasible(self) -> bool:
        # identity tests: an Enum's hash is a Python-level call, and this runs every tick
        s = self.status
        return s is LawStatus.OPTIMAL or s is LawStatus.LANDED or s is LawStatus.FALLBACK


class Law(Protocol):
    """A per-axis control law. ``p`` : (n_params,) -> ``(u, info)``; never raises on numbers.

    A law is a function of ``p`` alone, unless it is a :class:`StatefulLaw`."""

    n_params: int

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]: ...


@runtime_checkable
class StatefulLaw(Law, Protocol):
    """A law that keeps state between calls (e.g. the minimum-time saccade's plans, which a
    later call of the same saccade reuses). ``reset()`` forgets it: every run starts with
    :func:`reset_laws`, so a run is the same whatever ran before it in the process."""

    def reset(self) -> None: ...


def _distinct_laws(units: Iterable[UnitLaws]) -> Iterator[Law]:
    """Every law of ``units``, each once (laws shared between units, or between a unit's
    axes, are the same object)."""
    seen: set[int] = set()
    for unit in units:
        for axis in unit.axes:
            for law in (axis.pursuit, axis.saccade):
                if id(law) not in seen:
                    seen.add(id(law))
                    yield law


def reset_laws(units: Iterable[UnitLaws]) -> int:
    """Reset every :class:`StatefulLaw` of ``units`` once (laws shared between units are
    reset once); the number reset."""
    n = 0
    for law in _distinct_laws(units):
        if isinstance(law, StatefulLaw):
            law.reset()
            n += 1
    return n


def warm_laws(units: Iterable[UnitLaws]) -> int:
    """Make now, once per law, the first calls a real-time run would otherwise make inside
    its frames (solver builds, compiled kernels loaded from disk: tens of milliseconds on a
    frame of 33): every law of ``units`` with a ``warm()`` method is warmed, once (laws
    shared between units are warmed once). A warmed law answers as a fresh one does.
    Returns the number warmed."""
    n = 0
    for law in _distinct_laws(units):
        warm = getattr(law, "warm", None)
        if callable(warm):
            warm()
            n += 1
    return n


@dataclass(frozen=True)
class AxisLaws:
    """The laws of one axis of a unit: ``pursuit(x)`` with ``x = [psi, psi_dot, e, e_dot]``,
    ``saccade([x, v_bar])`` (the minimum-time selection), and the model they were built on."""

    axis_name: str  # "pan" or "tilt"
    model: TrackingModel
    pursuit: Law
    saccade: Law

    @property
    def axis(self) -> AxisPlant:
        return self.model.axis


@dataclass(frozen=True)
class UnitLaws:
    """The laws of both axes of one pan-tilt unit. Several eyes may share them (a
    :class:`StatefulLaw` among them is reset once per run, :func:`reset_laws`)."""

    pan: AxisLaws
    tilt: AxisLaws

    def __post_init__(self) -> None:
        if self.pan.axis_name != "pan" or self.tilt.axis_name != "tilt":
            raise ValueError(
                f"expected the pan and tilt axes' laws, got {self.pan.axis_name!r} and "
                f"{self.tilt.axis_name!r}"
            )

    @property
    def axes(self) -> tuple[AxisLaws, AxisLaws]:
        return self.pan, self.tilt

    def replace_laws(self, wrap: Callable[[str, str, Law], Law]) -> UnitLaws:
        """The same unit with every law replaced by ``wrap(axis_name, kind, law)`` (``kind``:
        "pursuit" or "saccade"), e.g. to record or stub them."""
        return UnitLaws(
            *(
                dataclasses.replace(
                    a,
                    pursuit=wrap(a.axis_name, "pursuit", a.pursuit),
                    saccade=wrap(a.axis_name, "saccade", a.saccade),
                )
                for a in self.axes
            )
        )
