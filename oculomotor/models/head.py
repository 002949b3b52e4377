"""A head: its eyes, each a pan-tilt unit (two axes) with a camera, placed by a mount."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from oculomotor import values
from oculomotor.errors import ConfigError
from oculomotor.models import geometry
from oculomotor.models.geometry import Rows, frame_rows
from oculomotor.models.plant import AxisPlant


@dataclass(frozen=True)
class CameraSpec:
    """Frame rate and pinhole geometry of each eye's camera."""

    frame_rate_hz: float
    width_px: int
    height_px: int
    fov_h_rad: float

    def __post_init__(self) -> None:
        values.FRAME_RATE.check(self.frame_rate_hz)
        values.WIDTH.check(self.width_px)
        values.HEIGHT.check(self.height_px)
        values.FOV_H.check(self.fov_h_rad)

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
        pos = _numbers(self.position_m, values.EYE_POSITION)
        rest = _numbers(self.rest_rad, values.EYE_REST)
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


def _numbers(value: object, declared: values.Value) -> tuple[float, ...]:
    """``value`` (any sequence of numbers) checked against its declaration, as floats."""
    items = tuple(value) if isinstance(value, Iterable) and not isinstance(value, str) else value
    return tuple(float(x) for x in declared.check(items))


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
