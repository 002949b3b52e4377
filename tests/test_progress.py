"""Progress a person believes, off a terminal too: on a terminal tqdm's bar, elsewhere (stderr
into a file, a CI log) plain lines, the first at once, then at most one every few seconds,
never a carriage return."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from oculomotor.progress import LOG_INTERVAL_S, LogBar, progress_bar

ROOT = Path(__file__).resolve().parents[1]


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_a_log_bar_writes_plain_lines_at_most_every_few_seconds():
    out, clock = io.StringIO(), Clock()
    bar = LogBar(out, "  sweep", total=100, unit=" runs", clock=clock)
    assert out.getvalue() == "  sweep: 0/100 runs (0 %), 0.0 s\n"  # at once
    for _ in range(100):
        clock.t += 0.5  # 50 s in all: 10 intervals
        bar.update(1)
    bar.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 1 + 50 / LOG_INTERVAL_S + 1
    assert lines[1] == "  sweep: 10/100 runs (10 %), 5.0 s, about 45 s left"
    assert lines[-1].startswith("  sweep: 100/100 runs (100 %), 50.0 s")


def test_progress_bar_is_tqdm_on_a_terminal_only():
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    from tqdm import tqdm

    assert isinstance(progress_bar(Tty(), desc="x", total=3), tqdm)
    assert isinstance(progress_bar(io.StringIO(), desc="x", total=3), LogBar)
    progress_bar(None, desc="x").update(1)  # silent


def test_a_run_with_stderr_in_a_file_logs_lines_not_redraws(tmp_path):
    log = tmp_path / "err.log"
    scenario = ROOT / "scenarios" / "paper" / "accel-60.toml"
    with log.open("w") as err:
        code = subprocess.call(
            [sys.executable, "-m", "oculomotor.cli", "run", str(scenario)],
            stdout=subprocess.DEVNULL,
            stderr=err,
            env=dict(os.environ, PYTHONPATH=str(ROOT)),
        )
    text = log.read_text()
    assert code == 0, text
    assert "\r" not in text and "simulating: 0/68 ticks" in text


def test_a_law_built_in_a_worker_reports_its_regions(tmp_path, monkeypatch):
    """The pool's bar shows regions found (a law count sat at 0/7 for 51 s): each worker
    puts (law, regions so far) on a queue the bar reads."""
    import queue

    import oculomotor
    from oculomotor.control import laws

    monkeypatch.setattr(laws.time, "monotonic", iter(range(0, 10_000, 1)).__next__)
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "accel-60.toml")
    q: queue.Queue = queue.Queue()
    b = sc.behavior
    assert (
        laws._build_in_worker(sc.plant, b.pursuit, b.saccade, "saccade-N1-pan", str(tmp_path), q)
        == "saccade-N1-pan"
    )
    got = [q.get_nowait() for _ in range(q.qsize())]
    assert got and all(label == "saccade-N1-pan" for label, _, _ in got)
    assert got[0] == ("saccade-N1-pan", "regions", 1)  # its first region at once
    assert got[-1] == ("saccade-N1-pan", "tree", 28)  # all its regions found


def _replayed(name: str, processes: int | None = None) -> tuple[float, dict[float, float]]:
    """A recorded build (tests/data/NAME) fed again to a BuildEstimate on its own clock: its
    length, and the total it said at 25, 50 and 75 % of it."""
    import json

    from oculomotor.control.build_eta import BuildEstimate

    rec = json.loads((ROOT / "tests" / "data" / name).read_text())
    clock = Clock()
    est = BuildEstimate([tuple(x) for x in rec["laws"]], processes or rec["processes"], clock)
    total, said, marks = rec["total_s"], {}, [0.25, 0.5, 0.75]
    for t, call, *args in rec["events"]:
        while marks and t > marks[0] * total:
            clock.t = marks[0] * total
            left = est.seconds_left()
            assert left is not None
            said[marks.pop(0)] = clock.t + left
        clock.t = t
        getattr(est, call)(*args)
    assert est.regions_found == est.regions_expected == 7240 and est.seconds_left() == 0.0
    return total, said


@pytest.mark.parametrize("name", ["build_events.json", "build_events_2.json"])
def test_the_first_builds_estimate_is_within_2x_from_a_quarter_of_the_way(name):
    """The default tuning's first build, as recorded twice on 2 busy cores (155 s, 146 s; the
    estimate's constants were set from the first): the total the estimate says at 25, 50 and
    75 % of the way (1.18x, 1.10x, 1.06x; 0.98x, 1.10x, 1.00x). The law count's estimate was
    12x off a quarter of the way."""
    total, said = _replayed(name)
    for mark, told in said.items():
        assert total / 1.5 <= told <= total * 1.5, (mark, told, total)
    assert abs(said[0.75] - total) <= abs(said[0.25] - total)  # it converges


def test_the_estimate_lays_the_work_left_out_on_the_processes():
    """One process left at work is not two: with one law running and none waiting, the time
    left is that law's, whatever the processes; laws waiting go to the first one free."""
    from oculomotor.control.build_eta import BuildEstimate

    clock = Clock()
    laws = [("big", "saccade", 3), ("small", "saccade", 1)]
    two = BuildEstimate(laws, 2, clock)
    one = BuildEstimate(laws, 1, clock)
    for est in (two, one):
        est.report("big", "regions", 1)
        est.report("small", "regions", 1)
    clock.t = 10.0
    for est in (two, one):
        est.report("big", "regions", 1147)  # half its expected 2294
        est.report("small", "tree", 28)
        est.ended("small")
    a, b = two.seconds_left(), one.seconds_left()
    assert a is not None and b is not None and a == pytest.approx(b)
    assert two.regions_expected == 2294 + 28 and two.regions_found == 1147 + 28


