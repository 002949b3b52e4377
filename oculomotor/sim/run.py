"""The hybrid simulation loop (one tick = one camera frame), ideal measurements.

The measurement is a seam: :class:`MeasurementSource` turns the true scene into image errors;
ideal (exact ``K_im`` plus optional Gaussian noise) is the one here, rendered vision plugs in
later without touching the loop.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from oculomotor.automaton.chart import Mode, Transition
from oculomotor.automaton.eye import AxisLaws, EyeController, Measurement
from oculomotor.control.cache import DiskCache
from oculomotor.control.pursuit import OnlinePursuitLaw, build_pursuit
from oculomotor.control.saccade import OnlineMinTimeSaccadeLaw, build_saccades
from oculomotor.errors import ConfigError
from oculomotor.models import kinematics as kin
from oculomotor.models.estimator import KalmanConfig
from oculomotor.models.head import HeadPlant
from oculomotor.models.plant import AxisPlant, CameraAxisSim, tracking_model
from oculomotor.progress import STDERR, Stream
from oculomotor.sim.config import CameraKind, Scenario, StartMode
from oculomotor.sim.result import EyeTrace, SimResult

log = logging.getLogger(__name__)


class MeasurementSource(Protocol):
    def measure(
        self, pose: tuple[float, float], directions: list[np.ndarray], rng: np.random.Generator
    ) -> Measurement | None: ...


@dataclass(frozen=True)
class IdealCamera:
    """Exact image errors of the visible target nearest the image centre (+ noise)."""

    pinhole: kin.Pinhole
    noise_rad: float = 0.0

    def measure(
        self, pose: tuple[float, float], directions: list[np.ndarray], rng: np.random.Generator
    ) -> Measurement | None:
        best: tuple[float, float] | None = None
        for d in directions:
            dpsi, dth = kin.k_im(pose[0], pose[1], d)
            if not self.pinhole.in_view(dpsi, dth):
                continue
            if best is None or dpsi**2 + dth**2 < best[0] ** 2 + best[1] ** 2:
                best = (dpsi, dth)
        if best is None:
            return None
        if self.noise_rad > 0:
            n = rng.normal(0.0, self.noise_rad, 2)
            best = (best[0] + float(n[0]), best[1] + float(n[1]))
        return Measurement(*best)


LawFactory = Callable[[AxisPlant, Scenario], AxisLaws]


def online_laws(axis: AxisPlant, scenario: Scenario) -> AxisLaws:
    """Build one axis's pursuit and min-time saccade laws, solved online (HiGHS)."""
    b = scenario.behavior
    model = tracking_model(
        axis, scenario.head.camera.period_s, b.pursuit.target_speed_time_constant_s
    )
    pursuit = build_pursuit(model, b.pursuit)
    saccades = build_saccades(model, b.saccade, pursuit)
    return AxisLaws(
        model=model, pursuit=OnlinePursuitLaw(pursuit), saccade=OnlineMinTimeSaccadeLaw(saccades)
    )


def build_head_laws(
    scenario: Scenario, factory: LawFactory = online_laws
) -> tuple[AxisLaws, AxisLaws]:
    head: HeadPlant = scenario.head
    return factory(head.pan, scenario), factory(head.tilt, scenario)


def _kalman(scenario: Scenario) -> KalmanConfig:
    e = scenario.behavior.estimator
    return KalmanConfig(
        period_s=scenario.head.camera.period_s,
        jerk_psd=e.jerk_psd,
        meas_var_rad2=e.meas_var_rad2,
        init_rate_var=e.init_rate_var,
        init_accel_var=e.init_accel_var,
    )


def _eye_angles(scenario: Scenario, position: np.ndarray, t: np.ndarray) -> np.ndarray:
    """True target angles (pan, tilt) seen from an eye, per target. -> (n_targets, n, 2)."""
    out = np.zeros((len(scenario.targets), len(t), 2))
    for j, target in enumerate(scenario.targets):
        pts = target.point(t)
        for k in range(len(t)):
            out[j, k] = kin.angles_from_direction(kin.line_of_sight(position, pts[k]))
    out[..., 0] = np.unwrap(out[..., 0], axis=1)
    return out


BACKENDS = ("explicit", "online")


