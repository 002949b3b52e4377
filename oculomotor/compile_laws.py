"""``oculomotor compile``: build and cache the explicit laws of a head and behaviour.

For each distinct axis LP (pan and tilt share one when their limits agree): the smooth-pursuit
law over ``[psi, psi_dot, e, e_dot]`` and the minimum-time saccade laws for ``N = 1..max_n``
over ``[psi, psi_dot, e, e_dot, v_bar]``. Each build shows progress and is cached, so the second
call is a cache hit.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from oculomotor.automaton.config import Behavior
from oculomotor.control.cache import DiskCache
from oculomotor.control.explicit import CompiledLP, compile_lp
from oculomotor.control.lp import ParametricLP
from oculomotor.control.pursuit import build_pursuit
from oculomotor.control.saccade import build_saccades
from oculomotor.models.head import HeadPlant
from oculomotor.models.plant import AxisPlant, tracking_model

# Parameter boxes the laws are compiled over (radians, rad/s, rad/s^2): errors beyond them are
# handled by the online fallback.
SACCADE_ERROR_RAD = 0.3
ERROR_RATE_RAD_S = 1.0
V_BAR_RAD_S2 = 1.0


@dataclass(frozen=True)
class CompileJob:
    label: str
    lp: ParametricLP
    lower: np.ndarray
    upper: np.ndarray
    u_index: int


def jobs_for(
    head: HeadPlant, behavior: Behavior, max_n: int, *, with_pursuit: bool = True
) -> list[CompileJob]:
    jobs: list[CompileJob] = []
    seen: set[str] = set()
    for name, axis in (("pan", head.pan), ("tilt", head.tilt)):
        model = tracking_model(
            axis, head.camera.period_s, behavior.pursuit.target_speed_time_constant_s
        )
        pursuit = build_pursuit(model, behavior.pursuit)
        w = behavior.pursuit.window_rad
        r = axis.max_rate_rad_s
        cand = (
            []
            if not with_pursuit
            else [
                CompileJob(
                    f"pursuit-{name}",
                    pursuit.lp,
                    np.array([-1.0, -r, -w, -ERROR_RATE_RAD_S]),
                    np.array([1.0, r, w, ERROR_RATE_RAD_S]),
                    pursuit.u_index,
                )
            ]
        )
        sacc = build_saccades(model, behavior.saccade, pursuit)
        for N, lp in enumerate(sacc.horizons[:max_n], start=1):
            lo, hi = _saccade_box(axis)
            cand.append(CompileJob(f"saccade-N{N}-{name}", lp, lo, hi, lp.labels["u"].start))
        for job in cand:
            digest = job.lp.matrices().digest() + job.lower.tobytes().hex()
            if digest not in seen:
                seen.add(digest)
                jobs.append(job)
    return jobs


def _saccade_box(axis: AxisPlant) -> tuple[np.ndarray, np.ndarray]:
    r = axis.max_rate_rad_s
    lo = np.array([axis.angle_min_rad, -r, -SACCADE_ERROR_RAD, -ERROR_RATE_RAD_S, -V_BAR_RAD_S2])
    hi = np.array([axis.angle_max_rad, r, SACCADE_ERROR_RAD, ERROR_RATE_RAD_S, V_BAR_RAD_S2])
    return lo, hi


def _bar(stream: TextIO, label: str) -> Callable[[int, int], None]:
    t0 = time.perf_counter()
    last = [0.0]

    def cb(n_regions: int, pending: int) -> None:
        now = time.perf_counter()
        if now - last[0] > 0.25:
            last[0] = now
            stream.write(
                f"\r  {label:<18} {n_regions:7d} regions, {pending:6d} facet pieces "
                f"pending, {now - t0:6.1f} s"
            )
            stream.flush()

    return cb


def compile_all(
    jobs: list[CompileJob],
    cache: DiskCache,
    stream: TextIO = sys.stderr,
    max_regions: int | None = None,
) -> list[tuple[CompileJob, CompiledLP]]:
    out = []
    for job in jobs:
        compiled = compile_lp(
            job.lp,
            job.lower,
            job.upper,
            u_index=job.u_index,
            cache=cache,
            progress=_bar(stream, job.label),
            max_regions=max_regions,
        )
        stream.write("\r" + " " * 90 + "\r")
        out.append((job, compiled))
    return out


def format_table(results: list[tuple[CompileJob, CompiledLP]]) -> str:
    lines = [f"  {'law':<18}{'regions':>9}{'build s':>10}  {'cache':<5}  {'complete':<8}  path"]
    for job, c in results:
        lines.append(
            f"  {job.label:<18}{c.n_regions:>9}{c.build_time_s:>10.1f}  "
            f"{'hit' if c.from_cache else 'new':<5}  {'yes' if c.complete else 'NO':<8}"
            f"  {c.path}"
        )
    return "\n".join(lines)
