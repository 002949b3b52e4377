"""One grammar for the ``oculomotor`` command: options meaning one thing have one name and
exist wherever they apply, every command has ``--json``, global options go anywhere, the help
is plain text, ``--version`` prints the version, the README's table of options is the
parser's, and a missing display for ``--spawn`` is bad input (exit 2, one line)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

import oculomotor
from oculomotor.cli import COMMANDS, build_parser, main, options_table
from oculomotor.errors import ConfigError
from oculomotor.pipeline import check_display

ROOT = Path(__file__).resolve().parents[1]

# a concept -> its one name, and the commands it applies to
CONCEPTS = {
    "cache": ("--cache", {"run", "hw", "sweep", "study", "report", "compile", "bench"}),
    "backend": ("--backend", {"run", "sweep", "study"}),
    "workers": ("--workers", {"sweep", "study", "report", "compile"}),
    "scheduler": ("--scheduler", {"sweep", "study", "report"}),
    "dask_local": ("--dask-local", {"sweep", "study", "report"}),
    "repeat": ("--repeat", {"sweep", "study"}),
    "figure": ("--figure", {"run", "hw"}),
    "dpi": ("--dpi", {"run", "hw"}),
    "trace": ("--trace", {"run", "hw"}),
    "rrd": ("--rrd", {"run", "hw"}),
    "spawn": ("--spawn", {"run", "hw"}),
    "json": ("--json", {c.name for c in COMMANDS}),
}


def _options() -> dict[str, dict[str, tuple[str, ...]]]:
    """command -> dest -> its option strings."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out: dict[str, dict[str, tuple[str, ...]]] = {}
    for name, p in sub.choices.items():
        out[name] = {}
        for a in p._actions:
            if a.option_strings:
                out[name].setdefault(a.dest, ())
                out[name][a.dest] += tuple(a.option_strings)
    return out


def test_options_meaning_one_thing_share_a_name_wherever_they_apply():
    options = _options()
    for dest, (name, commands) in CONCEPTS.items():
        for command in commands:
            assert dest in options[command], f"{command} has no {name}"
            assert options[command][dest][0] == name, (command, options[command][dest])
    # and one name never means two things: a dest's first name is the same in every command
    first: dict[str, set[str]] = {}
    for per in options.values():
        for dest, names in per.items():
            first.setdefault(dest, set()).add(names[0])
    assert {d: n for d, n in first.items() if len(n) > 1} == {}


def test_every_command_has_json():
    assert all("json" in per for per in _options().values())


def test_help_is_plain_text_and_version_prints_the_version(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "``" not in text and ":class:" not in text and ":mod:" not in text
    assert "exit codes" in text
    for command in COMMANDS:
        assert main([command.name, "--help"]) == 0
        assert "``" not in capsys.readouterr().out, command.name
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"oculomotor {oculomotor.__version__}"


def test_global_options_go_before_or_after_the_command():
    p = build_parser()
    for argv in (["--debug", "check", "x.toml"], ["check", "x.toml", "--debug"],
                 ["check", "--debug", "x.toml"]):  # fmt: skip
        assert p.parse_args(argv).debug is True, argv
    assert p.parse_args(["check", "x.toml"]).debug is False


def test_the_readme_lists_every_option_of_every_command():
    readme = (ROOT / "README.md").read_text()
    m = re.search(r"<!-- options -->\n(.*?)\n<!-- /options -->", readme, re.S)
    assert m is not None and m.group(1) == options_table()


def test_a_missing_display_is_bad_input(capsys):
    with pytest.raises(ConfigError, match="--spawn"):
        check_display({}, "linux")
    check_display({}, "darwin")  # (a display set and answering: the test below)
    import os

    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        pytest.skip("this machine has a display")
    scenario = ROOT / "scenarios" / "paper" / "accel-60.toml"
    assert main(["run", str(scenario), "--spawn"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "display" in err


def test_a_display_set_but_dead_is_bad_input_at_once(tmp_path, monkeypatch, capsys):
    """A $DISPLAY or $WAYLAND_DISPLAY with no server answering (an X server gone, a stale
    variable) fails fast with exit 2 and one line naming it, not after the run in a gRPC
    timeout; one that answers passes."""
    import socket
    import time

    free = next(n for n in range(90, 200) if not Path(f"/tmp/.X11-unix/X{n}").exists())
    for env in ({"DISPLAY": f":{free}"}, {"DISPLAY": f"unix:{free}.0"}, {"DISPLAY": "nohost"},
                {"WAYLAND_DISPLAY": "wayland-x", "XDG_RUNTIME_DIR": str(tmp_path)},
                {"WAYLAND_DISPLAY": "wayland-x"}):  # fmt: skip
        with pytest.raises(ConfigError, match=r"--spawn.*DISPLAY"):
            check_display(env, "linux")
    with socket.socket(socket.AF_UNIX) as server:  # a compositor that answers
        server.bind(str(tmp_path / "wayland-1"))
        server.listen()
        check_display({"WAYLAND_DISPLAY": "wayland-1", "XDG_RUNTIME_DIR": str(tmp_path)}, "linux")
        check_display({"WAYLAND_DISPLAY": str(tmp_path / "wayland-1"), "DISPLAY": f":{free}"},
                      "linux")  # fmt: skip
    with socket.socket() as server:  # an X server over TCP (ssh's forwarding: localhost:10)
        server.bind(("127.0.0.1", 0))
        server.listen()
        port = server.getsockname()[1]
        if port > 6000:
            check_display({"DISPLAY": f"127.0.0.1:{port - 6000}"}, "linux")
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.setenv("DISPLAY", f":{free}")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    scenario = ROOT / "scenarios" / "paper" / "accel-60.toml"
    t0 = time.monotonic()
    assert main(["run", str(scenario), "--spawn"]) == 2
    assert time.monotonic() - t0 < 10.0
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and f"$DISPLAY=':{free}'" in err, err


def test_hw_writes_the_figure_and_the_trace_a_run_writes(tmp_path, capsys):
    import json

    import pyarrow.parquet as pq

    scenario = ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml"
    trace, figure = tmp_path / "hw.parquet", tmp_path / "hw.svg"
    code = main(["hw", str(scenario), "--ptu", "left=emulate", "--duration", "1", "--json",
                 "--trace", str(trace), "--figure", str(figure)])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert code in (0, 1) and out["trace"] == str(trace) and out["figure"] == str(figure)
    # a row per tick run (a loaded machine may drop a frame it cannot run on time)
    ticks = out["hardware"]["ticks"]
    assert pq.read_table(trace).num_rows == ticks and ticks + out["hardware"]["dropped_frames"] == 30
    assert figure.read_bytes()[:5] in (b"<?xml", b"<svg ")
