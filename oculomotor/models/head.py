"""A head: two axes per eye and a camera."""

from __future__ import annotations

from dataclasses import dataclass

from oculomotor.errors import ConfigError
from oculomotor.models.plant import AxisPlant


@dataclass(frozen=True)
class CameraSpec:
    """Frame rate and pinhole geometry of each eye's camera."""

    frame_rate_hz: float
    width_px: int
    height_px: int
    fov_h_rad: float

    def __post_init__(self) -> None:
        if not self.frame_rate_hz > 0:
            raise ConfigError(f"expected > 0, got {self.frame_rate_hz!r}", key="frame_rate_hz")
        if not (isinstance(self.width_px, int) and self.width_px > 0):
            raise ConfigError(f"expected a positive integer, got {self.width_px!r}", key="width_px")
        if not (isinstance(self.height_px, int) and self.height_px > 0):
            raise ConfigError(
                f"expected a positive integer, got {self.height_px!r}", key="height_px"
            )
        if not 0 < self.fov_h_rad < 3.1:
            raise ConfigError(
                f"expected 0 < fov < 180 deg, got {self.fov_h_rad!r} rad", key="fov_h_deg"
            )

    @property
    def period_s(self) -> float:
        return 1.0 / self.frame_rate_hz


@dataclass(frozen=True)
class HeadPlant:
    """One pan-tilt unit with its camera (both eyes of a head use the same kind of unit)."""

    name: str
    pan: AxisPlant
    tilt: AxisPlant
    camera: CameraSpec
    source: str = ""