def head_laws(
    scenario: Scenario,
    backend: str = "explicit",
    cache: DiskCache | None = None,
    stream: Stream = STDERR,
) -> tuple[AxisLaws, AxisLaws]:
    """The laws (pan, tilt) of a scenario's behaviour.

    ``backend="explicit"`` (the default): piecewise-affine laws from the disk cache (``cache``,
    default the user cache), compiled with a progress bar on ``stream`` where missing;
    ``"online"``: the same LPs solved by HiGHS at every call.
    """
    if backend == "online":
        return build_head_laws(scenario)
    if backend != "explicit":
        raise ConfigError(f"expected one of {list(BACKENDS)}, got {backend!r}", key="backend")
    from oculomotor.compile_laws import explicit_laws

    return build_head_laws(scenario, explicit_laws(cache, stream))


def simulate(
    scenario: Scenario,
    laws: tuple[AxisLaws, AxisLaws] | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    backend: str = "explicit",
    cache: DiskCache | None = None,
) -> SimResult:
    """Run a scenario. ``laws`` (pan, tilt) default to :func:`head_laws` with ``backend``
    (explicit laws, compiled and cached on first use, or ``"online"``)."""
    wall0 = time.perf_counter()
    if scenario.camera.kind is not CameraKind.IDEAL:
        raise ConfigError(
            f"camera kind '{scenario.camera.kind.value}' is not available yet; use 'ideal'",
            file=scenario.source or None,
            key="camera.kind",
        )
    if laws is None:
        laws = head_laws(scenario, backend, cache)
    Ts = scenario.head.camera.period_s
    n = round(scenario.duration_s / Ts)
    t = np.arange(n) * Ts
    rng = scenario.rng()
    cam = scenario.head.camera
    source = IdealCamera(
        kin.Pinhole(cam.width_px, cam.height_px, cam.fov_h_rad), scenario.camera.noise_rad
    )
    sims = (CameraAxisSim(scenario.head.pan, Ts), CameraAxisSim(scenario.head.tilt, Ts))
    kalman = _kalman(scenario)
    transitions: list[Transition] = []
    eyes: dict[str, EyeTrace] = {}
    controllers: list[tuple[EyeController, np.ndarray, list[list[float]], np.ndarray]] = []
    for spec in scenario.eyes:
        pos = np.array(spec.position_m, dtype=float)
        truth = _eye_angles(scenario, pos, t)
        start = Mode.SMOOTH_PURSUIT if spec.start is StartMode.ON_TARGET else Mode.SCAN
        ctl = EyeController(
            spec.name, scenario.behavior, laws, kalman, transitions.append, start=start
        )
        if spec.start is StartMode.ON_TARGET:
            dt = 1e-4
            near = _eye_angles(scenario, pos, np.array([-dt, dt]))[0]
            rates = (near[1] - near[0]) / (2 * dt)
            a0 = truth[0, 0]
            ctl.init_on_target((a0[0], a0[1]), (rates[0], rates[1]))
            state = [[a0[0], rates[0]], [a0[1], rates[1]]]
        else:
            state = [[spec.pan_rad, 0.0], [spec.tilt_rad, 0.0]]
        eyes[spec.name] = EyeTrace.empty(n)
        controllers.append((ctl, pos, state, truth))
    for k in range(n):
        for ctl, _pos, state, truth in controllers:
            tr = eyes[ctl.name]
            pose = (state[0][0], state[1][0])
            dirs = [
                kin.direction_from_angles(truth[j, k, 0], truth[j, k, 1])
                for j in range(truth.shape[0])
            ]
            meas = source.measure(pose, dirs, rng)
            out = ctl.tick(
                k, float(t[k]), ((state[0][0], state[0][1]), (state[1][0], state[1][1])), meas
            )
            tr.pan[k], tr.pan_rate[k] = state[0]
            tr.tilt[k], tr.tilt_rate[k] = state[1]
            tr.target_pan[k], tr.target_tilt[k] = truth[0, k]
            tr.err_pan[k] = kin.wrap_angle(truth[0, k, 0] - state[0][0])
            tr.err_tilt[k] = truth[0, k, 1] - state[1][0]
            tr.mode[k] = out.mode.value
            tr.visible[k] = meas is not None
            tr.horizon_pan[k], tr.horizon_tilt[k] = out.horizon
            for i in range(2):
                a, r, u = sims[i].step(state[i][0], state[i][1], out.u[i])
                state[i][0], state[i][1] = a, r
                (tr.u_pan if i == 0 else tr.u_tilt)[k] = u
        if progress is not None:
            progress(k + 1, n)
    return SimResult(
        scenario=scenario.name,
        period_s=Ts,
        window_rad=scenario.behavior.pursuit.window_rad,
        t=t,
        eyes=eyes,
        transitions=transitions,
        wall_time_s=time.perf_counter() - wall0,
    )
