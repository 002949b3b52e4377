"""The one law interface shared by online and explicit controllers: ``law(p) -> (u, info)``."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class LawStatus(enum.Enum):
    OPTIMAL = "optimal"  # a feasible optimum was applied
    LANDED = "landed"  # saccade: the state is already in T_set (N = 0)
    FALLBACK = "fallback"  # saccade: no horizon feasible, fallback law applied
    INFEASIBLE = "infeasible"
    FAILED = "failed"  # solver failure; u is a safe default (0 or hold)


@dataclass(frozen=True)
class LawInfo:
    """What a law says about its answer.

    ``horizon`` is the saccade horizon used (0 when landed), or the pursuit horizon.
    """

    status: LawStatus
    horizon: int | None
    cost: float

    @property
    def feasible(self) -> bool:
        return self.status in (LawStatus.OPTIMAL, LawStatus.LANDED, LawStatus.FALLBACK)


class Law(Protocol):
    """A per-axis control law. ``p`` : (n_params,) -> ``(u, info)``; never raises on numbers."""

    n_params: int

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]: ...
