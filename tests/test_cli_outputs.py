"""Issue 27, class 1: one rule for every output option (:mod:`oculomotor.outputs`).

Each refusal comes before any work (the laws are never built: a run that got that far would
take seconds; these take none and write nothing), exits 2 and names the option. A closed or
full stdout is one line on stderr and exit 2, never a traceback.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from oculomotor.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "accel-60.toml"


@pytest.fixture(autouse=True)
def no_work(monkeypatch):
    """Any run that gets past the output check fails the test loudly (the check comes first)."""
    import oculomotor.pipeline as pipeline

    def boom(self):
        raise AssertionError("the laws were built before the outputs were checked")

    monkeypatch.setattr(pipeline.RunPlan, "laws", boom)


def _refused(argv, capsys, option, *words):
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert option in err and "Traceback" not in err and "internal error" not in err, err
    for w in words:
        assert w in err, (w, err)
    return err


def run(*extra):
    return ["run", str(SCENARIO), *extra]


@pytest.mark.parametrize("option", ["--trace", "--rrd", "--png"])
def test_a_directory_is_refused(tmp_path, capsys, option):
    name = {"--trace": "t.parquet", "--rrd": "r.rrd", "--png": "f.png"}[option]
    (tmp_path / name).mkdir()
    _refused(run(option, str(tmp_path / name)), capsys, option, "a folder")


@pytest.mark.parametrize("option,name", [("--trace", "t.parquet"), ("--rrd", "r.rrd"),
                                         ("--png", "f.png")])  # fmt: skip
def test_a_missing_parent_is_refused_the_same_way_everywhere(tmp_path, capsys, option, name):
    _refused(run(option, str(tmp_path / "no" / name)), capsys, option, "folders are not created")
    assert not (tmp_path / "no").exists()  # --png used to create it


def test_the_scenario_itself_is_never_overwritten(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    shutil.copy(SCENARIO, scenario)
    before = scenario.read_bytes()
    assert main(["run", str(scenario), "--trace", str(scenario)]) == 2
    assert "--trace" in capsys.readouterr().err
    # a scenario whose name has the output's suffix: the input rule, not the suffix, refuses
    renamed = tmp_path / "s.rrd"
    shutil.copy(SCENARIO, renamed)
    _refused(["run", str(renamed), "--rrd", str(renamed)], capsys, "--rrd", "input file")
    assert scenario.read_bytes() == before and renamed.read_bytes() == before


def test_two_outputs_sharing_a_path_are_refused(tmp_path, capsys):
    # the suffixes keep --trace, --rrd and --png apart by name; a link makes them one file
    (tmp_path / "t.parquet").write_bytes(b"")
    (tmp_path / "r.rrd").symlink_to(tmp_path / "t.parquet")
    err = _refused(
        run("--trace", str(tmp_path / "t.parquet"), "--rrd", str(tmp_path / "r.rrd")),
        capsys,
        "--rrd",
        "--trace also writes",
    )
    assert "r.rrd" in err


def test_two_outputs_sharing_a_path_through_the_rule(tmp_path):
    from oculomotor.errors import ConfigError
    from oculomotor.outputs import Output, check_outputs

    with pytest.raises(ConfigError, match=r"--rrd.*--trace also writes"):
        check_outputs([Output("--trace", tmp_path / "x"), Output("--rrd", tmp_path / "x")])


def test_a_partial_left_as_a_directory_is_refused_up_front(tmp_path, capsys):
    (tmp_path / "t.parquet.partial").mkdir()
    _refused(run("--trace", str(tmp_path / "t.parquet")), capsys, "--trace", ".partial")


@pytest.mark.parametrize("path", ["/proc/x.parquet", "/proc/self/t.parquet"])
def test_an_unwritable_place_is_exit_2_with_the_reason(capsys, path):
    err = _refused(run("--trace", path), capsys, "--trace", "cannot write in")
    assert ":" in err.split("cannot write in", 1)[1]  # the system's reason follows


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_a_read_only_folder_is_exit_2(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        _refused(run("--rrd", str(ro / "r.rrd")), capsys, "--rrd", "Permission denied")
    finally:
        ro.chmod(0o755)


@pytest.mark.parametrize(
    "option,name",
    [("--trace", "t.csv"), ("--trace", "t"), ("--rrd", "r.parquet"), ("--png", "f.jpg")],
)
def test_suffixes_are_checked(tmp_path, capsys, option, name):
    _refused(run(option, str(tmp_path / name)), capsys, option, "expected a name ending in")


def test_an_empty_path_and_a_device_are_refused(capsys):
    _refused(run("--trace", ""), capsys, "--trace", "expected a path")
    _refused(run("--rrd", "/dev/full"), capsys, "--rrd")
    # a device with the right suffix: never renamed over
    assert main(["chart", "--out", "/dev/null"]) == 2
    assert "--out" in capsys.readouterr().err


def test_chart_out_follows_the_rule(tmp_path, capsys):
    (tmp_path / "d.mmd").mkdir()
    _refused(["chart", "--out", str(tmp_path / "d.mmd")], capsys, "--out", "a folder")
    _refused(["chart", "--format", "dot", "--out", str(tmp_path / "x.svg")], capsys, "--out")
    assert main(["chart", "--out", str(tmp_path / "eye.mmd")]) == 0
    assert (tmp_path / "eye.mmd").read_text().startswith("stateDiagram")


def test_sweep_out_follows_the_rule(tmp_path, capsys):
    _refused(["sweep", str(SCENARIO), "--out", str(tmp_path / "s.csv")], capsys, "--out")
    _refused(["sweep", str(SCENARIO), "--out", str(tmp_path / "no" / "s.parquet")], capsys,
             "--out", "folders are not created")  # fmt: skip
    (tmp_path / "s.parquet.partial.jsonl").mkdir()
    _refused(["sweep", str(SCENARIO), "--out", str(tmp_path / "s.parquet")], capsys, "--out")


def test_study_and_report_out_follow_the_rule(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    _refused(["study", "search", "--out", str(tmp_path / "file")], capsys, "--out", "a file")
    _refused(["study", "search", "--out", str(tmp_path / "a" / "b")], capsys, "--out")
    _refused(["report", str(SCENARIO), "--out", str(tmp_path / "a" / "b")], capsys, "--out")
    assert not (tmp_path / "a").exists()


def test_hw_rrd_follows_the_rule(tmp_path, capsys):
    _refused(["hw", str(SCENARIO), "--ptu", "left=emulate,right=emulate", "--rrd",
              str(tmp_path)], capsys, "--rrd", "a folder")  # fmt: skip


@pytest.mark.parametrize("argv", [["check", str(SCENARIO)], ["chart"]])
def test_a_full_stdout_is_one_line_and_exit_2(argv):
    with open("/dev/full", "w") as full:
        p = subprocess.run(
            [sys.executable, "-m", "oculomotor.cli", *argv],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            timeout=60,
        )
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        "error: cannot print the output: No space left on device"
    ]


def test_a_closed_stdout_is_one_line_and_exit_2():
    code = (
        "import os, sys; os.close(1); sys.stdout = None\n"
        "from oculomotor.cli import main\n"
        f"sys.exit(main(['check', {str(SCENARIO)!r}]))"
    )
    p = subprocess.run(
        [sys.executable, "-c", code],
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=60,
    )
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == ["error: cannot print the output: stdout is closed"]
