"""Issue 27, class 2: every number on the command line goes through one typed helper
(:mod:`oculomotor.cli.common`), refused by argparse before any work, exit 2, naming the option;
a 400-digit count is refused too (no ``OverflowError``), and so is a scheduler address that is
not one. Every numeric option of every command is listed below, and a test fails when a
command grows one that is not."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from oculomotor.cli import build_parser, main
from oculomotor.cli.common import integer, positive_float, scheduler_address

ROOT = Path(__file__).resolve().parents[1]
S = str(ROOT / "scenarios" / "paper" / "accel-60.toml")
HUGE = "9" * 400
EMU = ["hw", S, "--ptu", "left=emulate,right=emulate"]

# (the command line before the option, the option, bad values)
CASES = [
    (["sweep", S], "--workers", ["0", "-1", HUGE, "two", "1.5"]),
    (["sweep", S], "--dask-local", ["0", "-1", HUGE]),
    (["sweep", S], "--repeat", ["0", "-1", HUGE]),
    (["report", S, "--out", "r"], "--workers", ["0", "-1", HUGE]),
    (["study", "search", "--out", "o"], "--workers", ["0", "-1"]),
    (["study", "search", "--out", "o"], "--directions", ["0", "-1", HUGE]),
    (["study", "search", "--out", "o"], "--dask-local", ["0", HUGE]),
    (["study", "search", "--out", "o"], "--scheduler", ["not a url"]),
    (["compile", S], "--workers", ["0", "-1"]),
    (["compile", S], "--max-regions", ["0", "-1", HUGE]),
    (["compile", S], "--max-n", ["-1", HUGE]),
    (["bench"], "--calls", ["0", "-1", HUGE]),
    (["detect", "0"], "--max-frames", ["0", "-1", HUGE]),
    (EMU, "--baud", ["0", "-9600", "nan", HUGE]),
    (EMU, "--duration", ["0", "-1", "nan", "inf", "1e400"]),
    (["emulate-ptu"], "--baud", ["0", "-9600", "nan", "inf"]),
    (["emulate-ptu"], "--time-scale", ["0", "-1", "nan", "inf", HUGE]),
    (["emulate-ptu"], "--fault", ["late=-1", "late=nan", "late=inf", "late=x"]),
    (["emulate-ptu"], "--seed", ["-1", "nan", "1.5", HUGE]),
    (["emulate-ptu"], "--replug-at", ["0", "-1", "nan", "inf"]),
    (["emulate-ptu"], "--replug-after", ["0", "-1", "nan", "inf"]),
    (["sweep", S], "--scheduler", ["not a url", "http://h:1", "host", "h:0", "h:99999", ""]),
    # issue 25: the options the grammar gave more commands
    (["run", S], "--dpi", ["0", "-1", "nan", "inf", "1e400"]),
    (EMU, "--dpi", ["0", "nan"]),
    (["report", S, "--out", "r"], "--dask-local", ["0", HUGE]),
    (["report", S, "--out", "r"], "--scheduler", ["not a url"]),
    (["study", "search", "--out", "o"], "--repeat", ["0", "-1", HUGE]),
]


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    """A value wrongly accepted must not leave its run's folders in the checkout."""
    monkeypatch.chdir(tmp_path)


@pytest.mark.parametrize(
    "prefix,option,value",
    [(p, o, v) for p, o, vs in CASES for v in vs],
    ids=lambda x: x if isinstance(x, str) and len(x) < 30 else None,
)
def test_a_bad_number_is_exit_2_naming_the_option(capsys, prefix, option, value):
    assert main([*prefix, f"{option}={value}"]) == 2
    err = capsys.readouterr().err
    assert f"argument {option}: " in err and "expected" in err, err
    assert "Traceback" not in err and "OverflowError" not in err
    assert len(err) < 2000  # the 400 digits are not echoed back


def _numeric_options() -> set[tuple[str, str]]:
    """(command, option) of every option whose type is one of the helpers (or a raw int or
    float, which this test refuses)."""
    found = set()
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        for a in p._actions:
            t = a.type
            if t in (int, float):
                found.add((name, f"raw {t.__name__}: {a.option_strings}"))
            elif getattr(t, "__name__", "") in ("integer", "number", "scheduler_address", "_fault"):
                found.add((name, a.option_strings[-1]))
    return found


def test_every_numeric_option_goes_through_a_helper_and_is_tested():
    tested = {(p[0], o) for p, o, _ in CASES}
    found = _numeric_options()
    assert not [f for f in found if f[1].startswith("raw")], found
    assert found == tested, (found - tested, tested - found)


def test_good_values_pass():
    assert integer(1, 10)("10") == 10 and integer(0, 5)(" 0 ") == 0
    assert positive_float(5.0)("2.5") == 2.5 and positive_float(1.0, zero=True)("0") == 0.0
    for address in ("tcp://127.0.0.1:8786", "127.0.0.1:8786", "tls://[::1]:8786",
                    "inproc://10.0.0.1/123/1", "scheduler.lan:8786"):  # fmt: skip
        assert scheduler_address(address) == address


def test_the_bound_is_named(capsys):
    assert main(["sweep", S, "--workers", "5000"]) == 2
    assert "from 1 to 1024, got '5000'" in capsys.readouterr().err
