"""Issue 27, class 3: plant, behaviour and scenario files are read by one reader
(``oculomotor.scenario.loader._read``) that takes regular files only, asked of ``os.stat``
before anything is opened (a FIFO with no writer used to hang for ever, ``/dev/zero`` ended in
a ``MemoryError``), and reads at most one byte over the 1 MB limit."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.scenario import load_scenario
from oculomotor.scenario.loader import MAX_FILE_BYTES

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "accel-60.toml"


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "s.toml"
    os.mkfifo(path)
    return path


def test_a_fifo_with_no_writer_is_refused_not_waited_on(fifo):
    # in a child with a timeout: a hang fails the test instead of stopping the suite
    p = subprocess.run(
        [sys.executable, "-m", "oculomotor.cli", "run", str(fifo)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=60,
    )
    assert p.returncode == 2
    assert str(fifo) in p.stderr and "expected a regular TOML file, got a FIFO" in p.stderr


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
@pytest.mark.parametrize("command", ["run", "check", "sweep"])
def test_devices_are_refused(capsys, device, command):
    assert main([command, device]) == 2
    err = capsys.readouterr().err
    assert device in err and "got a device" in err and "MemoryError" not in err


def test_a_folder_is_refused(tmp_path, capsys):
    assert main(["check", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "got a folder" in err


def test_a_plant_named_by_a_scenario_is_read_the_same_way(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    shutil.copy(SCENARIO, scenario)
    text = scenario.read_text()
    plant_line = next(line for line in text.splitlines() if line.startswith("plant"))
    os.mkfifo(tmp_path / "fifo-plant.toml")
    scenario.write_text(text.replace(plant_line, 'plant = "fifo-plant.toml"'))
    # refused by name (the search takes regular files only), never opened
    with pytest.raises(ConfigError, match="fifo-plant.toml"):
        load_scenario(scenario)


def test_the_limit_is_enforced_while_reading(tmp_path, monkeypatch):
    """A file reported small by ``os.stat`` that grows (or a procfs-like file reporting 0
    bytes) is read to the limit plus one byte, never whole."""
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (MAX_FILE_BYTES * 3))
    asked: list[int] = []
    real_open = open

    class Counting:
        def __init__(self, f):
            self.f = f

        def read(self, n=-1):
            asked.append(n)
            return self.f.read(n)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

    import oculomotor.scenario.loader as loader

    monkeypatch.setattr(loader, "open", lambda p, m: Counting(real_open(p, m)), raising=False)
    with pytest.raises(ConfigError, match=f"at most {MAX_FILE_BYTES} bytes") as exc:
        load_scenario(big)
    assert str(big) in str(exc.value)
    assert asked == [MAX_FILE_BYTES + 1]


def test_a_file_at_the_limit_is_read(tmp_path):
    text = SCENARIO.read_bytes()
    padded = tmp_path / "s.toml"
    shutil.copy(SCENARIO, padded)  # the plant and behaviour are found by name beside or shipped
    padded.write_bytes(text + b"#" * (MAX_FILE_BYTES - len(text)))
    assert load_scenario(padded).name
    padded.write_bytes(text + b"#" * (MAX_FILE_BYTES - len(text) + 1))
    with pytest.raises(ConfigError, match="at most"):
        load_scenario(padded)


def test_report_skips_a_fifo_in_its_folder(tmp_path, fifo):
    from oculomotor.research.report import scenario_files

    shutil.copy(SCENARIO, tmp_path / "a.toml")
    assert scenario_files(tmp_path) == [tmp_path / "a.toml"]