def test_the_pool_bar_gives_no_estimate_from_a_law_count():
    out, clock = io.StringIO(), Clock()
    bar = LogBar(out, "building", total=7, unit=" laws", clock=clock, eta=False)
    clock.t = 10.0
    bar.update(2)
    assert "left" not in out.getvalue()


_COMPILE_ONE_KERNEL = """
import numpy as np
from oculomotor.control.explicit import _fastloc
H = np.eye(2); h = np.ones(2)
assert _fastloc._holds(H, h, 0, 2, np.zeros(2), 0.0)
assert _fastloc._holds(H, h, 0, 2, np.zeros(2), 0.0)  # compiled once: no second line
"""


def test_a_first_numba_compile_says_so_once_and_a_cached_kernel_says_nothing(tmp_path):
    """A fresh machine compiles the kernels on their first call (34 s before the first
    ``oculomotor detect`` printed anything): one line says so; the same kernel loaded from
    numba's disk cache next time writes nothing."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_CACHE_DIR=str(tmp_path))

    def stderr() -> str:
        done = subprocess.run(
            [sys.executable, "-c", _COMPILE_ONE_KERNEL], env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        return done.stderr

    first = stderr().splitlines()
    notices = [line for line in first if "compiling numba kernels" in line]
    assert notices == [
        "  compiling numba kernels (oculomotor.control.explicit._fastloc._holds) for their "
        "first use on this machine: seconds to a minute, once (numba's disk cache keeps them)"
    ], first
    assert "compiling" not in stderr()  # from the cache now


def _on_a_pty_without_a_size(
    argv: list[str], until: str | None = None, within_s: float = 120.0
) -> tuple[int, str]:
    """Run ``argv`` with stdin, stdout and stderr on a new pty whose window size is never set
    (0 x 0, as ``docker exec -t`` and some CI runners give); its exit code and all it wrote
    (``until``: ended by SIGTERM once it has written this, or ``within_s`` have passed)."""
    import fcntl
    import pty
    import select
    import signal
    import struct
    import termios
    import time

    master, slave = pty.openpty()
    assert struct.unpack("HHHH", fcntl.ioctl(slave, termios.TIOCGWINSZ, b"\0" * 8))[:2] == (0, 0)
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, env=env)
    os.close(slave)
    chunks: list[bytes] = []
    t0 = time.monotonic()
    while True:
        text = b"".join(chunks).decode("utf-8", "replace")
        if until is not None and (until in text or time.monotonic() - t0 > within_s):
            proc.send_signal(signal.SIGTERM)
            until = None
        ready, _, _ = select.select([master], [], [], 0.05)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:  # the other end closed
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    os.close(master)
    return proc.wait(), b"".join(chunks).decode("utf-8", "replace")


def test_a_pty_without_a_window_size_draws_the_bar_and_the_table():
    """tqdm sizes its bar from the terminal: on a pty that gives 0 columns it drew nothing (a
    first build showed nothing for 110 s). The bar is now drawn 80 wide, and the summary
    table whole."""
    scenario = ROOT / "scenarios" / "paper" / "accel-60.toml"
    code, text = _on_a_pty_without_a_size([sys.executable, "-m", "oculomotor.cli", "run",
                                           str(scenario)])  # fmt: skip
    assert code == 0, text
    redraws = [part for line in text.split("\n") for part in line.split("\r") if part.strip()]
    bars = [part for part in redraws if "simulating" in part]
    assert bars and "68/68" in bars[-1], text
    assert all(len(part) <= 80 for part in bars), bars
    assert "PASSED" in text and "accel-60" in text, text  # the summary, after the bar


def test_the_first_builds_bar_is_up_before_any_law_is_built_in_a_file_and_on_a_pty(tmp_path):
    """From an empty cache, the build's bar is written as the pool starts, before any law has
    a region, redirected into a file and on a pty without a size (on a pty it once showed
    nothing for 110 s, and a law count sat at 0/7 for 51 s). Measured: up 3.6 s after the
    command started at a load of 5 on 2 cores (imports and the LPs' set-up before it); the
    time is not asserted here, where other work's share of the cores sets it (imports alone
    took 21 s at a load of 10)."""
    import signal
    import time

    scenario = ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml"
    argv = [sys.executable, "-m", "oculomotor.cli", "compile", str(scenario), "--workers", "2"]
    log = tmp_path / "err.log"
    with log.open("w") as err:
        t0 = time.monotonic()
        proc = subprocess.Popen([*argv, "--cache", str(tmp_path / "file")], stdout=err,
                                stderr=err, env=dict(os.environ, PYTHONPATH=str(ROOT)))  # fmt: skip
        while "building 7 laws on 2 processes" not in log.read_text():
            assert time.monotonic() - t0 < 120.0, log.read_text()  # a hang, not a slow start
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait() == 143
    bar = next(line for line in log.read_text().splitlines() if "building 7 laws" in line)
    assert bar == "  building 7 laws on 2 processes: 0/7 laws (0 %), 0.0 s", bar
    code, text = _on_a_pty_without_a_size([*argv, "--cache", str(tmp_path / "pty")],
                                          until="building 7 laws")  # fmt: skip
    assert "building 7 laws on 2 processes: 0/7 laws [00:00]" in text and code == 143, text
