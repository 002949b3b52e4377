"""An eye's fixed parts: what it is built from and never changes during a run."""

from __future__ import annotations

from dataclasses import dataclass

from oculomotor.automaton.config import Behavior
from oculomotor.automaton.eye.lawbank import LawBank
from oculomotor.automaton.eye.tracker import Tracker
from oculomotor.automaton.scan import ScanPolicy


@dataclass(frozen=True, slots=True)
class EyeParts:
    """``limits``: the unit's (min, max) angle per axis (pan, tilt), radians;
    ``field_of_view_rad``: the camera's (horizontal, vertical) field of view, if known."""

    name: str
    behavior: Behavior
    period_s: float
    laws: LawBank
    tracker: Tracker
    scan: ScanPolicy
    limits: tuple[tuple[float, float], tuple[float, float]]
    field_of_view_rad: tuple[float, float] | None

    def clip(self, angles: tuple[float, float]) -> tuple[float, float]:
        """``angles`` clipped to the unit's ranges."""
        lim = self.limits
        return (
            min(max(angles[0], lim[0][0]), lim[0][1]),
            min(max(angles[1], lim[1][0]), lim[1][1]),
        )
