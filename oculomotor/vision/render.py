"""Synthetic camera frames: a background, black target discs, distractors and sensor noise.

Pixel coordinates follow :class:`~oculomotor.models.kinematics.Pinhole`: continuous, the image
spans ``[0, width] x [0, height]``, ``u`` to the right and ``v`` down, and pixel column ``i``
covers ``[i, i + 1)`` with its centre at ``i + 0.5`` (rows alike).  Every shape is drawn with
its exact sub-pixel centre: each pixel takes the fraction of its area the shape covers, so the
grey-level centroid of a drawn disc is its true centre.

Backgrounds (:class:`Background`)
---------------------------------
* ``uniform``: ``level`` everywhere.
* ``gradient``: a linear ramp of ``contrast`` grey levels across the frame, in a direction
  drawn from ``seed``.
* ``texture``: smooth random noise (random values on a coarse grid, upsampled and blurred),
  ``level +- contrast / 2``.
* ``clutter``: a texture plus random grey rectangles, line segments and elongated ellipses.
  Clutter is never as dark as a target (its greys are at least :data:`CLUTTER_MIN_GREY`) and
  never disc-shaped: rectangles are at least 1.5 times as long as wide, ellipses 2.5 times.

A background depends only on ``(background, width, height)`` and is computed once and cached.

Sensor noise and its approximations
-----------------------------------
Rendering a frame costs about a frame copy plus work in the shapes' windows, not full-frame
float arithmetic.  A :class:`Renderer` draws, once, a field of Gaussian samples a little
larger than the frame (by :data:`NOISE_FIELD_MARGIN_PX` each way) and from it a bank of
:data:`BANK_FRAMES` noisy backgrounds, ``round(background + noise)``, each with the field
shifted by a different offset.  A frame is one of them, picked at random, with every shape
drawn over the noise-free background in its own window, and in that window, widened by
:data:`FRESH_NOISE_MARGIN_PX` (what a detector looks at around a shape), noise from a
random window of the field.  So

* away from the shapes, the noise patterns recur from frame to frame (one of
  :data:`BANK_FRAMES`); near them, each frame has its own;
* the noise is drawn by the inverse normal distribution at 65536 equally likely levels (its
  tails stop at about 4.3 standard deviations), scaled to the exact standard deviation.

Discs (:class:`Disc`)
---------------------
A ``"target"`` is a black (``level`` 0 by default) disc.  A ``"distractor"`` is one of

* ``shape="disc"``: a *lighter* disc, ``level >= DISTRACTOR_MIN_DISC_LEVEL`` (typically
  90-110): a dark-grey spot a detector must not take for the black target;
* ``shape="square"``: a dark square (any ``level``, may be black) of side ``2 radius``,
  turned by ``angle_rad``;
* ``shape="ring"``: a dark annulus of outer radius ``radius`` and inner radius
  :data:`RING_INNER_RATIO` times that.

Shapes are drawn as seen in the image: a circle (or square) of radius ``f tan(radius_rad)``
pixels around the projection of its direction (the small-disc approximation of the true,
slightly elongated off-axis projection).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numba
import numpy as np
from numpy.typing import NDArray

from oculomotor import values as v
from oculomotor.errors import ConfigError
from oculomotor.models.kinematics import Pinhole
from oculomotor.progress import announce_compiles

announce_compiles()  # one line on stderr when a kernel below is compiled, not loaded

DISC_KINDS = ("target", "distractor")
DISC_SHAPES = ("disc", "square", "ring")


CLUTTER_MIN_GREY = 75
"""The darkest clutter grey: mid to dark grey, never as dark as a target."""

DISTRACTOR_MIN_DISC_LEVEL = 80.0
"""A distractor drawn as a disc must be at least this light (a darker one would be a target)."""

RING_INNER_RATIO = 0.6
"""Inner radius of a ring distractor as a fraction of its outer radius."""
_RING_INNER_RATIO = RING_INNER_RATIO  # the compiled code's copy (a global it freezes)

BANK_FRAMES = 8
"""Noisy backgrounds a renderer keeps; each frame starts from one of them, picked at random."""

NOISE_FIELD_MARGIN_PX = 16
"""The noise field exceeds the frame by this much in width and height."""

FRESH_NOISE_MARGIN_PX = 6
"""Fresh noise reaches this far past each shape's window (the detector's window margin)."""

BLUR_STEP_PX = 0.25
"""A blurred shape is averaged over positions this far apart along its image path."""

MAX_BLUR_POSITIONS = 256
"""At most this many positions per blurred shape (a 64-pixel streak)."""

_TEXTURE_CELL_PX = 16  # feature size of the smooth texture
_CLUTTER_AREA_PX = 5000  # one clutter item per this many pixels
_SUPERSAMPLE = 4  # sub-samples per pixel side for squares


@dataclass(frozen=True)
class Background:
    """What the camera sees behind the targets.

    Parameters
    ----------
    kind : ``"uniform"``, ``"gradient"``, ``"texture"`` or ``"clutter"`` (see the module).
    level : mean grey level, 0-255.
    contrast : peak-to-peak grey levels of the gradient or texture (0-255); ignored by
        ``uniform``.  ``level - contrast / 2`` must be at least
        :data:`oculomotor.values.MIN_BACKGROUND_GREY` and ``level + contrast / 2`` at most 255.
    seed : seeds the gradient direction, the texture and the clutter.
    """

    kind: str = "uniform"
    level: float = 170.0
    contrast: float = 60.0
    seed: int = 0

    def __post_init__(self) -> None:
        v.CAMERA_BACKGROUND.check(self.kind, key="camera.background.kind")
        v.CAMERA_BACKGROUND_LEVEL.check(self.level, key="camera.background.level")
        v.CAMERA_BACKGROUND_CONTRAST.check(self.contrast, key="camera.background.contrast")
        v.BACKGROUND_SEED.check(self.seed)
        v.check_grey_range(self.kind, self.level, self.contrast, key="camera.background")

    def image(self, width_px: int, height_px: int) -> NDArray[np.float32]:
        """The noise-free background, float32 ``(height, width)``, read-only and cached."""
        return _background_image(self, int(width_px), int(height_px))


@functools.lru_cache(maxsize=16)
def _background_u8(bg: Background, width: int, height: int) -> NDArray[np.uint8]:
    """The background rounded to grey levels, read-only and cached."""
    img = np.asarray(cv2.convertScaleAbs(bg.image(width, height)), dtype=np.uint8)
    img.setflags(write=False)
    return img


@functools.lru_cache(maxsize=1)
def _normal_levels() -> NDArray[np.float32]:
    """The standard normal distribution's quantiles at 65536 equally likely levels, scaled to
    unit variance: a 16-bit uniform index into it is a (discretised) standard normal sample."""
    from scipy.special import ndtri

    levels = ndtri((np.arange(65536, dtype=np.float64) + 0.5) / 65536.0)
    levels /= math.sqrt(float(np.mean(levels * levels)))
    out = levels.astype(np.float32)
    out.setflags(write=False)
    return out


def _gaussian_field(
    rng: np.random.Generator, height: int, width: int, std: float
) -> NDArray[np.float32]:
    """Zero-mean Gaussian samples of standard deviation ``std``, float32 ``(height, width)``
    (inverse-distribution sampling from ``rng``'s random bytes: several times faster than
    ``rng.standard_normal``)."""
    index = np.frombuffer(rng.bytes(2 * height * width), dtype=np.uint16)
    levels = _normal_levels() * np.float32(std)
    return np.asarray(levels[index].reshape(height, width), dtype=np.float32)


@functools.lru_cache(maxsize=16)
def _background_image(bg: Background, width: int, height: int) -> NDArray[np.float32]:
    rng = np.random.default_rng(int(bg.seed))
    half = bg.contrast / 2.0
    if bg.kind == "uniform":
        img = np.full((height, width), bg.level, dtype=np.float32)
    elif bg.kind == "gradient":
        phi = rng.uniform(0.0, 2.0 * math.pi)
        xs = np.arange(width, dtype=np.float32) + 0.5 - width / 2.0
        ys = np.arange(height, dtype=np.float32) + 0.5 - height / 2.0
        ramp = math.cos(phi) * xs[None, :] + math.sin(phi) * ys[:, None]
        span = float(np.abs(ramp).max()) or 1.0
        img = (bg.level + half * ramp / span).astype(np.float32)
    else:
        img = (bg.level + half * _smooth_noise(rng, width, height)).astype(np.float32)
        if bg.kind == "clutter":
            img = _draw_clutter(img, rng)
    img = np.clip(img, 0.0, 255.0).astype(np.float32)
    img.setflags(write=False)
    return img


def _smooth_noise(rng: np.random.Generator, width: int, height: int) -> NDArray[np.float32]:
    """Smooth zero-mean noise in ``[-1, 1]`` with features of about ``_TEXTURE_CELL_PX``."""
    cw = max(2, math.ceil(width / _TEXTURE_CELL_PX) + 1)
    ch = max(2, math.ceil(height / _TEXTURE_CELL_PX) + 1)
    coarse = rng.standard_normal((ch, cw)).astype(np.float32)
    fine = cv2.resize(coarse, (width, height), interpolation=cv2.INTER_CUBIC)
    blurred = cv2.GaussianBlur(fine, (0, 0), _TEXTURE_CELL_PX / 4.0)
    smooth: NDArray[np.float32] = np.asarray(blurred, dtype=np.float32)
    smooth = smooth - np.float32(smooth.mean())
    peak = float(np.abs(smooth).max()) or 1.0
    return np.asarray(smooth / np.float32(peak), dtype=np.float32)


def _grey(rng: np.random.Generator) -> int:
    """A clutter grey: mostly mid-to-dark grey, sometimes light; never target-dark."""
    if rng.random() < 0.7:
        return int(rng.integers(CLUTTER_MIN_GREY, 151))
    return int(rng.integers(190, 246))


def _draw_clutter(img: NDArray[np.float32], rng: np.random.Generator) -> NDArray[np.float32]:
    height, width = img.shape
    canvas = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    size = min(width, height)
    count = max(4, round(width * height / _CLUTTER_AREA_PX))
    for _ in range(count):
        what = rng.integers(0, 3)
        cx, cy = float(rng.uniform(0, width)), float(rng.uniform(0, height))
        angle = float(rng.uniform(0.0, 180.0))
        grey = _grey(rng)
        if what == 0:  # rotated rectangle, elongated
            short = float(rng.uniform(3.0, 0.08 * size + 3.0))
            long = short * float(rng.uniform(1.5, 6.0))
            box = cv2.boxPoints(((cx, cy), (long, short), angle))
            cv2.fillConvexPoly(canvas, np.rint(box * 16).astype(np.int32), grey, cv2.LINE_AA, 4)
        elif what == 1:  # line segment
            length = float(rng.uniform(0.05, 0.4)) * size
            dx, dy = (
                0.5 * length * math.cos(math.radians(angle)),
                0.5 * length * math.sin(math.radians(angle)),
            )
            p0 = (round((cx - dx) * 16), round((cy - dy) * 16))
            p1 = (round((cx + dx) * 16), round((cy + dy) * 16))
            thick = int(rng.integers(1, 5))
            cv2.line(canvas, p0, p1, grey, thick, cv2.LINE_AA, 4)
        else:  # elongated ellipse ("blob")
            minor = float(rng.uniform(2.0, 0.04 * size + 2.0))
            major = minor * float(rng.uniform(2.5, 5.0))
            centre = (round(cx * 16), round(cy * 16))
            axes = (round(major * 16), round(minor * 16))
            cv2.ellipse(canvas, centre, axes, angle, 0.0, 360.0, grey, -1, cv2.LINE_AA, 4)
    return canvas.astype(np.float32)


class Disc(NamedTuple):
    """A target or distractor, as the camera sees it.

    Attributes
    ----------
    d_psi_rad, d_theta_rad : image errors of its centre (left and up positive).
    radius_rad : angular radius (> 0).
    level : grey level it is drawn with (0 = black target).
    kind : ``"target"`` or ``"distractor"``.
    shape : ``"disc"``, ``"square"`` or ``"ring"`` (a target is always a disc; see the module).
    angle_rad : rotation of a square in the image.
    blur_psi_rad, blur_theta_rad : where its centre was when the exposure began, relative to
        where it is at its end (motion blur: a disc or ring is drawn as the average of its
        coverage along the straight image path between the two; a square is not blurred).
    """

    d_psi_rad: float
    d_theta_rad: float
    radius_rad: float
    level: float = 0.0
    kind: str = "target"
    shape: str = "disc"
    angle_rad: float = 0.0
    blur_psi_rad: float = 0.0
    blur_theta_rad: float = 0.0


class Projected(NamedTuple):
    """A disc in pixels: its centre ``(u_px, v_px)`` and radius."""

    u_px: float
    v_px: float
    radius_px: float


def _check_disc(disc: Disc, i: int) -> None:
    key = f"discs[{i}]"
    if disc.kind not in DISC_KINDS:
        raise ConfigError(f"expected one of {', '.join(DISC_KINDS)}, got {disc.kind!r}", key=key)
    if disc.shape not in DISC_SHAPES:
        raise ConfigError(
            f"expected one of {', '.join(DISC_SHAPES)}, got {disc.shape!r}", key=f"{key}.shape"
        )
    if disc.kind == "target" and disc.shape != "disc":
        raise ConfigError(f"expected a target to be a disc, got {disc.shape!r}", key=f"{key}.shape")
    for name in ("d_psi_rad", "d_theta_rad", "angle_rad", "blur_psi_rad", "blur_theta_rad"):
        val = getattr(disc, name)
        if not math.isfinite(val):
            raise ConfigError(f"expected a finite angle, got {val!r}", key=f"{key}.{name}")
    if not (math.isfinite(disc.radius_rad) and 0.0 < disc.radius_rad < math.pi / 2.0):
        raise ConfigError(
            f"expected an angular radius in (0, pi/2), got {disc.radius_rad!r}",
            key=f"{key}.radius_rad",
        )
    if not (math.isfinite(disc.level) and 0.0 <= disc.level <= 255.0):
        raise ConfigError(
            f"expected a grey level in [0, 255], got {disc.level!r}", key=f"{key}.level"
        )
    if (
        disc.kind == "distractor"
        and disc.shape == "disc"
        and disc.level < DISTRACTOR_MIN_DISC_LEVEL
    ):
        raise ConfigError(
            f"expected a distractor disc at least {DISTRACTOR_MIN_DISC_LEVEL:g} grey levels "
            f"light (a darker one is a target), got {disc.level!r}",
            key=f"{key}.level",
        )


def _disc_coverage(
    dx: NDArray[np.float32], dy: NDArray[np.float32], r: float
) -> NDArray[np.float32]:
    """Fraction of each pixel inside a circle of radius ``r`` (pixel centre offsets ``dx, dy``).

    The coverage ramps linearly over one pixel across the edge: ``clip(r + 1/2 - d, 0, 1)``
    with ``d`` the distance of the pixel centre, symmetric about the centre (no bias)."""
    d = np.sqrt(dx[None, :] ** 2 + dy[:, None] ** 2)
    return np.clip(np.float32(r + 0.5) - d, 0.0, 1.0)


def _square_coverage(
    x0: int, y0: int, nx: int, ny: int, u: float, v: float, half: float, angle: float
) -> NDArray[np.float32]:
    """Fraction of each pixel inside a square, by ``_SUPERSAMPLE``-squared sub-samples."""
    s = _SUPERSAMPLE
    sub = (np.arange(s, dtype=np.float32) + 0.5) / s
    xs = (np.arange(x0, x0 + nx, dtype=np.float32)[:, None] + sub[None, :]).ravel() - u
    ys = (np.arange(y0, y0 + ny, dtype=np.float32)[:, None] + sub[None, :]).ravel() - v
    c, sn = math.cos(angle), math.sin(angle)
    xr = c * xs[None, :] + sn * ys[:, None]
    yr = -sn * xs[None, :] + c * ys[:, None]
    inside = ((np.abs(xr) <= half) & (np.abs(yr) <= half)).astype(np.float32)
    return np.asarray(inside.reshape(ny, s, nx, s).mean(axis=(1, 3)), dtype=np.float32)


class Renderer:
    """Draws grayscale frames of a pinhole camera.

    Parameters
    ----------
    pinhole : the camera.
    background : what lies behind the discs (cached per background and size).
    noise_std : standard deviation of additive Gaussian sensor noise, grey levels (>= 0).
        Drawn once per renderer (a noise field and :data:`BANK_FRAMES` noisy backgrounds);
        each frame is one noisy background picked at random with fresh noise around every
        shape (see the module: the background's noise patterns recur across frames).
    rng : a generator, a seed, or ``None`` for a fresh random one.  The noise is drawn from it
        at construction, and each frame's choices (which noisy background, which windows of
        the noise field) from the generator :attr:`rng` holds then.
    """

    def __init__(
        self,
        pinhole: Pinhole,
        background: Background | None = None,
        noise_std: float = 2.0,
        rng: np.random.Generator | int | None = None,
    ) -> None:
        if not isinstance(pinhole, Pinhole):
            raise ConfigError(f"expected a Pinhole, got {type(pinhole).__name__}", key="camera")
        if background is None:
            background = Background()
        if not isinstance(background, Background):
            raise ConfigError(
                f"expected a Background, got {type(background).__name__}", key="camera.background"
            )
        self.pinhole = pinhole
        self.background = background
        self.noise_std = float(v.RENDER_NOISE.check(noise_std))
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        w, h = pinhole.width_px, pinhole.height_px
        self._bg = background.image(w, h)
        # the noise-free background with the shapes of the frame being drawn; every shape's
        # window is put back to the background once the frame is out
        self._clean = self._bg.copy()
        self._field: NDArray[np.float32] | None = None
        self._bank: tuple[NDArray[np.uint8], ...] = (_background_u8(background, w, h),)
        if self.noise_std > 0.0:
            m = NOISE_FIELD_MARGIN_PX
            self._field = _gaussian_field(self.rng, h + m, w + m, self.noise_std)
            offsets = self.rng.choice((m + 1) * (m + 1), size=BANK_FRAMES, replace=False)
            self._bank = tuple(
                np.asarray(
                    cv2.add(self._bg, self._field[oy : oy + h, ox : ox + w], dtype=cv2.CV_8U),
                    dtype=np.uint8,
                )
                for oy, ox in (divmod(int(o), m + 1) for o in offsets)
            )

    def project(self, disc: Disc) -> Projected | None:
        """Centre and radius of ``disc`` in pixels, or ``None`` when it is behind the camera."""
        try:
            u, v = self.pinhole.pixel_from_angles(disc.d_psi_rad, disc.d_theta_rad)
        except ValueError:
            return None
        return Projected(u, v, self.pinhole.focal_px * math.tan(disc.radius_rad))

    def render(self, discs: Iterable[Disc] = ()) -> NDArray[np.uint8]:
        """One frame, uint8 ``(height, width)``; later discs are drawn over earlier ones.

        A disc partly outside the frame is drawn clipped; one behind the camera or wholly
        outside the frame is skipped.
        """
        discs = list(discs)
        for i, disc in enumerate(discs):
            _check_disc(disc, i)
        h, w = self._bg.shape
        pick = self.rng.random(1 + 2 * len(discs))
        frame = self._bank[int(pick[0] * len(self._bank))].copy()
        shapes = []
        for disc in discs:
            p = self.project(disc)
            if p is None:
                continue
            u, v, r = p
            kind = _SHAPE_CODES[disc.shape]
            du, dv, n_sub = self._streak(disc, u, v) if kind != _SQUARE else (0.0, 0.0, 1)
            reach = r * (math.sqrt(2.0) if kind == _SQUARE else 1.0) + 1.0
            x0, x1 = (
                max(0, math.floor(min(u, u + du) - reach)),
                min(w, math.ceil(max(u, u + du) + reach)),
            )
            y0, y1 = (
                max(0, math.floor(min(v, v + dv) - reach)),
                min(h, math.ceil(max(v, v + dv) + reach)),
            )
            if x0 < x1 and y0 < y1:  # else wholly outside the frame
                shapes.append(
                    (kind, x0, y0, x1, y1, u, v, r, disc.angle_rad, disc.level, du, dv, n_sub)
                )
        if shapes:
            field = self._field
            _draw_frame(
                np.array(shapes, dtype=np.float64),
                pick[1:],
                self._clean,
                self._bg,
                self._bg if field is None else field,
                field is not None,
                FRESH_NOISE_MARGIN_PX,
                frame,
            )
        return frame

    def _streak(self, disc: Disc, u: float, v: float) -> tuple[float, float, int]:
        """A blurred disc's path in pixels (from its end ``(u, v)`` to its start) and how many
        positions along it are averaged (one per :data:`BLUR_STEP_PX`; 1: not blurred)."""
        if disc.blur_psi_rad == 0.0 and disc.blur_theta_rad == 0.0:
            return 0.0, 0.0, 1
        try:
            u0, v0 = self.pinhole.pixel_from_angles(
                disc.d_psi_rad + disc.blur_psi_rad, disc.d_theta_rad + disc.blur_theta_rad
            )
        except ValueError:
            return 0.0, 0.0, 1
        du, dv = u0 - u, v0 - v
        n = min(MAX_BLUR_POSITIONS, 1 + math.ceil(math.hypot(du, dv) / BLUR_STEP_PX))
        return du, dv, n

    def _draw(self, frame: NDArray[np.float32], disc: Disc) -> tuple[int, int, int, int] | None:
        """Draw ``disc`` into ``frame`` (float, noise-free); its window ``(x0, y0, x1, y1)``,
        or ``None`` when nothing of it is in the frame."""
        p = self.project(disc)
        if p is None:
            return None
        h, w = frame.shape
        u, v, r = p
        reach = r * (math.sqrt(2.0) if disc.shape == "square" else 1.0) + 1.0
        x0, x1 = max(0, math.floor(u - reach)), min(w, math.ceil(u + reach))
        y0, y1 = max(0, math.floor(v - reach)), min(h, math.ceil(v + reach))
        if x0 >= x1 or y0 >= y1:
            return None  # wholly outside the frame
        if disc.shape == "square":
            alpha = _square_coverage(x0, y0, x1 - x0, y1 - y0, u, v, r, disc.angle_rad)
        else:
            dx = np.arange(x0, x1, dtype=np.float32) + np.float32(0.5 - u)
            dy = np.arange(y0, y1, dtype=np.float32) + np.float32(0.5 - v)
            alpha = _disc_coverage(dx, dy, r)
            if disc.shape == "ring":
                alpha = alpha - _disc_coverage(dx, dy, RING_INNER_RATIO * r)
        roi = frame[y0:y1, x0:x1]
        roi += alpha * (np.float32(disc.level) - roi)
        return x0, y0, x1, y1


_DISC, _RING, _SQUARE = 0, 1, 2
_SHAPE_CODES = {"disc": _DISC, "ring": _RING, "square": _SQUARE}


@numba.njit(cache=True, nogil=True)
def _draw_shape(shape: np.ndarray, clean: np.ndarray) -> None:
    """Draw one row of :func:`_draw_frame`'s ``shapes`` over ``clean`` in its window."""
    sub = _SUPERSAMPLE
    kind = int(shape[0])
    x0, y0, x1, y1 = int(shape[1]), int(shape[2]), int(shape[3]), int(shape[4])
    u, v, r, angle = shape[5], shape[6], shape[7], shape[8]
    level = np.float32(shape[9])
    hole = _RING_INNER_RATIO * r if kind == _RING else -1.0
    n_sub = int(shape[12])
    if n_sub > 1:  # motion blur: a disc or ring's coverage averaged along its path
        du, dv = shape[10], shape[11]
        for j in range(y1 - y0):
            row = clean[y0 + j, x0:x1]
            for i in range(x1 - x0):
                acc = 0.0
                for s in range(n_sub):
                    f = s / (n_sub - 1)
                    dx = x0 + i + 0.5 - (u + f * du)
                    dy = y0 + j + 0.5 - (v + f * dv)
                    d = math.sqrt(dx * dx + dy * dy)
                    a = min(max(r + 0.5 - d, 0.0), 1.0)
                    if hole > 0.0:
                        a -= min(max(hole + 0.5 - d, 0.0), 1.0)
                    acc += a
                row[i] += np.float32(acc / n_sub) * (level - row[i])
        return
    # the square's sub-samples in float32, as _square_coverage takes them
    cs, sn = np.float32(math.cos(angle)), np.float32(math.sin(angle))
    uf, vf, rf = np.float32(u), np.float32(v), np.float32(r)
    for j in range(y1 - y0):
        row = clean[y0 + j, x0:x1]
        dy = y0 + j + 0.5 - v
        for i in range(x1 - x0):
            dx = x0 + i + 0.5 - u
            if kind == _SQUARE:
                inside = 0
                for sj in range(sub):
                    py = np.float32(y0 + j) + np.float32((sj + 0.5) / sub) - vf
                    for si in range(sub):
                        px = np.float32(x0 + i) + np.float32((si + 0.5) / sub) - uf
                        xr = cs * px + sn * py
                        yr = -sn * px + cs * py
                        inside += int(abs(xr) <= rf and abs(yr) <= rf)
                a = inside / (sub * sub)
            else:
                d = math.sqrt(dx * dx + dy * dy)
                a = min(max(r + 0.5 - d, 0.0), 1.0)
                if hole > 0.0:
                    a -= min(max(hole + 0.5 - d, 0.0), 1.0)
            row[i] += np.float32(a) * (level - row[i])


