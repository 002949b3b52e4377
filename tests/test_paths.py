"""Where plant, behaviour and scenario files are found: a scenario anywhere names the shipped
plants and behaviours by bare name, ``$OCULOMOTOR_PATH`` overrides them, the scenario's own
folders override both, and a miss says everywhere it looked."""

from __future__ import annotations

import dataclasses
import os
import shutil
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from oculomotor.errors import ConfigError
from oculomotor.scenario import (
    check_file,
    load_behavior,
    load_plant,
    load_scenario,
    resolve_reference,
    shipped_dir,
    shipped_files,
)
from oculomotor.scenario.paths import ENV_VAR

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = ROOT / "scenarios" / "paper" / "accel-60.toml"
PLANT, BEHAVIOR = "ptu-d46-17.5-lab", "paper"
LOADERS: dict[str, Callable[[Path], object]] = {
    "plants": load_plant,
    "behaviors": load_behavior,
    "scenarios": load_scenario,
}


@pytest.fixture(autouse=True)
def no_search_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)


def scenario_in(folder: Path) -> Path:
    """The template scenario (plant and behaviour by bare name) copied into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    text = TEMPLATE.read_text()
    assert f'plant = "{PLANT}"' in text and f'behavior = "{BEHAVIOR}"' in text
    return Path(shutil.copy(TEMPLATE, folder / "s.toml"))


def renamed_copy(kind: str, name: str, dest: Path, new_name: str) -> Path:
    """The shipped ``<kind>/<name>.toml`` copied to ``dest`` with its ``name`` key changed, so a
    test can tell which file was loaded."""
    src = ROOT / kind / f"{name}.toml"
    old = tomllib.loads(src.read_text())[kind.removesuffix("s")]["name"]
    dest.parent.mkdir(parents=True, exist_ok=True)
    text = src.read_text()
    assert text.count(f'name = "{old}"') == 1
    dest.write_text(text.replace(f'name = "{old}"', f'name = "{new_name}"'))
    return dest


def shipped(kind: str, name: str) -> Path:
    return Path(str(shipped_dir(kind) / f"{name}.toml"))


def plant_of(scenario: object) -> Any:
    """The scenario's plant, found by its type (whatever the field is called)."""
    kind = type(load_plant(shipped("plants", PLANT)))
    assert dataclasses.is_dataclass(scenario)
    (plant,) = (
        v for f in dataclasses.fields(scenario) if isinstance(v := getattr(scenario, f.name), kind)
    )
    return plant


def test_a_scenario_anywhere_finds_the_shipped_files(tmp_path: Path) -> None:
    scen = scenario_in(tmp_path / "elsewhere")
    sc = load_scenario(scen)
    assert sc.source == str(scen)
    assert plant_of(sc).source == str(shipped("plants", PLANT))
    assert sc.behavior.source == str(shipped("behaviors", BEHAVIOR))
    assert (
        Path(plant_of(sc).source).read_bytes() == (ROOT / "plants" / f"{PLANT}.toml").read_bytes()
    )
    assert resolve_reference("plants", PLANT, scen) == shipped("plants", PLANT)


def test_search_path_beats_the_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    scen = scenario_in(tmp_path / "elsewhere")
    lib, flat = tmp_path / "lib", tmp_path / "flat"
    renamed_copy("plants", PLANT, lib / "plants" / f"{PLANT}.toml", "from-lib")
    renamed_copy("plants", PLANT, lib / f"{PLANT}.toml", "from-lib-flat")
    renamed_copy("behaviors", BEHAVIOR, flat / f"{BEHAVIOR}.toml", "from-flat")
    entries = [str(tmp_path / "missing"), "", str(lib), str(flat)]
    monkeypatch.setenv(ENV_VAR, os.pathsep.join(entries))
    sc = load_scenario(scen)
    # <entry>/<kind>/NAME.toml before <entry>/NAME.toml; entries in order, empty ones skipped.
    assert plant_of(sc).source == str(lib / "plants" / f"{PLANT}.toml")
    assert plant_of(sc).name == "from-lib"
    assert sc.behavior.source == str(flat / f"{BEHAVIOR}.toml")
    assert sc.behavior.name == "from-flat"
    (lib / "plants" / f"{PLANT}.toml").unlink()
    assert plant_of(load_scenario(scen)).name == "from-lib-flat"


