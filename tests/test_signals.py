"""Issue 27, class 6: signals handled from the first instruction to the last.

Ctrl-C is exit 130 and SIGTERM 143 wherever they come, with one line saying truthfully what
was written complete; a second Ctrl-C changes nothing; the worker processes of a law build
or a sweep end with their command, also after ``kill -9`` of it (no orphans within 5 s).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from oculomotor.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "accel-60.toml"
ENV = dict(os.environ, PYTHONPATH=str(ROOT))
ORPHAN_S = 5.0


def _start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "oculomotor.cli", *args],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a shell job has
    )


def _workers(proc: subprocess.Popen, n: int = 1, timeout: float = 120.0) -> list[psutil.Process]:
    """The command's child processes, once ``n`` of them run (a law build on a pool)."""
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = [k for k in parent.children(recursive=True) if "python" in k.name().lower()]
        if len(kids) >= n:
            time.sleep(1.0)  # let them start building (past their imports)
            return parent.children(recursive=True)
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    proc.kill()
    _out, err = proc.communicate()
    pytest.fail(f"no worker processes appeared (exit {proc.returncode}): {err[-2000:]}")


def _alive(procs: list[psutil.Process]) -> list[psutil.Process]:
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def _none_outlive(procs: list[psutil.Process]) -> None:
    deadline = time.monotonic() + ORPHAN_S
    while _alive(procs) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = _alive(procs)
    for p in left:
        p.kill()
    assert not left, f"{len(left)} worker(s) outlived their command by {ORPHAN_S} s"


def _run_building(tmp_path: Path) -> list[str]:
    cache = tmp_path / "empty-cache"
    cache.mkdir()
    return ["run", str(SCENARIO), "--cache", str(cache)]


def _sweep_building(tmp_path: Path) -> list[str]:
    cache = tmp_path / "empty-cache"
    cache.mkdir()
    return [
        "sweep", str(SCENARIO), "--param", "targets[0].range_m=2,3", "--backend", "explicit",
        "--workers", "2", "--cache", str(cache), "--out", str(tmp_path / "s.parquet"),
    ]  # fmt: skip


@pytest.mark.parametrize("command", [_run_building, _sweep_building], ids=["run", "sweep"])
def test_kill_9_during_the_law_build_leaves_no_orphans(command, tmp_path):
    proc = _start(command(tmp_path))
    workers = _workers(proc, n=2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()  # (not communicate: orphans would hold its pipes open)
    try:
        _none_outlive(workers)
    finally:
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
    ids=["SIGTERM", "SIGINT"],
)
def test_a_signal_during_the_law_build_ends_command_and_workers(tmp_path, sig, code, word):
    proc = _start(_run_building(tmp_path))
    workers = _workers(proc, n=2)
    os.killpg(proc.pid, sig)  # to the group, as a terminal's Ctrl-C is
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err[-2000:]
    assert f"{word}; nothing was written as complete" in err
    assert "Traceback" not in err, err[-3000:]
    _none_outlive(workers)
    assert not list((tmp_path / "empty-cache").glob("*.tmp.npz"))


def test_two_quick_ctrl_cs_are_still_130(tmp_path):
    proc = _start(_run_building(tmp_path))
    workers = _workers(proc, n=2)
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    _none_outlive(workers)


@pytest.mark.parametrize("delay_s", [0.2, 0.5, 1.0])
def test_ctrl_c_in_the_first_second_is_130_without_a_traceback(tmp_path, delay_s):
    proc = _start(_run_building(tmp_path))
    time.sleep(delay_s)
    os.killpg(proc.pid, signal.SIGINT)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (proc.returncode, err[-2000:])
    assert "Traceback" not in err, err[-3000:]


def test_the_message_names_what_was_written_complete(tmp_path, monkeypatch, capsys):
    """Ctrl-C while the figure is drawn, after the trace was renamed into place: the trace is
    named as complete, and nothing else."""
    import oculomotor.viz.figures as figures

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "plot_run", interrupted)
    trace, png = tmp_path / "t.parquet", tmp_path / "f.png"
    short = tmp_path / "s.toml"
    short.write_text(SCENARIO.read_text().replace("duration_s = 2.25", "duration_s = 0.3"))
    code = main(["run", str(short), "--trace", str(trace), "--png", str(png)])
    err = capsys.readouterr().err
    assert code == 130
    assert trace.is_file() and not png.exists()
    assert f"written complete before it: {trace}; nothing else was" in err, err


_POOL_THEN_CTRL_C = """
import os, signal, sys, time
from oculomotor.children import worker_pool
with worker_pool(2) as pool:
    futures = [pool.submit(int) for _ in range(2)]  # both workers exist, starting up
    time.sleep(float(sys.argv[1]))  # into their imports
    try:
        os.killpg(os.getpgid(0), signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
        time.sleep(5)
    except KeyboardInterrupt:
        time.sleep(1.5)  # what a worker does with it has time to show
        os._exit(130)
"""


def test_a_ctrl_c_while_the_workers_start_up_prints_no_traceback():
    """The group's Ctrl-C right as the pool has spawned its workers, while they are still
    interpreters starting up (before any initializer of theirs runs): the workers were born
    ignoring it, so none prints a KeyboardInterrupt traceback, and the parent takes it."""
    for delay_s in ("0.05", "0.15", "0.3"):
        done = subprocess.run(
            [sys.executable, "-c", _POOL_THEN_CTRL_C, delay_s],
            env=ENV,
            capture_output=True,
            text=True,
            timeout=120,
            start_new_session=True,
        )
        assert done.returncode == 130, (done.returncode, done.stderr[-2000:])
        assert "Traceback" not in done.stderr, done.stderr[-3000:]