@numba.njit(cache=True, nogil=True)
def _add_noise(
    shapes: np.ndarray,
    pick: np.ndarray,
    clean: np.ndarray,
    field: np.ndarray,
    noisy: bool,
    margin: int,
    frame: np.ndarray,
) -> None:
    """Every window of ``shapes``, ``margin`` wider, into ``frame`` as ``round(clean +
    noise)`` clipped to 0-255 (see :func:`_draw_frame`)."""
    h, w = clean.shape
    n = shapes.shape[0]
    fh, fw = field.shape
    for k in range(n):
        x0 = max(0, int(shapes[k, 1]) - margin)
        y0 = max(0, int(shapes[k, 2]) - margin)
        x1 = min(w, int(shapes[k, 3]) + margin)
        y1 = min(h, int(shapes[k, 4]) + margin)
        nx = x1 - x0
        oy = int(pick[2 * k] * (fh - (y1 - y0) + 1))
        ox = int(pick[2 * k + 1] * (fw - nx + 1))
        for j in range(y1 - y0):
            src = clean[y0 + j, x0:x1]
            dst = frame[y0 + j, x0:x1]
            if noisy:
                add = field[oy + j, ox : ox + nx]
                for i in range(nx):
                    dst[i] = np.uint8(min(max(np.rint(src[i] + add[i]), 0.0), 255.0))
            else:
                for i in range(nx):
                    dst[i] = np.uint8(min(max(np.rint(src[i]), 0.0), 255.0))


