"""What a real camera does to a measurement, in one place, over any source (ideal or rendered).

A real camera delivers its image a frame or two after it took it, misses some frames, and now
and then reports something that is not the target. :class:`CameraEffects` wraps whatever
:class:`~oculomotor.sim.parts.MeasurementSource` a run uses and adds, from the scenario's
``[camera]`` (:class:`~oculomotor.scenario.model.CameraMode`):

* latency: the observation the eye gets at frame k is the one the source makes of the scene at
  frame ``k - latency_frames``, seen from the eye's pose then (the image was taken then); for
  the first ``latency_frames`` frames there is none. A lazy source (rendered frames) renders
  and searches the old frame only when the eye takes the frame in.
* dropout: with ``dropout_probability`` a frame has no detection.
* outliers: with ``outlier_probability`` the detection is replaced by a false one
  ``outlier_rad`` from it, in a uniformly random direction in the image.
* exposure (rendered only): the source is told where the scene and the camera were when the
  exposure began, ``exposure_s`` before the frame (the camera's pose interpolated between the
  two frames around it), and draws each shape smeared along its image motion.

Each effect draws from its own generator per eye (:func:`effect_rng`, from the scenario's seed),
once per frame processed whatever the draw decides, so turning one effect on leaves the draws
of the others, and of the source's own noise, as they were. With every effect at its default
the sources run unwrapped (:func:`with_effects`), so such runs are today's, bit for bit.
"""

from __future__ import annotations

import enum
import functools
import math
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from oculomotor.automaton.eye import Observation
from oculomotor.scenario.model import CameraMode
from oculomotor.sim.parts import EyePose, MeasurementSource, SceneAt

FrameResult = Observation | Callable[[], Observation | None] | None


class Effect(enum.IntEnum):
    """The random effects, each with its own stream (the value is part of its seed)."""

    DROPOUT = 1
    OUTLIER = 2


def effect_rng(seed: int, eye_index: int, effect: Effect) -> np.random.Generator:
    """The generator of one effect of one eye: the scenario's seed, spawned by (eye, effect)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(eye_index, int(effect))))


def _between(a: EyePose, b: EyePose, s: float) -> EyePose:
    """The pose a fraction ``s`` of the way from ``a`` to ``b`` (the unit's angles, linearly)."""
    return EyePose(
        b.mount, a.pan_rad + s * (b.pan_rad - a.pan_rad), a.tilt_rad + s * (b.tilt_rad - a.tilt_rad)
    )


class CameraEffects:
    """A measurement source as a real camera delivers it (see the module).

    source : the source wrapped; a rendered one (``lazy``) processes only the frames the eye
    takes in, and for an exposure it must offer ``observe_exposed(start_scene, start_pose,
    scene, pose)``.  mode : the scenario's camera.  seed, eye_index : the streams' seed.
    scene_at : the scene at any time (the exposure's start); period_s : the frame period.

    The loop calls :meth:`capture` once per frame (it returns the observation, None, or for
    a lazy source a function that makes it); :meth:`observe` is the same, made at once.
    """

    def __init__(
        self,
        source: MeasurementSource,
        mode: CameraMode,
        seed: int,
        eye_index: int,
        scene_at: Callable[[float], SceneAt] | None = None,
        period_s: float = 0.0,
    ):
        self.source = source
        self.latency = int(mode.latency_frames)
        self.dropout = float(mode.dropout_probability)
        self.outlier = float(mode.outlier_probability)
        self.outlier_rad = float(mode.outlier_rad)
        self.exposure_s = float(mode.exposure_s)
        self.scene_at = scene_at
        self.period_s = float(period_s)
        self.lazy = bool(getattr(source, "lazy", False))
        if self.exposure_s > 0 and (scene_at is None or period_s <= 0):
            raise ValueError("an exposure needs scene_at and period_s")
        self._dropout_rng = effect_rng(seed, eye_index, Effect.DROPOUT)
        self._outlier_rng = effect_rng(seed, eye_index, Effect.OUTLIER)
        # the frames taken, newest last: k - latency and the one before it (its pose starts
        # the exposure)
        self._past: deque[tuple[SceneAt, EyePose]] = deque(maxlen=self.latency + 2)
        self.dropped = 0  # frames processed without a detection because of the dropout
        self.outliers = 0  # false detections delivered

    def capture(self, scene: SceneAt, pose: EyePose) -> FrameResult:
        """The camera takes frame k: what reaches the eye now (frame ``k - latency``)."""
        past = self._past
        past.append((scene, pose))
        if len(past) <= self.latency:
            return None
        old_scene, old_pose = past[-1 - self.latency]
        before = past[-2 - self.latency][1] if len(past) >= self.latency + 2 else None
        if self.lazy:
            return functools.partial(self._process, old_scene, old_pose, before)
        return self._process(old_scene, old_pose, before)

    def observe(self, scene: SceneAt, pose: EyePose) -> Observation | None:
        got = self.capture(scene, pose)
        return got() if callable(got) else got

    def _measure(self, scene: SceneAt, pose: EyePose, before: EyePose | None) -> Observation | None:
        if self.exposure_s <= 0:
            return self.source.observe(scene, pose)
        assert self.scene_at is not None
        s = 1.0 - self.exposure_s / self.period_s
        start_pose = pose if before is None else _between(before, pose, s)
        start_scene = self.scene_at(scene.time_s - self.exposure_s)
        source: Any = self.source  # a rendered source (checked by with_effects)
        return source.observe_exposed(start_scene, start_pose, scene, pose)

    def _process(self, scene: SceneAt, pose: EyePose, before: EyePose | None) -> Observation | None:
        """The source's observation of one frame, then the dropout and the outlier."""
        obs = self._measure(scene, pose, before)
        drop = float(self._dropout_rng.random())
        u, direction = self._outlier_rng.random(2)
        if drop < self.dropout:
            self.dropped += 1
            return None
        if obs is not None and u < self.outlier:
            self.outliers += 1
            a = 2.0 * math.pi * float(direction)
            r = self.outlier_rad
            return Observation(obs.d_psi_rad + r * math.cos(a), obs.d_theta_rad + r * math.sin(a))
        return obs


def with_effects(
    sources: dict[str, MeasurementSource],
    names: Sequence[str],
    mode: CameraMode,
    seed: int,
    scene_at: Callable[[float], SceneAt],
    period_s: float,
) -> dict[str, MeasurementSource]:
    """Every eye's source (in ``names`` order, which numbers the streams) wrapped in
    :class:`CameraEffects`; unchanged when no effect is on."""
    if not mode.realistic:
        return sources
    out: dict[str, MeasurementSource] = {}
    for i, name in enumerate(names):
        src = sources[name]
        if mode.exposure_s > 0 and not hasattr(src, "observe_exposed"):
            raise TypeError(
                f"eye '{name}': camera.exposure_ms needs a source that draws an exposure "
                f"(a rendered one), got {type(src).__name__}"
            )
        out[name] = CameraEffects(src, mode, seed, i, scene_at, period_s)
    return out
