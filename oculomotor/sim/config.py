"""What a run is: head, behaviour, eyes, targets, duration, seed, expectations."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np

from oculomotor.automaton.config import Behavior
from oculomotor.errors import ConfigError
from oculomotor.models.head import HeadPlant
from oculomotor.models.trajectory import Target


class StartMode(enum.Enum):
    SCAN = "scan"  # start scanning at the initial pose
    ON_TARGET = "on_target"  # camera aligned with the target, rates matched, in smooth pursuit


@dataclass(frozen=True)
class EyeSpec:
    """One eye. position_m : (3,) in the head frame (X forward, Y left, Z up)."""

    name: str
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: StartMode = StartMode.ON_TARGET
    pan_rad: float = 0.0
    tilt_rad: float = 0.0


class CameraKind(enum.Enum):
    IDEAL = "ideal"  # exact image errors from K_im (plus optional noise)
    RENDERED = "rendered"  # synthetic images + detection (vision issue)


@dataclass(frozen=True)
class CameraMode:
    kind: CameraKind = CameraKind.IDEAL
    noise_rad: float = 0.0


class Check(enum.Enum):
    """Expectation kinds of a scenario's ``[expect]`` table, checked per eye."""

    MAX_SACCADES = "max_saccades"
    MIN_SACCADES = "min_saccades"
    MIN_IN_WINDOW_FRACTION = "min_in_window_fraction"
    LOST = "lost"  # bool: the target is (true) / is not (false) lost at some point
    FINAL_MODE = "final_mode"
    MIN_SACCADE_RATE_HZ = "min_saccade_rate_hz"
    MAX_SACCADE_RATE_HZ = "max_saccade_rate_hz"
    SACCADES_NEAR_DIRECTION_CHANGES_S = "saccades_near_direction_changes_s"
    SACCADES_REACQUIRE = "saccades_reacquire"  # bool: every saccade ends back in pursuit
    LOST_AFTER_SACCADE = "lost_after_saccade"  # int k: target lost after the k-th saccade


@dataclass(frozen=True)
class Expectation:
    check: Check
    limit: Any


@dataclass(frozen=True)
class Scenario:
    name: str
    duration_s: float
    seed: int
    head: HeadPlant
    behavior: Behavior
    eyes: tuple[EyeSpec, ...]
    targets: tuple[Target, ...]
    camera: CameraMode = CameraMode()
    expectations: tuple[Expectation, ...] = ()
    description: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        if not self.duration_s > 0:
            raise ConfigError(f"expected > 0, got {self.duration_s!r}", key="scenario.duration_s")
        if not self.eyes:
            raise ConfigError("expected at least one eye", key="head.eyes")
        if not self.targets:
            raise ConfigError("expected at least one target", key="targets")

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.seed)
