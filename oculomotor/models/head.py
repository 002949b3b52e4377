"""A head: its eyes, each a pan-tilt unit (two axes) with a camera, placed by a mount."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from oculomotor.errors import ConfigError
from oculomotor.models import geometry
from oculomotor.models.geometry import Rows, frame_rows
from oculomotor.models.plant import AxisPlant

MAX_FRAME_RATE_HZ = 10_000.0  # one tick per frame: beyond this a run is not a camera's


@dataclass(frozen=True)
class CameraSpec:
    """Frame rate and pinhole geometry of each eye's camera."""

    frame_rate_hz: float
    width_px: int
    height_px: int
    fov_h_rad: float

    def __post_init__(self) -> None:
        rate = self.frame_rate_hz
        if isinstance(rate, bool) or not isinstance(rate, int | float) or not math.isfinite(rate):
            raise ConfigError(f"expected a finite number, got {rate!r}", key="frame_rate_hz")
        if not 0 < rate <= MAX_FRAME_RATE_HZ:
            raise ConfigError(
                f"expected a frame rate in (0, {MAX_FRAME_RATE_HZ:g}] Hz, got {rate!r}",
                key="frame_rate_hz",
            )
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

    @property
    def field_of_view_rad(self) -> tuple[float, float]:
        """Full (horizontal, vertical) field of view of the pinhole image."""
        f = (self.width_px / 2.0) / math.tan(self.fov_h_rad / 2.0)
        return self.fov_h_rad, 2.0 * math.atan((self.height_px / 2.0) / f)


@dataclass(frozen=True)
class EyePlant:
    """The hardware of one eye, as a plant file describes it: a pan-tilt unit (two axes)
    and the camera it carries."""

    name: str
    pan: AxisPlant
    tilt: AxisPlant
    camera: CameraSpec
    source: str = ""


@dataclass(frozen=True)
class Mount:
    """Where an eye's unit sits on the head and where it looks at rest.

    ``position_m`` : (3,) in the head frame (X forward, Y left, Z up); ``rest_rad`` : the
    head-frame direction (azimuth, elevation) of the unit's pan = tilt = 0. Forward-looking
    human-like eyes rest at (0, 0); a chameleon's laterally placed eyes at about (+-90 deg, 0).
    The unit's frame is the head frame turned by ``rot_z(azimuth) @ rot_y(-elevation)``: its
    pan and tilt angles, and the eye's controllers, live in it.
    """

    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rest_rad: tuple[float, float] = (0.0, 0.0)
    _rows: Rows = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        pos = _finite_tuple(self.position_m, 3, "position_m")
        rest = _finite_tuple(self.rest_rad, 2, "rest_deg")
        if not -math.pi / 2 < rest[1] < math.pi / 2:
            raise ConfigError(
                f"expected a rest elevation strictly between -90 and 90 deg, got "
                f"{math.degrees(rest[1]):g} deg",
                key="rest_deg",
            )
        object.__setattr__(self, "position_m", pos)
        object.__setattr__(self, "rest_rad", rest)
        object.__setattr__(self, "_rows", frame_rows(*rest))  # head-frame vector -> unit frame

    # The formulas live in models.geometry; bound here as methods, so a call costs no more.
    to_unit = geometry.to_unit  # (x, y, z): a head-frame vector in the unit's frame
    to_head = geometry.to_head  # (v): a unit-frame vector in the head frame
    sight = geometry.sight  # (point): unit-frame direction from the eye to a point, or None


def _finite_tuple(value: object, n: int, key: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ConfigError(f"expected {n} numbers, got {value!r}", key=key) from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise ConfigError(f"expected {n} finite numbers, got {value!r}", key=key)
    return out


@dataclass(frozen=True)
class HeadEye:
    """One eye of a head: its name, its unit and camera (``plant``), and its mount."""

    name: str
    plant: EyePlant
    mount: Mount = Mount()


@dataclass(frozen=True)
class Head:
    """A head (rig): its eyes, each with its unit, camera and mount. Names are unique."""

    eyes: tuple[HeadEye, ...]

    def __post_init__(self) -> None:
        if not self.eyes:
            raise ConfigError("expected at least one eye", key="head.eyes")
        seen: set[str] = set()
        for i, eye in enumerate(self.eyes):
            if not isinstance(eye.name, str) or not eye.name:
                raise ConfigError(
                    f"expected a non-empty eye name, got {eye.name!r}", key=f"head.eyes[{i}].name"
                )
            if eye.name in seen:
                raise ConfigError(
                    f"expected a unique eye name, got {eye.name!r} twice",
                    key=f"head.eyes[{i}].name",
                )
            seen.add(eye.name)

    def eye(self, name: str) -> HeadEye:
        for e in self.eyes:
            if e.name == name:
                return e
        raise KeyError(f"no eye {name!r}; the head has {[e.name for e in self.eyes]}")


def paper_robot(plant: EyePlant, baseline_m: float = 0.2) -> Head:
    """The paper's robot: two units ``baseline_m`` apart on the head's Y axis (left at +Y),
    both resting forward."""
    half = 0.5 * float(baseline_m)
    return Head(
        (
            HeadEye("left", plant, Mount((0.0, half, 0.0))),
            HeadEye("right", plant, Mount((0.0, -half, 0.0))),
        )
    )


def chameleon_head(
    plant: EyePlant, spacing_m: float = 0.08, rest_deg: float = 80.0, forward_m: float = 0.02
) -> Head:
    """A chameleon head: two laterally placed eyes ``spacing_m`` apart, ``forward_m`` ahead
    of the head's centre, resting ``rest_deg`` to the left and to the right of forward (a
    little less than 90, so the two fields of pan overlap in front)."""
    half, az = 0.5 * float(spacing_m), math.radians(float(rest_deg))
    return Head(
        (
            HeadEye("left", plant, Mount((forward_m, half, 0.0), (az, 0.0))),
            HeadEye("right", plant, Mount((forward_m, -half, 0.0), (-az, 0.0))),
        )
    )
