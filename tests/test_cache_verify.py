"""Issue 27, class 5: the cache verifies what it loads.

A crafted entry (the right key and shapes, negated gains) is detected and rebuilt, with or
without the content digest an entry is now written with; an entry of the old format is
checked against its LP before it is trusted; a tree with a cycle or no end is refused; a
law a capped build left incomplete is never taken for the whole law; a lock held by another
process is announced and waited for at most a bounded time, and one whose holder is gone is
broken; a write that fails is exit 2 with the reason, the cache left as it was.
"""

from __future__ import annotations

import json
import logging
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.cli import main
from oculomotor.control import cache as cache_module
from oculomotor.control.cache import DiskCache, content_digest
from oculomotor.control.explicit import ExplicitLaw, compile_lp
from oculomotor.control.explicit._pointloc import MAX_LOADED_DEPTH, TreeArrays, _check_fits
from oculomotor.control.laws import LawKind, compile_jobs
from oculomotor.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "accel-60.toml"
SC = oculomotor.load_scenario(SCENARIO)


@pytest.fixture(scope="module")
def small_job():
    """The smallest law of the default tuning (saccade N = 1, 28 regions, 0.1 s to build)."""
    b = SC.behavior
    (job, *_) = compile_jobs(SC.plant, b.pursuit, b.saccade, max_n=1, kinds=(LawKind.SACCADE,))
    return job


def build(job, cache, **kw):
    return compile_lp(job.lp, job.lower, job.upper, u_index=job.u_index, cache=cache, **kw)


def _rewrite(path: Path, change, *, digest: str = "keep") -> None:
    """Rewrite an entry with ``change`` applied to its arrays; its meta record as it was
    (``digest="keep"``: a crafted file that copies the old record), without its digest
    (``"drop"``: an entry of the old format) or with the new arrays' (``"new"``)."""
    with np.load(path) as z:
        arrays = {k: z[k].copy() for k in z.files if k != "__meta__"}
        meta = json.loads(bytes(z["__meta__"]).decode())
    change(arrays)
    if digest == "drop":
        meta.pop("digest", None)
    elif digest == "new":
        meta["digest"] = content_digest(arrays)
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(path, **arrays)


def negate_u(a):
    a["u_gain"] *= -1
    a["u_offset"] *= -1


def negate_cost(a):
    a["cost_gain"] *= -1
    a["cost_offset"] *= -1


@pytest.mark.parametrize("digest", ["keep", "drop"])
@pytest.mark.parametrize("change", [negate_u, negate_cost], ids=lambda f: f.__name__)
def test_a_crafted_entry_is_detected_and_rebuilt(small_job, tmp_path, caplog, change, digest):
    cache = DiskCache(tmp_path)
    clean = build(small_job, cache)
    _rewrite(cache.path(small_job.lp.name, clean.key), change, digest=digest)
    with caplog.at_level(logging.WARNING):
        again = build(small_job, cache)
    assert not again.from_cache, "the crafted entry was used"
    assert "digest" in caplog.text or "LP" in caplog.text or "input law" in caplog.text
    np.testing.assert_array_equal(again.u_gain, clean.u_gain)
    assert build(small_job, cache).from_cache  # the rebuilt entry replaced it


def test_a_run_on_a_crafted_entry_does_what_a_clean_one_does(tmp_path, capsys):
    """The issue's case end to end: gains negated in every law of a run's cache (their
    digests kept): the run rebuilds them and passes as on a clean cache."""
    src = Path(os.environ["OCULOMOTOR_CACHE"])
    clean_code = main(["run", str(SCENARIO), "--json", "--cache", str(src)])
    clean = json.loads(capsys.readouterr().out)
    cache = tmp_path / "c"
    cache.mkdir()
    for p in src.glob("*.npz"):  # a copy of the laws (the trees are rebuilt as needed)
        if "-tree-" not in p.name:
            (cache / p.name).write_bytes(p.read_bytes())
    crafted = 0
    for p in cache.glob("*.npz"):  # the small laws (cheap to rebuild): saccades N = 1, 2
        with np.load(p) as z:
            meta = json.loads(bytes(z["__meta__"]).decode())
        if meta.get("regions", 1 << 30) < 1000:
            _rewrite(p, negate_u)
            crafted += 1
    assert crafted >= 2, "the copied cache holds no small law to craft"
    code = main(["run", str(SCENARIO), "--json", "--cache", str(cache)])
    out = json.loads(capsys.readouterr().out)
    saccades = out["eyes"]["left"]["saccades"]
    assert (code, saccades) == (clean_code, clean["eyes"]["left"]["saccades"])


def test_an_old_format_entry_is_verified_then_kept_with_a_digest(small_job, tmp_path):
    cache = DiskCache(tmp_path)
    clean = build(small_job, cache)
    path = cache.path(small_job.lp.name, clean.key)
    _rewrite(path, lambda a: None, digest="drop")
    again = build(small_job, cache)
    assert again.from_cache  # verified against its LP: used, not rebuilt
    _, meta = cache.load(small_job.lp.name, clean.key)
    assert meta["digest"] == content_digest(clean.arrays())  # and stored with its digest


def test_bytes_changed_under_a_digest_are_a_miss(small_job, tmp_path):
    cache = DiskCache(tmp_path)
    clean = build(small_job, cache)
    _rewrite(cache.path(small_job.lp.name, clean.key), lambda a: a["b"].__iadd__(1e-9))
    assert cache.load(small_job.lp.name, clean.key) is None


# ------------------------------------------------------------------ trees
def _tree_file(tmp_path: Path) -> Path:
    (tree,) = tmp_path.glob("*-tree-*.npz")
    return tree


