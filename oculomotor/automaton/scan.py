"""Scan policies: where an eye looks next while it searches (environment visual scanning).

A policy is anything with a ``dwell_s`` and a ``fixation(eye, index)`` giving the ``index``-th
fixation ``(pan_rad, tilt_rad)`` of the eye named ``eye`` (unit frame); an eye asks for the
next one after dwelling ``dwell_s`` on the last. Behaviour files pick a shipped policy
(:class:`~oculomotor.automaton.config.FixationCycle`); from Python any object with these two
members plugs in (``simulate(..., scan=policy)``), without editing the package.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class ScanPolicy(Protocol):
    dwell_s: float

    def fixation(self, eye: str, index: int) -> tuple[float, float]:
        """The ``index``-th fixation (``index >= 0``) of ``eye``: (pan_rad, tilt_rad)."""
        ...