@numba.njit(cache=True, nogil=True)
def _draw_frame(
    shapes: np.ndarray,
    pick: np.ndarray,
    clean: np.ndarray,
    bg: np.ndarray,
    field: np.ndarray,
    noisy: bool,
    margin: int,
    frame: np.ndarray,
) -> None:
    """Draw ``shapes`` (rows ``kind, x0, y0, x1, y1, u, v, r, angle, level, du, dv, n``: the
    shape, its window in the frame, what :class:`Disc` and :class:`Projected` say, and its
    blur: the path to its start and the positions averaged along it) into ``frame``:
    each over ``clean`` (the noise-free background) in its window, in order; then every
    window, ``margin`` wider, as ``round(clean + noise)`` clipped to 0-255 (rounding half to
    even, as OpenCV and ``np.rint``), the noise a window of ``field`` placed by two numbers
    of ``pick`` in ``[0, 1)`` per shape (none unless ``noisy``); then ``clean`` is put back
    to ``bg``.

    Every shape moves each pixel towards its level by the fraction of the pixel it covers: a
    disc of radius ``r`` ``clip(r + 1/2 - d, 0, 1)`` (``d`` the distance of the pixel's
    centre, as :func:`_disc_coverage`), a ring that less the same of its hole, a square of
    side ``2 r`` turned by ``angle`` the share of :data:`_SUPERSAMPLE` squared sub-samples
    inside it (as :func:`_square_coverage`).  Rows are taken as slices, indexed from 0:
    numba then spares the negative-index tests (three times faster)."""
    for k in range(shapes.shape[0]):
        _draw_shape(shapes[k], clean)
    _add_noise(shapes, pick, clean, field, noisy, margin, frame)
    for k in range(shapes.shape[0]):
        x0, y0, x1, y1 = int(shapes[k, 1]), int(shapes[k, 2]), int(shapes[k, 3]), int(shapes[k, 4])
        for j in range(y1 - y0):
            clean[y0 + j, x0:x1] = bg[y0 + j, x0:x1]