def test_the_scenarios_folders_beat_the_search_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scen = scenario_in(tmp_path / "project" / "scenarios" / "deep")
    own = renamed_copy("plants", PLANT, tmp_path / "project" / "plants" / f"{PLANT}.toml", "own")
    renamed_copy("plants", PLANT, tmp_path / "lib" / "plants" / f"{PLANT}.toml", "from-lib")
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "lib"))
    sc = load_scenario(scen)
    assert plant_of(sc).source == str(own) and plant_of(sc).name == "own"
    assert sc.behavior.source == str(shipped("behaviors", BEHAVIOR))  # none nearer


def test_a_path_reference_is_relative_to_the_scenario_or_absolute(tmp_path: Path) -> None:
    scen = scenario_in(tmp_path / "a" / "b")
    plant = renamed_copy("plants", PLANT, tmp_path / "mine.toml", "mine")
    assert resolve_reference("plants", "../../mine.toml", scen).resolve() == plant
    assert resolve_reference("plants", str(plant), scen) == plant
    with pytest.raises(ConfigError) as info:
        resolve_reference("plants", "sub/ptu-d46-17.5-lab", scen)  # a path: never shipped
    assert "(shipped)" not in str(info.value)
    assert str(tmp_path / "a" / "b" / "sub" / "ptu-d46-17.5-lab") in str(info.value)


def test_a_missing_name_lists_every_place_tried(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scen = scenario_in(tmp_path / "elsewhere")
    scen.write_text(scen.read_text().replace(f'plant = "{PLANT}"', 'plant = "nope"'))
    lib, gone = tmp_path / "lib", tmp_path / "gone"
    lib.mkdir()
    monkeypatch.setenv(ENV_VAR, os.pathsep.join([str(lib), str(gone)]))
    with pytest.raises(ConfigError) as info:
        load_scenario(scen)
    err, msg = info.value, str(info.value)
    assert err.key == "head.plant" and err.file == str(scen)
    assert "key 'head.plant'" in msg and "plant file 'nope' not found; tried: " in msg
    tried = [
        tmp_path / "elsewhere" / "plants" / "nope.toml",
        tmp_path / "plants" / "nope.toml",
        Path(tmp_path.anchor) / "plants" / "nope.toml",
        lib / "plants" / "nope.toml",
        lib / "nope.toml",
    ]
    for place in tried:
        assert str(place) in msg, place
    assert f"{shipped('plants', 'nope')} (shipped)" in msg
    assert f"${ENV_VAR} entry {gone} does not exist" in msg
    assert f"shipped plants: chameleon-eye, ptu-d46-17.5, {PLANT}" in msg


def test_an_unset_search_path_is_said(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=rf"\${ENV_VAR} is not set") as info:
        resolve_reference("behaviors", "nope", scenario_in(tmp_path))
    assert info.value.key == "head.behavior"
    shipped = (
        "shipped behaviors: chameleon, chameleon-head, chameleon-head-belief, "
        f"chameleon-head-human, chameleon-head-owl, {BEHAVIOR}, paper-belief, paper-chameleon"
    )
    assert shipped in str(info.value)


def test_shipped_files_are_the_checkouts_and_all_load() -> None:
    assert sorted(p.name for p in shipped_files("plants")) == [
        "chameleon-eye.toml",
        f"{PLANT}-wide.toml",
        f"{PLANT}.toml",
        "ptu-d46-17.5.toml",
    ]
    for kind, load in LOADERS.items():
        files = shipped_files(kind)
        on_disk = sorted((ROOT / kind).rglob("*.toml"))
        assert [p.relative_to(Path(str(shipped_dir(kind)))) for p in files] == [
            p.relative_to(ROOT / kind) for p in on_disk
        ], kind
        for path in files:
            obj = check_file(path)
            assert type(obj) is type(load(path)), path
            assert getattr(obj, "source", None) == str(path)


def test_unknown_kind() -> None:
    with pytest.raises(ValueError, match="kind must be one of"):
        shipped_dir("widgets")
    with pytest.raises(ValueError, match="kind must be one of"):
        resolve_reference("scenarios", "x", "s.toml")


def test_pyproject_lists_every_package() -> None:
    """pyproject.toml lists its packages (``packages.find`` cannot add the data packages), so a
    new sub-package of oculomotor must be added there, or the wheel would lack it."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    code = {
        ".".join(d.relative_to(ROOT).parts)
        for d in [ROOT / "oculomotor", *(ROOT / "oculomotor").rglob("*")]
        if d.is_dir() and d.name != "__pycache__" and any(d.glob("*.py"))
    }
    data = {f"oculomotor._shipped.{kind}" for kind in LOADERS}
    assert sorted(config["packages"]) == sorted(code | data)
    assert config["package-dir"] == {f"oculomotor._shipped.{k}": k for k in LOADERS}
