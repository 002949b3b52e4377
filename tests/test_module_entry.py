"""``python -m oculomotor`` is the ``oculomotor`` command: the same version, the same exit
codes (a user whose venv's scripts are not on PATH types this first)."""

from __future__ import annotations

import subprocess
import sys

import oculomotor


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "oculomotor", *args], capture_output=True, text=True, timeout=120
    )


def test_python_dash_m_prints_the_version():
    done = _run("--version")
    assert done.returncode == 0, done.stderr
    assert oculomotor.__version__ in done.stdout


def test_python_dash_m_refuses_a_missing_scenario_with_exit_2():
    done = _run("check", "no-such-scenario.toml")
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert "no-such-scenario.toml" in done.stderr and "Traceback" not in done.stderr
