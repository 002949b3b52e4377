"""Parameter sweeps: one scenario, the Cartesian product of values set over its files, K
repeats each, run on a process pool or a Dask cluster, one Parquet row per run.

How a sweep runs (``oculomotor sweep``, :func:`run_sweep`):

1. **Plan, before anything runs.** Every ``--param KEY=V1,V2,...`` key is a dotted path of
   :mod:`oculomotor.scenario.overrides` (``targets[0].azimuth.frequency_hz``,
   ``behavior.pursuit.v_max_deg_s2``, ``plant.axes.pan.max_accel_steps_s2``); every combination
   of values is loaded through the normal loader, so an unknown key or a bad value is refused,
   naming the ``--param`` key, before the first run starts.
2. **Seeds.** Run ``r`` of a combination gets the seed drawn from
   ``SeedSequence(scenario seed, spawn_key=(r,))``: the same seed for the same repeat across
   combinations (common random numbers: conditions are compared on the same noise and the same
   random targets), different seeds across repeats. ``unique_seeds`` adds the combination's
   index to the spawn key instead.
3. **Laws once per tuning.** Runs that share a plant and a pursuit/saccade tuning share their
   laws: the sweep builds each distinct tuning's explicit laws once, in this process, into the
   disk cache, before dispatching (a tuning that cannot be built turns its runs into error
   rows); each worker process then loads a tuning's laws from the cache once and keeps them.
   ``backend="auto"`` solves online instead for a tuning whose runs add up to fewer than
   :data:`AUTO_EXPLICIT_TICKS` eye-ticks: building explicit laws costs ~30 s on 2 cores, an
   online tick ~17 ms per eye, an explicit one ~0.2 ms, so below that many ticks online is
   the faster way to the same laws (they agree to solver tolerance; each row says which).
4. **Rows.** One per run: a column per swept key, ``repeat``, ``seed``, every figure of
   ``oculomotor run --json`` flattened with dots (``eyes.left.saccades``,
   ``head.time_to_first_detection_s``, ``expect.<check>.<eye>.passed``), the research metrics
   (``research.*``, :func:`oculomotor.research.metrics.research_metrics`), ``wall_time_s``,
   ``status`` (``"ok"``, ``"failed"``: ran but missed its ``[expect]``, ``"error"``: did not
   run) and ``error``, ``expect`` (whose ``[expect]`` judged it: ``base``, ``none`` or the
   condition's own file, ``--expect``: :func:`parse_expect`). A run that raises is an error
   row, not a crashed sweep.
5. **Resumable.** Each finished row is appended to ``OUT.partial.jsonl`` as it comes (an
   interrupted sweep keeps what it did); at the end the rows already in ``OUT`` plus the new
   ones are written to ``OUT`` (a temporary file, then renamed) and the partial file is
   removed. A run whose ``run_id`` is in either file is not run again: the id hashes the
   scenario's path, its values, repeat and seed, and the content of everything the run
   depends on (the scenario as loaded after the overrides: its scenario, behaviour and plant
   files), so a file edited since reruns its runs. The table holds this plan's runs only: a
   row of an earlier plan (other values, or files since edited) is dropped and counted
   (``dropped (earlier plan)``); a worker that finds the files changed after planning writes
   an error row rather than a run of other contents under the planned id.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from oculomotor.errors import ConfigError, OculomotorError
from oculomotor.outputs import completed
from oculomotor.progress import STDERR, Stream, resolve
from oculomotor.scenario.overrides import parse_key

logger = logging.getLogger(__name__)

__all__ = [
    "AUTO_EXPLICIT_TICKS",
    "Param",
    "RunSpec",
    "SweepPlan",
    "parse_param",
    "plan_sweep",
    "read_rows",
    "run_spec",
    "run_sweep",
]

AUTO_EXPLICIT_TICKS = 2000
MAX_RUNS = 100_000  # runs of one sweep: each is planned (and its combination loaded) first
BACKENDS = ("explicit", "online", "auto")
# Columns every row has, whatever ran (the swept keys come first).
FIXED_COLUMNS = ("run_id", "repeat", "seed", "backend", "status", "error", "wall_time_s")


@dataclass(frozen=True)
class Param:
    """One swept key and its values, in the order given. Keys joined by ``+`` vary together
    (``targets[0].azimuth.acceleration_deg_s2+scenario.duration_s``): each value is then a
    tuple with one entry per key (given as ``100:1.45`` on the command line)."""

    key: str
    values: tuple[Any, ...]

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(k.strip() for k in self.key.split("+"))

    def pairs(self, value: Any) -> tuple[tuple[str, Any], ...]:
        """``value`` of this parameter as (key, value) pairs, one per key."""
        keys = self.keys
        if len(keys) == 1:
            return ((keys[0], value),)
        if not isinstance(value, tuple | list) or len(value) != len(keys):
            raise ConfigError(
                f"expected {len(keys)} values, one per key {list(keys)}, got {value!r}",
                key=f"--param {self.key}",
            )
        return tuple(zip(keys, value, strict=True))


def _split_values(text: str) -> list[str]:
    """``"1,2,[3,4]"`` -> ``["1", "2", "[3,4]"]``: commas inside brackets or quotes stay."""
    parts, depth, quote, cur = [], 0, "", ""
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        cur += ch
    parts.append(cur)
    return [p.strip() for p in parts]


def _value(text: str) -> Any:
    """A value as TOML reads it (``0.5``, ``-3``, ``true``, ``[1, 2]``, ``"x"``), or else the
    bare text as a string (``chameleon``)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_param(text: str) -> Param:
    """``"KEY=V1,V2,..."`` -> :class:`Param`; the key's syntax is checked here, its meaning and
    the values when the plan loads the scenario."""
    if not isinstance(text, str) or "=" not in text:
        raise ConfigError(f"expected KEY=V1,V2,... got {text!r}", key="--param")
    key, _, raw = text.partition("=")
    keys = [k.strip() for k in key.split("+")]
    key = "+".join(keys)
    for k in keys:
        try:
            parse_key(k)
        except ConfigError as exc:
            raise ConfigError(exc.detail, key=f"--param {k}") from None
    values = _split_values(raw)
    if not raw.strip() or any(not v for v in values):
        raise ConfigError(
            f"expected one or more comma-separated values after '=', got {raw!r}",
            key=f"--param {key}",
        )
    if len(keys) == 1:
        return Param(key, tuple(_value(v) for v in values))
    linked = []
    for v in values:
        parts = v.split(":")
        if len(parts) != len(keys) or any(not p.strip() for p in parts):
            raise ConfigError(
                f"expected {len(keys)} values joined by ':' for the keys {keys}, got {v!r}",
                key=f"--param {key}",
            )
        linked.append(tuple(_value(p.strip()) for p in parts))
    return Param(key, tuple(linked))


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: everything a worker needs (picklable, no laws)."""

    index: int
    run_id: str
    scenario: str  # absolute path
    values: tuple[tuple[str, Any], ...]  # (swept key, value) in --param order
    repeat: int
    seed: int
    backend: str  # "explicit" or "online" (auto resolved by the plan)
    cache: str | None  # the explicit laws' cache folder
    tuning: str  # the law key, shared by the runs that share laws
    build_error: str | None = None  # the laws of this tuning could not be built
    # whose [expect] judges the run: "base" (the swept file's), "none" (no checks: a run that
    # completes is "ok"), or the path of the scenario file holding this condition's [expect]
    expect: str = "base"
    content: str = ""  # _content of the scenario as planned (part of run_id)


@dataclass(frozen=True)
class SweepPlan:
    scenario: str
    params: tuple[Param, ...]
    repeat: int
    runs: tuple[RunSpec, ...]
    tunings: dict[str, int]  # law key -> runs sharing it
    expect: str = "base"  # "base", "none" or "per-condition" (see :func:`parse_expect`)

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(k for p in self.params for k in p.keys)

    def describe(self) -> str:
        """One line: the combinations, repeats, runs and distinct tunings of the laws."""
        combos = len(self.runs) // self.repeat
        return (
            f"sweep of {Path(self.scenario).name}: {combos} combination(s) x {self.repeat} "
            f"repeat(s) = {len(self.runs)} runs, {len(self.tunings)} distinct tuning(s) of the "
            f"laws, judged by {EXPECT_WORDS[self.expect]}"
        )


EXPECT_WORDS = {
    "base": "the swept file's [expect]",
    "none": "no [expect] (a run that completes is ok)",
    "per-condition": "each condition's own file's [expect]",
}


def parse_expect(items: Sequence[str]) -> tuple[str, dict[str, str]]:
    """``--expect`` of a sweep: ``["base"]`` (the default: every condition judged by the swept
    file's ``[expect]``), ``["none"]`` (no checks), or one ``VALUES=FILE`` per condition, where
    ``VALUES`` are the condition's swept values in ``--param`` order joined by ``:``, as
    linked values are (``--expect 0.3=sinusoid-0.30hz.toml``): that file's ``[expect]`` judges
    the condition. Returns the kind and the ``VALUES`` -> file map (ConfigError naming
    ``--expect`` for anything else)."""
    items = list(items) or ["base"]
    if items in (["base"], ["none"]):
        return items[0], {}
    files: dict[str, str] = {}
    for text in items:
        values, sep, file = text.partition("=")
        if not sep or not values.strip() or not file.strip():
            raise ConfigError(
                f"expected base, none, or VALUES=FILE per condition, got {text!r}",
                key="--expect",
            )
        key = ":".join(str(_value(v.strip())) for v in values.split(":"))
        if key in files:
            raise ConfigError(f"expected each condition once, got {values!r} twice", key="--expect")
        files[key] = file.strip()
    return "per-condition", files


def _condition_key(params: Sequence[Param], combo: Sequence[Any]) -> str:
    """A condition's swept values as ``--expect VALUES=FILE`` names them."""
    parts = []
    for p, v in zip(params, combo, strict=True):
        parts += [str(x) for x in v] if len(p.keys) > 1 else [str(v)]
    return ":".join(parts)


def _expect_files(
    params: Sequence[Param], combos: Sequence[Sequence[Any]], files: dict[str, str]
) -> list[str]:
    """Each combination's ``[expect]`` file (resolved and loaded, so checked), every
    combination named once and no name left over."""
    from oculomotor.scenario import load_scenario

    keys = [_condition_key(params, c) for c in combos]
    missing = [k for k in keys if k not in files]
    unknown = sorted(set(files) - set(keys))
    if missing or unknown:
        raise ConfigError(
            f"expected one VALUES=FILE per condition {keys}, got none for {missing} and "
            f"{unknown} matching no condition",
            key="--expect",
        )
    out = []
    for k in keys:
        path = Path(files[k])
        try:
            load_scenario(path)
        except ConfigError as exc:
            raise ConfigError(f"{exc} (the [expect] of condition {k})", key="--expect") from None
        out.append(str(path.resolve()))
    return out


def _seed(base: int, repeat: int, combo: int, unique: bool) -> int:
    key = (repeat, combo) if unique else (repeat,)
    return int(np.random.SeedSequence(base, spawn_key=key).generate_state(1)[0])


def _law_key(scenario: Any) -> str:
    p = scenario.plant
    b = scenario.behavior
    text = repr((p.pan, p.tilt, p.camera.period_s, b.pursuit, b.saccade))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _run_id(
    scenario: str,
    values: Sequence[tuple[str, Any]],
    repeat: int,
    seed: int,
    content: str,
    expect: str = "base",
) -> str:
    """A run's identity: the scenario, its swept values, repeat and seed, the digest of its
    contents after the overrides (an edited file is another run), and its ``[expect]`` unless
    it is the base file's."""
    key: list[Any] = [scenario, [list(v) for v in values], repeat, seed, content]
    if expect != "base":
        key.append(expect)
    text = json.dumps(key, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _content(scenario: Any) -> str:
    """A digest of everything a run of ``scenario`` depends on: the scenario as loaded, after
    the overrides (its plant, behaviour, eyes, targets, camera, expectations: the contents of
    the scenario, behaviour and plant files and their bases), its seed aside (a run's own
    comes from the repeat). Its ``repr`` is that content: every part is a frozen record of
    numbers, strings and enums (a test holds it to stay so)."""
    text = repr(dataclasses.replace(scenario, seed=0))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check_plan(params: Sequence[Param], repeat: int, backend: str) -> None:
    """:func:`plan_sweep`'s swept keys, ``repeat`` and ``backend`` checked (ConfigError naming
    the option)."""
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ConfigError(f"expected an integer >= 1, got {repeat!r}", key="--repeat")
    if backend not in BACKENDS:
        raise ConfigError(f"expected one of {list(BACKENDS)}, got {backend!r}", key="--backend")
    keys = [k for p in params for k in p.keys]
    dupes = sorted({k for k in keys if keys.count(k) > 1})
    if dupes:
        raise ConfigError(f"expected each key once, got {dupes} more than once", key="--param")
    n_runs = math.prod(len(p.values) for p in params) * repeat
    if n_runs > MAX_RUNS:
        raise ConfigError(
            f"expected at most {MAX_RUNS:,} runs in one sweep (combinations x repeats, each "
            f"a row planned and kept in memory), got {n_runs:,}",
            key="--repeat" if repeat > 1 else "--param",
        )
    if "scenario.seed" in keys:
        raise ConfigError(
            "expected the seed to come from --repeat (seeds are derived per run), got "
            "scenario.seed as a swept key",
            key="--param scenario.seed",
        )


def _backends(backend: str, ticks: dict[str, int]) -> dict[str, str]:
    """Each tuning's backend: ``backend``, or with ``"auto"`` explicit laws for a tuning run
    for :data:`AUTO_EXPLICIT_TICKS` eye-ticks or more (building them pays) and online else."""
    return {
        law: backend
        if backend != "auto"
        else ("explicit" if ticks[law] >= AUTO_EXPLICIT_TICKS else "online")
        for law in ticks
    }


def _combination(params: Sequence[Param], combo: Sequence[Any]) -> tuple[tuple[str, Any], ...]:
    """One combination's (key, value) pairs, each value of a kind a file can hold."""
    values = tuple(pair for p, v in zip(params, combo, strict=True) for pair in p.pairs(v))
    for k, v in values:
        if not isinstance(v, int | float | str | bool | list):
            raise ConfigError(
                f"expected a number, a string, true/false or an array, got {v!r}",
                key=f"--param {k}",
            )
    return values


def plan_sweep(
    scenario_path: str | os.PathLike[str],
    params: Sequence[Param],
    repeat: int = 1,
    *,
    backend: str = "explicit",
    cache: str | os.PathLike[str] | None = None,
    unique_seeds: bool = False,
    expect: Sequence[str] = ("base",),
) -> SweepPlan:
    """Every run of a sweep, each combination loaded (so checked) once; nothing runs.
    ``expect``: the ``--expect`` items (:func:`parse_expect`)."""
    from oculomotor.scenario import load_scenario

    _check_plan(params, repeat, backend)
    kind, files = parse_expect(expect)
    path = Path(scenario_path)
    base = load_scenario(path)  # the file itself must be good before its values are varied
    scenario = str(path.resolve())
    combos = list(itertools.product(*(p.values for p in params))) if params else [()]
    judges = _expect_files(params, combos, files) if kind == "per-condition" else None
    runs: list[RunSpec] = []
    tunings: dict[str, int] = {}
    ticks: dict[str, int] = {}
    loaded = []
    for ci, combo in enumerate(combos):
        values = _combination(params, combo)
        try:
            sc = load_scenario(path, values)
        except ConfigError as exc:
            raise _culprit(path, values, exc) from None
        law = _law_key(sc)
        content = _content(sc)
        tunings[law] = tunings.get(law, 0) + repeat
        n_ticks = round(sc.duration_s * sc.plant.camera.frame_rate_hz) * len(sc.eyes)
        ticks[law] = ticks.get(law, 0) + repeat * n_ticks
        loaded.append((ci, values, law, content))
    chosen = _backends(backend, ticks)
    for ci, values, law, content in loaded:
        judge = kind if judges is None else judges[ci]
        for r in range(repeat):
            seed = _seed(base.seed, r, ci, unique_seeds)
            runs.append(
                RunSpec(
                    index=len(runs),
                    run_id=_run_id(scenario, values, r, seed, content, judge),
                    scenario=scenario,
                    values=values,
                    repeat=r,
                    seed=seed,
                    backend=chosen[law],
                    cache=None if cache is None else str(Path(cache).resolve()),
                    tuning=law,
                    expect=judge,
                    content=content,
                )
            )
    return SweepPlan(scenario, tuple(params), repeat, tuple(runs), tunings, kind)


def _culprit(path: Path, values: Sequence[tuple[str, Any]], exc: ConfigError) -> ConfigError:
    """The loader's error, naming the ``--param`` key whose value alone is refused (or all the
    keys, when only their combination is)."""
    from oculomotor.scenario import load_scenario

    bad = []
    for k, v in values:
        try:
            load_scenario(path, [(k, v)])
        except ConfigError:
            bad.append(f"{k}={v!r}")
    shown = ", ".join(bad) if bad else ", ".join(f"{k}={v!r}" for k, v in values)
    key = "--param " + bad[0].partition("=")[0] if len(bad) == 1 else "--param"
    return ConfigError(f"{exc} (from {shown})", key=key)


# ---------------------------------------------------------------- running one
_LAWS: dict[tuple[str, str], Any] = {}  # (tuning, backend) -> UnitLaws, per process


def _laws_for(spec: RunSpec, scenario: Any, stream: Stream = None) -> Any:
    from oculomotor.control.cache import DiskCache
    from oculomotor.sim.run import scenario_laws

    key = (spec.tuning, spec.backend)
    laws = _LAWS.get(key)
    if laws is None:
        cache = DiskCache(spec.cache) if spec.backend == "explicit" else None
        laws = scenario_laws(scenario, spec.backend, cache, stream=stream)
        _LAWS[key] = laws
    return laws


def _flat(prefix: str, obj: Any, out: dict[str, Any]) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flat(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(obj, list | tuple):
        out[prefix] = json.dumps(obj, default=str)
    elif isinstance(obj, np.generic):
        out[prefix] = obj.item()
    else:
        out[prefix] = obj


def _judged_by(scenario: Any, expect: str) -> Any:
    """``scenario`` with the ``[expect]`` of ``expect`` (:attr:`RunSpec.expect`)."""
    if expect == "base":
        return scenario
    if expect == "none":
        return dataclasses.replace(scenario, expectations=())
    from oculomotor.scenario import load_scenario

    return dataclasses.replace(scenario, expectations=load_scenario(expect).expectations)


def run_spec(spec: RunSpec) -> dict[str, Any]:
    """Run one planned run and return its row (never raises for a failing run: the error is
    in the row)."""
    wall0 = time.perf_counter()
    # an array value (a mount position, say) is one JSON text in its column
    row: dict[str, Any] = {k: json.dumps(v) if isinstance(v, list) else v for k, v in spec.values}
    row.update(
        run_id=spec.run_id,
        repeat=spec.repeat,
        seed=spec.seed,
        backend=spec.backend,
        status="error",
        error=None,
    )
    try:
        if spec.build_error is not None:
            row["error"] = spec.build_error
            row["wall_time_s"] = round(time.perf_counter() - wall0, 4)
            return row
        from oculomotor.pipeline import RunPlan
        from oculomotor.research.metrics import research_metrics
        from oculomotor.scenario import load_scenario

        scenario = load_scenario(spec.scenario, (*spec.values, ("scenario.seed", spec.seed)))
        if spec.content and _content(scenario) != spec.content:
            raise ConfigError(
                "expected the files the sweep planned with, got files edited since (the row "
                "would hold a run of other contents under this run's id); run the sweep again",
                file=spec.scenario,
            )
        scenario = _judged_by(scenario, spec.expect)
        row["expect"] = spec.expect if spec.expect in ("base", "none") else Path(spec.expect).name
        report = RunPlan(scenario, laws=_laws_for(spec, scenario), stream=None).run()
        summ = report.summary
        flat: dict[str, Any] = {}
        for k in ("passed", "sim_time_s", "eyes", "head"):
            _flat(k, summ[k], flat)
        flat["transitions"] = len(summ["transitions"])
        for c in report.checks:
            flat[f"expect.{c.check}.{c.eye}.passed"] = c.passed
            v = c.value
            flat[f"expect.{c.check}.{c.eye}.value"] = (
                v if v is None or isinstance(v, bool | int | float) else str(v)
            )
        _flat("research", research_metrics(scenario, report.result), flat)
        row.update(flat)
        row["status"] = "ok" if summ["passed"] else "failed"
    except Exception as exc:  # a failing run is a row, not a crashed sweep
        row["error"] = f"{type(exc).__name__}: {exc}"
        logger.debug("run %s failed", spec.run_id, exc_info=True)
    row["wall_time_s"] = round(time.perf_counter() - wall0, 4)
    return row


# ---------------------------------------------------------------- rows on disk
def _partial(out: Path) -> Path:
    return out.with_name(out.name + ".partial.jsonl")


def read_rows(out: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows a sweep has written to ``out`` and its partial file (later rows win)."""
    out = Path(out)
    rows: dict[str, dict[str, Any]] = {}
    if out.exists():
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(out)
        except Exception as exc:
            raise ConfigError(
                f"expected a Parquet table written by oculomotor sweep, got a file pyarrow "
                f"cannot read ({exc}); move it away or choose another --out",
                file=str(out),
            ) from exc
        if "run_id" not in table.column_names:
            raise ConfigError(
                "expected a sweep table (a run_id column), got columns "
                f"{table.column_names[:8]}; choose another --out",
                file=str(out),
            )
        for r in table.to_pylist():
            rows[r["run_id"]] = r
    part = _partial(out)
    if part.exists():
        for line in part.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue  # the last line of a sweep killed while writing it
            if isinstance(r, dict) and "run_id" in r:
                rows[r["run_id"]] = r
    return list(rows.values())


def _column_order(rows: Iterable[dict[str, Any]], swept: Sequence[str]) -> list[str]:
    seen: dict[str, None] = {k: None for k in (*swept, *FIXED_COLUMNS)}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    return list(seen)


def _write_parquet(out: Path, rows: list[dict[str, Any]], swept: Sequence[str]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = _column_order(rows, swept)
    arrays = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds and kinds <= {int, float} and float in kinds:
            vals = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:
            vals = [None if v is None else str(v) for v in vals]
        arrays[c] = pa.array(vals)
    table = pa.table(arrays)
    tmp = out.with_name(out.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, out)
    completed(out)


# ---------------------------------------------------------------- executors
def _process_pool(specs: Sequence[RunSpec], workers: int) -> Iterator[dict[str, Any]]:
    from oculomotor.children import worker_pool

    with _one_thread_each(), worker_pool(workers) as pool:  # its workers end with this process
        futures = [pool.submit(run_spec, s) for s in specs]
        try:
            for f in as_completed(futures):
                yield f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


@contextlib.contextmanager
def _one_thread_each() -> Iterator[None]:
    """Worker processes started in here get one math-library thread each: N workers already
    use N cores, and each one's BLAS spreading over every core as well only makes them
    contend (measured: 1.35x the CPU time per run with 2 workers on 2 cores)."""
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update({k: "1" for k in _THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def dask_client(scheduler: str | None, local_workers: int | None) -> Iterator[Any]:
    """A Dask client on the scheduler at ``scheduler``, or on a LocalCluster of
    ``local_workers`` processes (closed with the block); ConfigError naming the option when
    Dask is not installed or the scheduler cannot be reached. Shared by sweeps and reports."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise ConfigError(
            "expected Dask distributed to be installed for --scheduler / --dask-local "
            "(pip install 'oculomotor[sweep]'), got ImportError: " + str(exc),
            key="--scheduler" if scheduler else "--dask-local",
        ) from exc
    # the scheduler's and nannies' INFO lines would bury the progress bar
    for name in ("distributed", "distributed.nanny", "distributed.scheduler"):
        logging.getLogger(name).setLevel(logging.ERROR)
    cluster = None
    if scheduler is None:
        with _one_thread_each():
            cluster = LocalCluster(
                n_workers=local_workers or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(
                f"expected a reachable Dask scheduler, got {exc}", key="--scheduler"
            ) from exc
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _dask(
    specs: Sequence[RunSpec], scheduler: str | None, local_workers: int | None
) -> Iterator[dict[str, Any]]:
    with dask_client(scheduler, local_workers) as client:
        from dask.distributed import as_completed as dask_completed

        futures = [client.submit(run_spec, s, pure=False, key=f"run-{s.run_id}") for s in specs]
        for f in dask_completed(futures):
            yield f.result()


# ---------------------------------------------------------------- the sweep
@dataclass
class SweepReport:
    """A sweep's outcome. ``rows``, ``ok``, ``failed`` and ``errors`` count the whole table
    the sweep leaves in ``out`` (the rows of earlier invocations too: a resumed sweep's
    summary says what the file holds); ``ran`` and ``skipped`` are this invocation's."""

    out: Path
    planned: int
    skipped: int
    dropped: int  # rows of an earlier plan (other values, or edited files) left out
    ran: int
    errors: int
    failed: int
    wall_time_s: float
    built: dict[str, str]  # tuning -> "built" / "cached" / "online" / error text
    rows: int = 0
    ok: int = 0
    expect: str = "base"

    @property
    def runs_per_s(self) -> float:
        """Runs of this invocation per wall second (0 when none ran)."""
        return self.ran / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def summary(self) -> dict[str, Any]:
        """What ``oculomotor sweep`` prints (``--json``: this object; snake_case keys, units
        in their names)."""
        return {
            "out": str(self.out),
            "planned": self.planned,
            "rows": self.rows,
            "ok": self.ok,
            "failed_expect": self.failed,
            "dropped_earlier_plan": self.dropped,
            "errors": self.errors,
            "expect": self.expect,
            "ran": self.ran,
            "skipped_already_done": self.skipped,
            "wall_time_s": round(self.wall_time_s, 2),
            "runs_per_s": round(self.runs_per_s, 3),
        }


def _prebuild(plan: SweepPlan, todo: Sequence[RunSpec], stream: Stream) -> dict[str, str]:
    """Build (or load) each distinct tuning's laws once, here; runs of a tuning that cannot
    be built get its error."""
    from oculomotor.scenario import load_scenario

    status: dict[str, str] = {}
    first: dict[str, RunSpec] = {}
    for s in todo:
        first.setdefault(s.tuning, s)
    out = resolve(stream)
    for i, (law, spec) in enumerate(first.items()):
        if out is not None:
            shown = ", ".join(f"{k}={v}" for k, v in spec.values) or "the scenario's own"
            print(f"laws {i + 1}/{len(first)} ({spec.backend}): {shown}", file=out, flush=True)
        try:
            sc = load_scenario(spec.scenario, spec.values)
            _laws_for(spec, sc, stream)
            status[law] = spec.backend
        except OculomotorError as exc:
            status[law] = f"{type(exc).__name__}: {exc}"
    return status


def sweep_output(out: str | os.PathLike[str]) -> Any:
    """``--out`` of a sweep, as the one output rule (:mod:`oculomotor.outputs`) sees it: a
    Parquet file, its partial rows and its temporary table written beside it."""
    from oculomotor.outputs import Output

    return Output("--out", out, (".parquet",), siblings=(".partial.jsonl", ".tmp"))


def _check_run(
    out: str | os.PathLike[str], workers: int | None, scheduler: str | None, dask_local: int | None
) -> Path:
    """:func:`run_sweep`'s options checked (ConfigError naming the option); ``out`` as a path."""
    from oculomotor.outputs import check_outputs

    check_outputs([sweep_output(out)])
    out = Path(out)
    if scheduler is not None and dask_local is not None:
        raise ConfigError("expected --scheduler or --dask-local, got both", key="--scheduler")
    for name, n in (("--workers", workers), ("--dask-local", dask_local)):
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise ConfigError(f"expected an integer >= 1, got {n!r}", key=name)
    return out


def _collect(
    rows: Iterable[dict[str, Any]],
    out: Path,
    planned: int,
    n_todo: int,
    term: TextIO | None,
    on_row: Callable[[dict[str, Any]], None] | None,
) -> list[dict[str, Any]]:
    """The rows of the runs as they come, each appended to ``out``'s partial file at once,
    with a progress bar over the ``planned`` runs on ``term`` (none if None)."""
    from oculomotor.progress import progress_bar

    new: list[dict[str, Any]] = []
    bar = progress_bar(term, total=planned, initial=planned - n_todo, desc="  sweep", unit=" runs")
    with _partial(out).open("a") as part, bar:
        for row in rows:
            new.append(row)
            part.write(json.dumps(row, default=str) + "\n")
            part.flush()
            bar.update(1)
            if row["status"] == "error":
                bar.write(f"  run {row['run_id']} error: {row['error']}", file=term)
            if on_row is not None:
                on_row(row)
    return new


def run_sweep(
    plan: SweepPlan,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
    stream: Stream = STDERR,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepReport:
    """Run the plan's runs not yet in ``out`` (see the module) and write ``out``."""
    out = _check_run(out, workers, scheduler, dask_local)
    wall0 = time.perf_counter()
    old = read_rows(out)
    done = {r["run_id"] for r in old}
    todo = [s for s in plan.runs if s.run_id not in done]
    built = _prebuild(plan, todo, stream) if todo else {}
    todo = [
        dataclasses.replace(s, build_error=built[s.tuning])
        if built.get(s.tuning) not in ("explicit", "online")
        else s
        for s in todo
    ]
    new: list[dict[str, Any]] = []
    term = resolve(stream)
    if todo:
        if scheduler is not None or dask_local is not None:
            rows = _dask(todo, scheduler, dask_local)
        elif (workers or os.cpu_count() or 1) == 1 or len(todo) == 1:
            rows = (run_spec(s) for s in todo)
        else:
            rows = _process_pool(todo, workers or os.cpu_count() or 1)
        new = _collect(rows, out, len(plan.runs), len(todo), term, on_row)
    order = {s.run_id: s.index for s in plan.runs}
    by_id = {r["run_id"]: r for r in (*old, *new)}
    # the table holds this plan's runs: a row of an earlier plan (other values, or files
    # since edited: its run_id digests their contents) no longer describes these files
    stale = [i for i in by_id if i not in order]
    rows_all = sorted((by_id[i] for i in order if i in by_id), key=lambda r: order[r["run_id"]])
    if todo or stale or not out.exists():
        _write_parquet(out, rows_all, plan.columns)
    if _partial(out).exists():
        _partial(out).unlink()
    return SweepReport(
        out=out,
        planned=len(plan.runs),
        skipped=len(plan.runs) - len(todo),
        dropped=len(stale),
        ran=len(new),
        errors=sum(r["status"] == "error" for r in rows_all),
        failed=sum(r["status"] == "failed" for r in rows_all),
        wall_time_s=time.perf_counter() - wall0,
        built=built,
        rows=len(rows_all),
        ok=sum(r["status"] == "ok" for r in rows_all),
        expect=plan.expect,
    )
