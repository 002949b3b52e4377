"""Every shipped plant, behaviour and scenario file loads."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from oculomotor.automaton.config import Behavior
from oculomotor.models.head import EyePlant
from oculomotor.models.plant import AxisKind
from oculomotor.scenario import check_file
from oculomotor.scenario.model import Scenario

ROOT = Path(__file__).resolve().parents[1]
KINDS = {"plants": EyePlant, "behaviors": Behavior, "scenarios": Scenario}


def shipped(folder: str) -> list[Path]:
    return sorted((ROOT / folder).rglob("*.toml"))


CASES = [(folder, path) for folder in KINDS for path in shipped(folder)]


def test_plants_and_behaviors_are_shipped() -> None:
    assert shipped("plants"), "no plant files"
    assert shipped("behaviors"), "no behaviour files"


@pytest.mark.parametrize(
    ("folder", "path"), CASES, ids=[str(p.relative_to(ROOT)) for _, p in CASES]
)
def test_file_loads(folder: str, path: Path) -> None:
    obj = check_file(path)
    assert isinstance(obj, KINDS[folder])
    assert obj.source == str(path)


def test_shipped_plants_hold_the_documented_numbers() -> None:
    ptu = check_file(ROOT / "plants" / "ptu-d46-17.5.toml")
    assert isinstance(ptu, EyePlant)
    step = math.radians(185.1428 / 3600.0)
    assert ptu.pan.resolution_rad == pytest.approx(step)
    assert math.degrees(ptu.pan.angle_max_rad) == pytest.approx(158.9, abs=0.05)
    assert math.degrees(ptu.tilt.angle_min_rad) == pytest.approx(-46.6, abs=0.05)
    assert math.degrees(ptu.tilt.angle_max_rad) == pytest.approx(31.1, abs=0.05)
    assert math.degrees(ptu.pan.max_rate_rad_s) == pytest.approx(149.2, abs=0.05)
    assert math.degrees(ptu.tilt.max_accel_rad_s2) == pytest.approx(102.9, abs=0.05)
    assert ptu.pan.kind is AxisKind.VELOCITY_SERVO and ptu.tilt.time_constant_s == 0.05
    eye = check_file(ROOT / "plants" / "chameleon-eye.toml")
    assert isinstance(eye, EyePlant)
    assert eye.pan.kind is AxisKind.DOUBLE_INTEGRATOR and eye.pan.resolution_rad == 0.0
    assert eye.pan.angle_min_rad == pytest.approx(-math.pi / 2)
    assert eye.tilt.angle_max_rad == pytest.approx(math.pi / 4)
    assert eye.camera.fov_h_rad == pytest.approx(math.radians(60.0))
