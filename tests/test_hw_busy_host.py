"""A hardware run on a host whose cores are busy with other work: the run asks for real-time
scheduling (:mod:`oculomotor.hw.priority`) and says what it got, puts the caller's policy back
afterwards, and its laws are warm before the first frame (no solver build or kernel load in
a frame, :func:`oculomotor.control.law.warm_laws`).

Without these, the CI's two-unit run failed twice: a saccade's first frame paid 30 ms of
solver builds and kernel loads, and on busy cores the frames' commands went out late; each
left the units off the laws' plan, and the saccades then missed."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from oculomotor.cli import main
from oculomotor.control.law import reset_laws, warm_laws
from oculomotor.hw import priority
from oculomotor.hw.priority import realtime_priority
from oculomotor.sim.run import simulate

ROOT = Path(__file__).resolve().parents[1]
TWO_UNITS = ROOT / "scenarios" / "hw" / "two-units-sinusoid.toml"
FACTORY = "left=emulate:factory-d46,right=emulate:factory-d46"


def _fifo_granted() -> bool:
    with realtime_priority() as got:
        return got.startswith("SCHED_FIFO")


@contextlib.contextmanager
def _busy_cores(n: int) -> Iterator[None]:
    """``n`` processes that keep a core busy each, as another user's build would: each in a
    session of its own (Linux's autogroup shares a core between sessions first, so a busy
    process of the test's own session would take from the test's share alone)."""
    procs = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
        for _ in range(n)
    ]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


# ------------------------------------------------------------------ scheduling
def test_the_callers_policy_is_put_back_whatever_was_granted():
    before = (os.sched_getscheduler(0), os.sched_getparam(0), os.getpriority(os.PRIO_PROCESS, 0))
    with realtime_priority() as got:
        assert got.startswith(("SCHED_FIFO", "nice", "normal")), got
        if got.startswith("SCHED_FIFO"):
            assert os.sched_getscheduler(0) == os.SCHED_FIFO
    after = (os.sched_getscheduler(0), os.sched_getparam(0), os.getpriority(os.PRIO_PROCESS, 0))
    assert after == before


def test_a_thread_started_meanwhile_is_put_back_too():
    """A thread started inside the block inherits its policy; one that outlives the block (a
    solver's pool, say) goes back to the caller's."""
    if not _fifo_granted():
        pytest.skip("real-time scheduling is not permitted here (root or CAP_SYS_NICE)")
    stop = threading.Event()
    with realtime_priority():
        t = threading.Thread(target=stop.wait, daemon=True)
        t.start()
        assert os.sched_getscheduler(t.native_id) == os.SCHED_FIFO
    try:
        assert os.sched_getscheduler(t.native_id) == os.sched_getscheduler(0)
    finally:
        stop.set()
        t.join()


def test_without_fifo_it_falls_back_to_nice_then_says_why(monkeypatch):
    def refused(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(priority.os, "sched_setscheduler", refused)
    niced = []
    monkeypatch.setattr(priority.os, "getpriority", lambda which, who: 0)
    monkeypatch.setattr(priority.os, "setpriority", lambda which, who, v: niced.append(v))
    with realtime_priority(nice=-7) as got:
        assert got == "nice -7"
    assert niced == [-7, 0]  # set, then put back
    monkeypatch.setattr(priority.os, "setpriority", refused)
    with realtime_priority(nice=-7) as got:
        assert got.startswith("normal (") and "not permitted" in got, got


def test_an_unprivileged_run_says_so_and_reports_it(monkeypatch, capsys):
    def refused(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(priority.os, "sched_setscheduler", refused)
    monkeypatch.setattr(priority.os, "setpriority", refused)
    code = main(["hw", str(TWO_UNITS), "--ptu", FACTORY, "--duration", "1", "--json"])
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert code in (0, 1)  # a 1 s run need not meet the 10 s scenario's expectations
    assert out["hardware"]["scheduling"].startswith("normal ("), out["hardware"]["scheduling"]
    assert "note: the run's frames share the cores" in captured.err


# ------------------------------------------------------------------ warm laws
def test_warm_laws_build_every_horizon_and_answer_as_fresh_ones():
    """A warmed law has every horizon's solver built, its counters as they were, and a run
    after it is the same, bit for bit, as the run before it."""
    from oculomotor.control.cache import DiskCache
    from oculomotor.scenario import load_scenario
    from oculomotor.sim.run import scenario_laws

    sc = load_scenario(TWO_UNITS)
    laws_paper = scenario_laws(sc, "explicit", DiskCache(), None)
    cold = simulate(sc, laws=laws_paper, stream=None)
    saccade = laws_paper.axes[0].saccade
    counts = (saccade.plans_made, len(saccade.plan_times_s), saccade.unreachable)
    assert warm_laws([laws_paper]) >= 2
    planner = saccade.planner
    assert sorted(planner._lps) == list(range(1, planner.n_cap + 1))
    assert (saccade.plans_made, len(saccade.plan_times_s), saccade.unreachable) == counts
    reset_laws([laws_paper])
    warm = simulate(sc, laws=laws_paper, stream=None)
    for eye in cold.eyes:
        a, b = cold.eyes[eye], warm.eyes[eye]
        assert np.array_equal(a.pan, b.pan) and np.array_equal(a.u_pan, b.u_pan), eye
    assert [t.tick for t in cold.transitions] == [t.tick for t in warm.transitions]


# ------------------------------------------------------------------ the busy host
def test_two_factory_units_track_with_every_core_busy(capsys):
    """Two processes keep the machine's two cores busy through the whole run: the two-unit
    scenario still meets its [expect] (with warm laws but without real-time scheduling, 5 of 11
    runs under such load failed)."""
    if not _fifo_granted():
        pytest.skip("real-time scheduling is not permitted here (root or CAP_SYS_NICE)")
    with _busy_cores(max(2, os.cpu_count() or 2)):
        code = main(["hw", str(TWO_UNITS), "--ptu", FACTORY, "--json"])
    out = json.loads(capsys.readouterr().out)
    hw = out["hardware"]
    assert hw["scheduling"].startswith("SCHED_FIFO")
    assert hw["ended"] == "completed" and hw["late_ticks"] == 0, hw
    assert out["passed"] and code == 0, [e for e in out["expectations"] if not e["passed"]]
