"""A measurement source from images: the scene rendered from the eye's pose, then the detector.

:class:`RenderedSource` is what a robot runs, on synthetic frames: each frame it is asked for
(the loop asks lazily: only when the eye takes the frame in, never during a saccade or a scan
move), the targets are drawn as discs of their angular size at their true directions over the
scenario's background, with sensor noise and the distractors placed around the head, and
:class:`~oculomotor.vision.detect.Detector` finds the target, or says it is not there. The
image errors come from the detected pixel through the camera model (``Pinhole``), the inverse
of the projection the renderer used, so the two agree with ``K_im``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from oculomotor.automaton.eye import Observation
from oculomotor.models import kinematics as kin
from oculomotor.models.geometry import spherical_point
from oculomotor.sim.parts import EyePose, SceneAt
from oculomotor.vision.detect import Detector
from oculomotor.vision.render import Background, Disc, Renderer


class Distractor(NamedTuple):
    """Something else in the scene: a head-frame point, its radius, grey level and shape."""

    point: tuple[float, float, float]
    radius_m: float
    level: float
    shape: str


def place_distractors(n: int, rng: np.random.Generator) -> tuple[Distractor, ...]:
    """``n`` distractors at random directions around the head, 1.5-4 m away: lighter discs,
    dark squares and dark rings (the shapes the detector must not take for the target)."""
    out = []
    for _ in range(n):
        az = rng.uniform(-math.pi, math.pi)
        el = math.asin(rng.uniform(-0.7, 0.7))
        r = rng.uniform(1.5, 4.0)
        shape = ("disc", "square", "ring")[int(rng.integers(3))]
        level = float(rng.uniform(85, 115)) if shape == "disc" else float(rng.uniform(0, 40))
        point = spherical_point(az, el, r)
        out.append(Distractor(point, float(rng.uniform(0.03, 0.08)), level, shape))
    return tuple(out)


class RenderedSource:
    """Frames rendered and searched by the detector (a
    :class:`~oculomotor.sim.parts.MeasurementSource`). ``radii_m``: each scene point's
    radius (the scenario's targets, in order). ``frames`` counts the frames rendered and
    searched; ``found`` those with a detection."""

    lazy = True  # the loop asks only for frames an eye takes in

    def __init__(
        self,
        pinhole: kin.Pinhole,
        radii_m: Sequence[float],
        background: Background,
        sensor_noise: float,
        rng: np.random.Generator,
        distractors: Sequence[Distractor] = (),
        min_confidence: float = 0.5,
    ):
        self.pinhole = pinhole
        self.radii_m = tuple(float(r) for r in radii_m)
        self.renderer = Renderer(pinhole, background, noise_std=sensor_noise, rng=rng)
        self.detector = Detector(pinhole, min_confidence=min_confidence)
        self.distractors = tuple(distractors)
        self.frames = 0
        self.found = 0
        self.last_frame: np.ndarray | None = None

    def _disc(
        self, pose: EyePose, point: tuple[float, float, float], radius: float, **kw: object
    ) -> Disc | None:
        d = pose.mount.sight(point)
        if d is None:
            return None
        dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if dist <= radius:
            return None
        dpsi, dth = kin.k_im_xyz(pose.pan_rad, pose.tilt_rad, d[0], d[1], d[2])
        if abs(dpsi) >= math.pi / 2:  # behind the camera
            return None
        return Disc(dpsi, dth, math.asin(radius / dist), **kw)  # type: ignore[arg-type]

    def _discs(self, scene: SceneAt, pose: EyePose) -> list[Disc | None]:
        """Every target's disc, then every distractor's (None: not drawn)."""
        discs = [
            self._disc(pose, point, radius)
            for point, radius in zip(scene.points, self.radii_m, strict=True)
        ]
        for dis in self.distractors:
            discs.append(
                self._disc(
                    pose, dis.point, dis.radius_m, level=dis.level, kind="distractor",
                    shape=dis.shape,
                )
            )  # fmt: skip
        return discs

    def render(
        self, scene: SceneAt, pose: EyePose, start: tuple[SceneAt, EyePose] | None = None
    ) -> np.ndarray:
        """The frame the eye's camera takes of ``scene`` at ``pose``; with ``start`` (the
        scene and pose when the exposure began), each disc smeared along its image motion
        since then (motion blur)."""
        discs = self._discs(scene, pose)
        if start is not None:
            for i, (end, begin) in enumerate(zip(discs, self._discs(*start), strict=True)):
                if end is not None and begin is not None:
                    discs[i] = end._replace(
                        blur_psi_rad=begin.d_psi_rad - end.d_psi_rad,
                        blur_theta_rad=begin.d_theta_rad - end.d_theta_rad,
                    )
        return self.renderer.render(d for d in discs if d is not None)

    def observe(self, scene: SceneAt, pose: EyePose) -> Observation | None:
        return self._detect(self.render(scene, pose))

    def observe_exposed(
        self, start_scene: SceneAt, start_pose: EyePose, scene: SceneAt, pose: EyePose
    ) -> Observation | None:
        """The observation of a frame exposed from ``(start_scene, start_pose)`` to
        ``(scene, pose)`` (:mod:`oculomotor.sim.camera`)."""
        return self._detect(self.render(scene, pose, (start_scene, start_pose)))

    def _detect(self, frame: np.ndarray) -> Observation | None:
        self.last_frame = frame
        self.frames += 1
        det = self.detector.detect(frame)
        if det is None:
            return None
        self.found += 1
        return Observation(det.d_psi_rad, det.d_theta_rad)
