"""Nothing that bad input, a damaged cache or an interrupt can do ends in a traceback or a
wrong result: damaged entries are rebuilt to the same law, unusable cache folders are clear
errors (or, for the default folder, a fallback), concurrent builders build once, exit codes
mean one thing each, Ctrl-C ends a run with 130 and no traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import oculomotor
from oculomotor.cli import main
from oculomotor.control.cache import STALE_TMP_S, TMP_SUFFIX, DiskCache
from oculomotor.control.explicit import ExplicitLaw, compile_lp
from oculomotor.control.laws import LawKind, compile_jobs
from oculomotor.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
SC = oculomotor.load_scenario(PAPER / "accel-60.toml")


@pytest.fixture(scope="module")
def small_job():
    """The smallest law of the default tuning (saccade N = 1, 28 regions, 0.1 s to build)."""
    b = SC.behavior
    (job, *_) = compile_jobs(SC.plant, b.pursuit, b.saccade, max_n=1, kinds=(LawKind.SACCADE,))
    return job


def build(job, cache):
    return compile_lp(job.lp, job.lower, job.upper, u_index=job.u_index, cache=cache)


def truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def zero(p: Path) -> None:
    p.write_bytes(b"")


def garble(p: Path) -> None:
    data = bytearray(p.read_bytes())
    for i in range(200, len(data), 97):
        data[i] ^= 0x5A
    p.write_bytes(bytes(data))


def drop_array(p: Path) -> None:
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files if k != "u_gain"}
    np.savez_compressed(p, **arrays)


def wrong_shape(p: Path) -> None:
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["A"] = arrays["A"][:, :2]
    np.savez_compressed(p, **arrays)


def bad_pointers(p: Path) -> None:
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["rptr"] = arrays["rptr"][::-1].copy()
    np.savez_compressed(p, **arrays)


DAMAGE = [truncate, zero, garble, drop_array, wrong_shape, bad_pointers]


@pytest.mark.parametrize("damage", DAMAGE, ids=lambda f: f.__name__)
def test_a_damaged_law_is_rebuilt_to_the_same_law(small_job, tmp_path, damage):
    cache = DiskCache(tmp_path)
    clean = build(small_job, cache)
    path = cache.path(small_job.lp.name, clean.key)
    damage(path)
    again = build(small_job, cache)  # no exception: a miss, rebuilt
    assert not again.from_cache
    for k in ("A", "b", "rptr", "u_gain", "u_offset"):
        np.testing.assert_array_equal(getattr(again, k), getattr(clean, k))
    third = build(small_job, cache)  # and replaced: now a hit
    assert third.from_cache
    np.testing.assert_array_equal(third.u_gain, clean.u_gain)


@pytest.mark.parametrize("damage", [truncate, zero, garble], ids=lambda f: f.__name__)
def test_a_damaged_tree_is_rebuilt(small_job, tmp_path, damage):
    cache = DiskCache(tmp_path)
    compiled = build(small_job, cache)
    first = ExplicitLaw(compiled, 1, tree_cache=cache)
    (tree_file,) = tmp_path.glob("*-tree-*.npz")
    damage(tree_file)
    law = ExplicitLaw(compiled, 1, tree_cache=cache)
    assert law.tree_build_s is not None  # rebuilt, not loaded
    rng = np.random.default_rng(1)
    for p in rng.uniform(compiled.lower, compiled.upper, (300, compiled.lower.size)):
        assert law(p) == first(p)


def test_stale_temporary_files_are_removed(tmp_path):
    old = tmp_path / f"x{TMP_SUFFIX}"
    new = tmp_path / f"y{TMP_SUFFIX}"
    old.write_bytes(b"half")
    new.write_bytes(b"being written")
    past = time.time() - STALE_TMP_S - 60
    os.utime(old, (past, past))
    DiskCache(tmp_path).ensure_usable()
    assert not old.exists() and new.exists()


@pytest.mark.parametrize("where", ["file", "devnull", "under_a_file"])
def test_an_unusable_cache_folder_is_exit_2(tmp_path, capsys, where):
    f = tmp_path / "f"
    f.write_text("x")
    folder = {"file": f, "devnull": Path("/dev/null"), "under_a_file": f / "cache"}[where]
    assert main(["run", str(PAPER / "accel-60.toml"), "--cache", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "key 'cache'" in err and str(folder) in err and "Traceback" not in err


def test_an_unusable_default_folder_falls_back_with_a_warning(tmp_path, monkeypatch, caplog):
    f = tmp_path / "f"
    f.write_text("x")
    monkeypatch.delenv("OCULOMOTOR_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(f))
    cache = DiskCache()
    with caplog.at_level("WARNING"):
        cache.ensure_usable()
    assert cache.folder != f / "oculomotor" and cache.folder.is_dir()
    assert "unusable" in caplog.text


def test_a_chosen_unusable_folder_is_an_error(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(ConfigError, match="cache"):
        DiskCache(f).ensure_usable()


def test_two_processes_on_an_empty_cache_build_each_law_once(tmp_path):
    """Both compile the pursuit law (~5 s) at once; the second waits for the first's lock
    and loads what it stored."""
    cache = tmp_path / "cache"
    cmd = [sys.executable, "-m", "oculomotor.cli", "compile", str(PAPER / "accel-60.toml"),
           "--laws", "pursuit", "--cache", str(cache)]  # fmt: skip
    procs = [
        subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    built = sum(err.count("regions in") for _, err in outs)
    assert built == 1, [err for _, err in outs]
    tables = [out for out, _ in outs]
    assert sum(" new " in t for t in tables) == 1 and sum(" hit " in t for t in tables) == 1


def write_scenario(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_compile_refuses_no_workers(tmp_path, capsys):
    assert main(["compile", str(PAPER / "accel-60.toml"), "--workers", "0",
                 "--cache", str(tmp_path / "c")]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "--workers" in err and "argument --workers: expected an integer from 1" in err and "Traceback" not in err


def test_durations_too_short_or_too_long_are_exit_2(tmp_path, capsys):
    base = (PAPER / "accel-60.toml").read_text()
    for value in ("0.01", "0.02", "1e300", "1e6"):
        s = base.replace("duration_s = 2.25", f"duration_s = {value}")
        assert s != base
        p = write_scenario(tmp_path, s)
        assert main(["run", str(p)]) == 2, value
        err = capsys.readouterr().err
        assert "key 'scenario.duration_s'" in err and "Traceback" not in err, err


def test_degenerate_geometry_is_exit_2(tmp_path, capsys):
    base = (PAPER / "accel-60.toml").read_text()
    p = write_scenario(tmp_path, base.replace("range_m = 2.0", "range_m = 1e-300"))
    assert main(["run", str(p)]) == 2
    assert "key 'targets[0].range_m'" in capsys.readouterr().err
    sin = (PAPER / "sinusoid-0.10hz.toml").read_text()
    p = write_scenario(tmp_path, sin.replace("frequency_hz = 0.10", "frequency_hz = 1e300"))
    assert main(["run", str(p)]) == 2
    assert "key 'targets[0].azimuth.frequency_hz'" in capsys.readouterr().err


def test_deep_nesting_and_a_byte_order_mark(tmp_path, capsys):
    base = (PAPER / "accel-60.toml").read_text()
    deep = write_scenario(tmp_path, "x = " + "[" * 3000 + "]" * 3000 + "\n" + base, "deep.toml")
    assert main(["run", str(deep)]) == 2
    assert "nested" in capsys.readouterr().err
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + base.encode())
    assert oculomotor.load_scenario(bom).name == SC.name


def test_an_internal_error_is_one_line_and_its_own_code(monkeypatch, capsys):
    import oculomotor.sim.run as run

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(run, "run_rig", broken)  # where every run's loop runs (the pipeline)
    assert main(["run", str(PAPER / "accel-60.toml")]) == 4
    err = capsys.readouterr().err
    assert "internal error: RuntimeError: boom" in err and "Traceback" not in err
    assert main(["--debug", "run", str(PAPER / "accel-60.toml")]) == 4
    assert "Traceback" in capsys.readouterr().err


def test_ctrl_c_is_exit_130_without_a_traceback_and_leaves_the_cache_intact(
    tmp_path, default_law_cache
):
    text = (
        (PAPER / "sinusoid-0.60hz.toml")
        .read_text()
        .replace("duration_s = 8.0", "duration_s = 3600.0")
    )
    scenario = write_scenario(tmp_path, text)
    before = {p.name: p.stat().st_mtime for p in default_law_cache.glob("*.npz")}
    env = dict(os.environ, OCULOMOTOR_CACHE=str(default_law_cache))
    proc = subprocess.Popen(
        [sys.executable, "-m", "oculomotor.cli", "run", str(scenario)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    deadline = time.time() + 120
    seen = ""
    assert proc.stderr is not None
    while time.time() < deadline:  # wait until the loop runs (its progress bar shows)
        seen += os.read(proc.stderr.fileno(), 4096).decode(errors="replace")
        if "simulating" in seen or proc.poll() is not None:
            break
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    err = seen + err
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert "PASSED" not in out and "FAILED" not in out  # no summary of a half run
    after = {p.name: p.stat().st_mtime for p in default_law_cache.glob("*.npz")}
    assert after == before
    for p in default_law_cache.glob("*.npz"):
        with zipfile.ZipFile(p) as z:
            assert z.testzip() is None
