"""Every shipped plant works with a shipped behaviour, and its searches cover its whole range.

- Conformance: each file in ``plants/`` has a shipped behaviour whose laws build on it (the
  problems, their robust invariant sets and the ``T_set``-in-pursuit check) and whose eye runs
  a scenario on it.
- Coverage, geometrically: the bound scan policy's views (the pinhole image at each fixation)
  contain every direction of the unit's range, on a 1 deg grid.
- Coverage, in the loop: a still target placed on a grid over the whole range is found (a
  detection) within one cycle of the policy, by an eye that starts scanning at rest.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.control.laws import build_laws
from oculomotor.models import kinematics as kin
from oculomotor.scenario import load_behavior, load_plant

ROOT = Path(__file__).resolve().parents[1]
# The shipped behaviour each shipped plant runs with.
PLANT_BEHAVIOR = {
    "ptu-d46-17.5-lab": "paper",
    "ptu-d46-17.5-lab-wide": "paper",
    "ptu-d46-17.5": "paper",
    "chameleon-eye": "chameleon",
}
# Explicit laws where the test suite has them built anyway; the online LPs elsewhere.
BACKEND = {"ptu-d46-17.5": "online"}


def _load(plant_name: str):
    plant = load_plant(ROOT / "plants" / f"{plant_name}.toml")
    behavior = load_behavior(ROOT / "behaviors" / f"{PLANT_BEHAVIOR[plant_name]}.toml")
    return plant, behavior


def _bound_policy(plant, behavior):
    laws = build_laws(plant, behavior.pursuit, behavior.saccade, backend="online")
    eye = oculomotor.Eye("x", behavior, laws, field_of_view_rad=plant.camera.field_of_view_rad)
    return eye.scan


def test_every_shipped_plant_has_a_behavior():
    assert {p.stem for p in (ROOT / "plants").glob("*.toml")} == set(PLANT_BEHAVIOR)
    assert set(PLANT_BEHAVIOR.values()) <= {p.stem for p in (ROOT / "behaviors").glob("*.toml")}


@pytest.mark.parametrize("plant_name", sorted(PLANT_BEHAVIOR))
def test_the_policy_sees_every_direction_of_the_range(plant_name):
    plant, behavior = _load(plant_name)
    policy = _bound_policy(plant, behavior)
    fixations = [policy.fixation("x", i) for i in range(len(policy.fixations))]
    cam = plant.camera
    pinhole = kin.Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad)
    pans = np.radians(np.arange(
        math.ceil(math.degrees(plant.pan.angle_min_rad)),
        math.floor(math.degrees(plant.pan.angle_max_rad)) + 1,
    ))  # fmt: skip
    tilts = np.radians(np.arange(
        math.ceil(math.degrees(plant.tilt.angle_min_rad)),
        math.floor(math.degrees(plant.tilt.angle_max_rad)) + 1,
    ))  # fmt: skip
    unseen = []
    for az in pans:
        for el in tilts:
            x, y, z = math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)
            if not any(
                pinhole.in_view(*kin.k_im_xyz(fp, ft, x, y, z)) for fp, ft in fixations
            ):
                unseen.append((round(math.degrees(az)), round(math.degrees(el))))
    assert not unseen, f"{plant_name}: {len(unseen)} directions never seen, e.g. {unseen[:5]}"


def _cycle_s(plant, behavior, fixations) -> float:
    """An upper bound on one cycle: each move at the rate/acceleration bound of its slower
    axis plus 0.3 s (servo lag, landing), then the dwell; from rest at (0, 0) to the first."""

    def move(axis, d):
        a, r = axis.max_accel_rad_s2, axis.max_rate_rad_s
        return 2 * math.sqrt(d / a) if d < r * r / a else d / r + r / a

    total, here = 0.0, (0.0, 0.0)
    for f in [*fixations, fixations[0]]:
        t = max(move(plant.pan, abs(f[0] - here[0])), move(plant.tilt, abs(f[1] - here[1])))
        total += t + 0.3 + behavior.scan.dwell_s
        here = f
    return total


def _scenario_text(plant_name: str, az: float, el: float, duration: float) -> str:
    return f"""
[scenario]
name = "cover"
duration_s = {duration:.3f}
seed = 1
[head]
plant = "{plant_name}"
behavior = "{PLANT_BEHAVIOR[plant_name]}"
[[head.eyes]]
name = "left"
start = "scan"
[[targets]]
name = "dot"
range_m = 3.0
[targets.azimuth]
kind = "still"
value_deg = {az:.4f}
[targets.elevation]
kind = "still"
value_deg = {el:.4f}
[expect]
min_saccades = 0
"""


@pytest.mark.parametrize("plant_name", sorted(PLANT_BEHAVIOR))
def test_a_still_target_anywhere_is_found_within_one_cycle(plant_name, tmp_path, default_law_cache):
    plant, behavior = _load(plant_name)
    policy = _bound_policy(plant, behavior)
    fixations = [policy.fixation("x", i) for i in range(len(policy.fixations))]
    cycle = _cycle_s(plant, behavior, fixations)
    inset = math.radians(1.0)
    grid = [
        (pan, tilt)
        for pan in np.linspace(plant.pan.angle_min_rad + inset, plant.pan.angle_max_rad - inset, 4)
        for tilt in (plant.tilt.angle_min_rad + inset, plant.tilt.angle_max_rad - inset)
    ]
    grid.append((0.5 * plant.pan.angle_max_rad, 0.0))
    backend = BACKEND.get(plant_name, "explicit")
    laws = None
    for pan, tilt in grid:
        path = tmp_path / f"{plant_name}.toml"
        path.write_text(_scenario_text(plant_name, math.degrees(pan), math.degrees(tilt), cycle))
        sc = oculomotor.load_scenario(path)
        if laws is None:
            laws = oculomotor.scenario_laws(sc, backend, stream=None)
        res = oculomotor.simulate(sc, laws=laws, stream=None)
        found = [t for t in res.transitions if t.cause in ("detected_track", "detected_far")]
        assert found, (plant_name, math.degrees(pan), math.degrees(tilt), cycle)
        assert found[0].time_s <= cycle