def _cycle(a):
    """Two nodes, each the other's child, over one leaf holding every region: indices all in
    range (the old check passed it), a search that never ends."""
    d = a["na"].shape[1]
    n_regions = int(a["lcand"].max()) + 1
    a.update(
        root=np.array(0),
        na=np.zeros((2, d)),
        nb=np.zeros(2),
        nch=np.array([[1, -1], [0, -1]], dtype=np.int64),
        lptr=np.array([0, n_regions], dtype=np.int64),
        lcand=np.arange(n_regions, dtype=np.int64),
    )


@pytest.mark.parametrize("digest", ["keep", "drop", "new"])
def test_a_tree_with_a_cycle_is_rebuilt_not_searched(small_job, tmp_path, digest):
    cache = DiskCache(tmp_path)
    compiled = build(small_job, cache)
    first = ExplicitLaw(compiled, 1, tree_cache=cache)
    _rewrite(_tree_file(tmp_path), _cycle, digest=digest)
    law = ExplicitLaw(compiled, 1, tree_cache=cache)
    assert law.tree_build_s is not None  # refused, rebuilt
    rng = np.random.default_rng(2)
    for p in rng.uniform(compiled.lower, compiled.upper, (100, compiled.lower.size)):
        assert law(p) == first(p)


def test_a_tree_too_deep_is_refused():
    n = MAX_LOADED_DEPTH + 1  # a chain of nodes, each with one leaf
    nch = np.array([[i + 1, -1] for i in range(n - 1)] + [[-1, -1]], dtype=np.int64)
    chain = TreeArrays(
        root=0,
        na=np.zeros((n, 2)),
        nb=np.zeros(n),
        nch=nch,
        lptr=np.array([0, 1]),
        lcand=np.array([0]),
    )
    with pytest.raises(ValueError, match="deeper than"):
        _check_fits(chain, 1, 2)
    short = TreeArrays(
        root=0,
        na=np.zeros((2, 2)),
        nb=np.zeros(2),
        nch=np.array([[1, -1], [-1, -1]]),
        lptr=np.array([0, 1]),
        lcand=np.array([0]),
    )
    _check_fits(short, 1, 2)  # a proper tree passes


# ------------------------------------------------------------------ incomplete laws
def test_a_capped_build_is_not_taken_for_the_whole_law(small_job, tmp_path, caplog):
    cache = DiskCache(tmp_path)
    capped = build(small_job, cache, max_regions=3)
    assert not capped.complete
    assert build(small_job, cache, max_regions=3).from_cache  # asked for by its cap: used
    with caplog.at_level(logging.WARNING):
        whole = build(small_job, cache)
    assert whole.complete and not whole.from_cache and "region cap" in caplog.text
    assert build(small_job, cache).from_cache


# ------------------------------------------------------------------ locks
HOLD = """
import fcntl, os, sys, time
fh = open(sys.argv[1], "a+b")
fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
fh.seek(0); fh.truncate(); fh.write(sys.argv[2].encode()); fh.flush()
print("held", flush=True)
time.sleep(60)
"""


def _holder(lock: Path, recorded: str) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(lock), recorded], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None and proc.stdout.readline().strip() == "held"
    return proc


def test_a_lock_wait_is_announced_and_bounded(tmp_path, monkeypatch, caplog):
    cache = DiskCache(tmp_path)
    cache.ensure_usable()
    lock = tmp_path / f"law-{'k' * 32}.lock"
    proc = _holder(lock, "")
    try:
        proc_pid = proc.pid
        lock.write_text(str(proc_pid))  # the holder's record (written as DiskCache.lock does)
        monkeypatch.setattr(cache_module, "LOCK_WAIT_S", 1.0)
        t0 = time.monotonic()
        locked = cache.lock("law", "k" * 32)
        with caplog.at_level(logging.WARNING), pytest.raises(ConfigError) as info, locked:
            pass
        assert time.monotonic() - t0 < 10
        assert info.value.key == "cache" and str(proc_pid) in str(info.value)
        assert f"waiting for process {proc_pid}" in caplog.text
    finally:
        proc.kill()
        proc.wait()


def test_a_lock_whose_holder_is_gone_is_broken(tmp_path, caplog):
    cache = DiskCache(tmp_path)
    cache.ensure_usable()
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    lock = tmp_path / f"law-{'k' * 32}.lock"
    proc = _holder(lock, gone)  # a process that inherited the lock of one now gone
    try:
        t0 = time.monotonic()
        with caplog.at_level(logging.WARNING), cache.lock("law", "k" * 32):
            assert lock.read_text() == str(os.getpid())
        assert time.monotonic() - t0 < 5
        assert f"process {gone} is gone" in caplog.text
    finally:
        proc.kill()
        proc.wait()


# ------------------------------------------------------------------ write failures
def test_a_file_size_limit_is_exit_2_with_the_reason(tmp_path):
    cache = tmp_path / "c"
    cmd = [sys.executable, "-m", "oculomotor.cli", "compile", str(SCENARIO), "--max-n", "1",
           "--laws", "saccade", "--cache", str(cache), "--workers", "1"]  # fmt: skip

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=limit, env=env, timeout=300)
    assert r.returncode == 2, r.stderr
    assert "cannot write the cache entry" in r.stderr and "too large" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not list(cache.glob("*.tmp.npz")) and not list(cache.glob("*.npz"))


def test_an_entry_replaced_by_a_folder_is_exit_2(small_job, tmp_path):
    cache = DiskCache(tmp_path)
    clean = build(small_job, cache)
    path = cache.path(small_job.lp.name, clean.key)
    path.unlink()
    path.mkdir()
    with pytest.raises(ConfigError) as info:
        build(small_job, cache)
    assert info.value.key == "cache" and path.name in str(info.value)
