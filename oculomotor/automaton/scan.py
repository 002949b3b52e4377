"""Scan policies: where an eye looks next while it searches (environment visual scanning).

A policy is anything with a ``dwell_s`` and a ``fixation(eye, index)`` giving the ``index``-th
fixation ``(pan_rad, tilt_rad)`` of the eye named ``eye`` (unit frame); an eye asks for the
next one after dwelling ``dwell_s`` on the last. A policy that depends on the unit (its
ranges, its camera's field of view) also has ``for_unit(view: UnitView) -> ScanPolicy``, which
the eye calls once (:func:`bind_policy`). Behaviour files pick a shipped policy
(:class:`~oculomotor.automaton.config.FixationCycle`); from Python any object with these two
members plugs in (``simulate(..., scan=policy)``), without editing the package.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, runtime_checkable

from oculomotor.errors import ConfigError

if TYPE_CHECKING:  # head_scan builds on this module
    from oculomotor.automaton.head_scan import HeadView


@runtime_checkable
class ScanPolicy(Protocol):
    @property
    def dwell_s(self) -> float:
        """Seconds each fixation is held."""
        ...

    def fixation(self, eye: str, index: int) -> tuple[float, float]:
        """The ``index``-th fixation (``index >= 0``) of ``eye``: (pan_rad, tilt_rad)."""
        ...


class UnitView(NamedTuple):
    """What a policy may know about the unit it scans with (radians): the pan and tilt
    ranges and the camera's full horizontal and vertical fields of view."""

    pan_range: tuple[float, float]
    tilt_range: tuple[float, float]
    fov_h: float
    fov_v: float


class UnitScanPolicy(Protocol):
    """A policy that depends on the unit it scans with (ranges, field of view)."""

    def for_unit(self, view: UnitView) -> ScanPolicy: ...


class HeadScanPolicy(Protocol):
    """A policy that couples the eyes of a head: one :class:`ScanPolicy` per eye."""

    def for_head(self, view: HeadView, seed: int = 0) -> dict[str, ScanPolicy]: ...


AnyScanPolicy = ScanPolicy | UnitScanPolicy | HeadScanPolicy  # what a Behavior's scan holds


def bind_policy(
    policy: Any, axes: Sequence[Any], fov: tuple[float, float] | None, eye: str
) -> ScanPolicy:
    """``policy`` made concrete for one eye's unit: ``policy.for_unit(view)`` when it has one
    (``axes``: the unit's pan and tilt :class:`~oculomotor.control.law.AxisLaws`), else the
    policy itself."""
    bind = getattr(policy, "for_unit", None)
    head = getattr(policy, "for_head", None)
    if bind is None and head is None:
        return policy
    if fov is None:
        raise ConfigError(
            f"eye '{eye}': scan policy {type(policy).__name__} spaces its fixations by the "
            "camera's field of view; pass field_of_view_rad=(horizontal, vertical)",
            key="field_of_view_rad",
        )
    pan, tilt = axes[0].axis, axes[1].axis
    view = UnitView(
        (pan.angle_min_rad, pan.angle_max_rad),
        (tilt.angle_min_rad, tilt.angle_max_rad),
        float(fov[0]),
        float(fov[1]),
    )
    if bind is None and head is not None:
        # a head policy given to one eye alone: the eye is the whole head, at its centre
        from oculomotor.automaton.head_scan import HeadView
        from oculomotor.models.head import Mount

        model = getattr(axes[0], "model", None)  # the laws' model has the frame period
        period = float(model.period_s) if model is not None else 1.0 / 30.0
        return head(HeadView((eye,), (Mount(),), (view,), ((pan, tilt),), period))[eye]
    assert bind is not None
    return bind(view)


def cover_centres(lo: float, hi: float, fov: float, overlap: float) -> list[float]:
    """Centres of the fewest views of width ``fov`` whose cells (each view less ``overlap`` of
    its width) cover ``[lo, hi]``, evenly spaced; one centre when the view spans it all."""
    cell = fov * (1.0 - overlap)
    span = hi - lo
    if span <= cell:
        return [0.5 * (lo + hi)]
    n = math.ceil(span / cell - 1e-9)
    first, last = lo + 0.5 * cell, hi - 0.5 * cell
    return [first + (last - first) * i / (n - 1) for i in range(n)]
