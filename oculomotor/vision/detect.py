"""Find the black target disc in a grayscale frame, to a fraction of a pixel.

Method
------
1. **Candidates.**  Pixels at or below ``threshold`` form dark blobs (``cv2.findContours`` on
   the thresholded frame, outer contours only); blobs of the wrong size are dropped.
2. **Local background.**  In a small window around a blob, a plane is fitted (least squares,
   one pass of outlier rejection) to the light pixels 2-5 px outside it.
3. **Sub-pixel centre.**  Each pixel within 2 px of the blob weighs
   ``a = (background - grey) / (background - core grey)``, the background taken from the
   plane at that pixel: the fraction of the pixel the disc covers, so the partly covered edge
   pixels count in proportion.  The centre is the ``a``-weighted centroid and the radius
   ``sqrt(sum a / pi)``; both are refined three times in a circular window reaching 1 px
   past the radius, so that little of the surroundings (clutter, a curved background) counts.
4. **Is it a disc?**  The confidence (0-1) is the least of
   * *contrast*: how much darker than its surroundings the blob's core is;
   * *size*: the radius within ``[min_radius_px, max_radius_px]``;
   * *fill*: the blob has no light hole (rejects rings);
   * *compactness*: ``2 pi E[rho^2] / area`` is 1 for a disc only and more for any other
     shape (rejects rings, ellipses and irregular blobs);
   * *roundness*: the normalised complex moments ``|E[a z^k]| / E[a |z|^k]`` for ``k = 2, 3,
     4`` (``z`` the offset from the centre) vanish for a disc; ``k = 2`` catches elongation,
     ``k = 3`` triangles and lopsided blobs, ``k = 4`` squares at any rotation;
   * *spill*: no dark pixels beyond the window (corners of squares, arms of blobs).
5. The most confident candidate wins if it reaches ``min_confidence``; else ``None``.

Targets cut by the frame edge
-----------------------------
A blob touching the frame border is fitted with a circle through its boundary pixels (those
on the border excluded); the fit must match the blob: the fit residual, the arc the boundary
spans, the intersection over union of the thresholded blob and the fitted disc, and the
per-pixel coverage against the fitted disc's (this last rejects cut squares and rings).  Its
confidence is that match times the fraction of the fitted disc inside the frame, so with
the default ``min_confidence`` of 0.5 a target is reported while about half of it or more is
in view (its centre in the frame, roughly), to within about a pixel (RMS about 0.2 px), and
not at all when less is.  The reported centre may lie outside ``[0, width] x [0, height]``.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import cv2
import numba
import numpy as np
from numpy.typing import NDArray

from oculomotor.errors import ConfigError
from oculomotor.models import kinematics as kin
from oculomotor.models.kinematics import Pinhole
from oculomotor.progress import announce_compiles

announce_compiles()  # one line on stderr when a kernel below is compiled, not loaded

_PAD_PX = 6  # window margin around a blob (the background ring reaches 5 px out)
_INNER_KERNEL = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))  # weights: blob + 2 px
_OUTER_KERNEL = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))  # background ring: + 3 px
_CORE_KERNEL = np.ones((3, 3), np.uint8)
_CELL_W = 8  # the coarse search's cells: 8 pixels (one 64-bit word) wide ...
_CELL_H = 4  # ... and 4 rows high
_FIT_NONE, _FIT_PARTIAL, _FIT_DISC = 0, 1, 2  # what _fit_window made of a candidate
# a row of _find_candidates: the status, the blob's box (bx, by, bw, bh), whether it touches
# the frame's edge, its window (x0, y0, x1, y1), its first pixel (y, x), then what
# _fit_window measured from fill on
_ROW_LEN = 26
_NO_WORDS = np.empty((0, 0), np.uint64)  # no 64-bit view of the frame: one pixel at a time
# the kernels' sums may be reordered (vectorised); no other fast-math assumption
_FASTMATH = {"reassoc", "contract"}
_WINDOW_MARGIN_PX = 1.0  # the refining window reaches this far past the disc's radius
_MIN_CONTRAST = 40.0  # grey levels between the background and the blob's core at zero confidence
_FULL_CONTRAST = 80.0  # ... and at full confidence


class Detection(NamedTuple):
    """The target found in a frame.

    Attributes
    ----------
    u_px, v_px : sub-pixel centre (continuous pixel coordinates, see the module).
    radius_px : radius in pixels.
    confidence : 0-1, how disc-like, dark and fully in view the blob is.
    d_psi_rad, d_theta_rad : the centre as image errors (left and up positive).
    """

    u_px: float
    v_px: float
    radius_px: float
    confidence: float
    d_psi_rad: float
    d_theta_rad: float


def _check_number(value: object, key: str, lo: float, hi: float, *, open_lo: bool = False) -> float:
    ok = not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)
    out = float(value) if ok else math.nan  # type: ignore[arg-type]
    low_ok = out > lo if open_lo else out >= lo
    if not (ok and math.isfinite(out) and low_ok and out <= hi):
        bracket = "(" if open_lo else "["
        raise ConfigError(f"expected a number in {bracket}{lo:g}, {hi:g}], got {value!r}", key=key)
    return out


def as_gray(
    frame: object, width_px: int | None = None, height_px: int | None = None
) -> NDArray[np.uint8]:
    """``frame`` as uint8 grayscale ``(H, W)``: grayscale passes, BGR ``(H, W, 3)`` converts.

    Raises
    ------
    ConfigError (key ``frame``) on another type, dtype or shape, or a size other than
    ``width_px x height_px`` when given.
    """
    if not isinstance(frame, np.ndarray):
        raise ConfigError(f"expected a numpy array, got {type(frame).__name__}", key="frame")
    if frame.dtype != np.uint8:
        raise ConfigError(f"expected a uint8 frame, got dtype {frame.dtype}", key="frame")
    if frame.ndim == 3 and frame.shape[2] == 3:
        gray = np.asarray(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    elif frame.ndim == 3 and frame.shape[2] == 1:
        gray = frame[:, :, 0]
    elif frame.ndim == 2:
        gray = frame
    else:
        raise ConfigError(
            f"expected a grayscale (H, W) or BGR (H, W, 3) frame, got shape {frame.shape}",
            key="frame",
        )
    if gray.shape[0] == 0 or gray.shape[1] == 0:
        raise ConfigError(f"expected a non-empty frame, got shape {frame.shape}", key="frame")
    if width_px is not None and height_px is not None and gray.shape != (height_px, width_px):
        raise ConfigError(
            f"expected a {width_px}x{height_px} frame (the camera's size), got "
            f"{gray.shape[1]}x{gray.shape[0]}",
            key="frame",
        )
    if not gray.flags.c_contiguous:
        gray = np.ascontiguousarray(gray)
    return gray


class _Measure(NamedTuple):
    """A candidate's fit (lengths in pixels) and what its confidence is made of."""

    u: float
    v: float
    radius: float
    contrast: float
    fill: float
    # wholly in the frame: compactness, normalised complex moments, dark pixels past the edge
    compact: float = 1.0
    z2: float = 0.0
    z3: float = 0.0
    z4: float = 0.0
    spill: float = 0.0
    # cut by the frame border: circle fitted to the visible boundary
    partial: bool = False
    visible: float = 1.0
    iou: float = 1.0
    residual: float = 0.0
    model_err: float = 0.0
    arc_deg: float = 360.0


class Detector:
    """Finds the black target disc in frames of one camera.

    Parameters
    ----------
    pinhole : the camera (frames must have its size).
    threshold : pixels at or below this grey level are candidate target pixels.  The target
        is black; backgrounds and clutter stay above it.
    min_radius_px, max_radius_px : radius range of a target.
    min_confidence : the least confidence that counts as found.
    max_candidates : at most this many dark blobs (the largest) are examined per frame.
    """

    def __init__(
        self,
        pinhole: Pinhole,
        threshold: float = 60.0,
        min_radius_px: float = 2.5,
        max_radius_px: float = 80.0,
        min_confidence: float = 0.5,
        max_candidates: int = 32,
    ) -> None:
        if not isinstance(pinhole, Pinhole):
            raise ConfigError(f"expected a Pinhole, got {type(pinhole).__name__}", key="camera")
        self.pinhole = pinhole
        self.threshold = _check_number(threshold, "detector.threshold", 0.0, 254.0, open_lo=True)
        self.min_radius_px = _check_number(min_radius_px, "detector.min_radius_px", 1.0, 1e6)
        self.max_radius_px = _check_number(max_radius_px, "detector.max_radius_px", 1.0, 1e6)
        if self.max_radius_px <= self.min_radius_px:
            raise ConfigError(
                f"expected max_radius_px > min_radius_px = {self.min_radius_px:g}, got "
                f"{max_radius_px!r}",
                key="detector.max_radius_px",
            )
        self.min_confidence = _check_number(min_confidence, "detector.min_confidence", 0.0, 1.0)
        if (
            isinstance(max_candidates, bool)
            or not isinstance(max_candidates, int)
            or max_candidates < 1
        ):
            raise ConfigError(
                f"expected a positive integer, got {max_candidates!r}",
                key="detector.max_candidates",
            )
        self.max_candidates = max_candidates
        self._projection = (pinhole.focal_px, *pinhole.center_px)

    # -- public -------------------------------------------------------------------------------

    def detect(self, frame: NDArray[np.uint8]) -> Detection | None:
        """The target in ``frame`` (uint8 grayscale or BGR), or ``None`` when not found.

        Raises
        ------
        ConfigError (key ``frame``) on a frame of the wrong type, dtype, shape or size.
        """
        best: Detection | None = None
        for m in self._measures(frame):
            conf = self._confidence(m)
            if conf >= self.min_confidence and (best is None or conf > best.confidence):
                # Pinhole.angles_from_pixel, without its normalisation (the angles are the same)
                f, cx, cy = self._projection
                d_psi, d_theta = kin.angles_from_xyz(f, cx - m.u, cy - m.v)
                best = Detection(m.u, m.v, m.radius, conf, d_psi, d_theta)
        return best

    # -- steps --------------------------------------------------------------------------------

    def _confidence(self, m: _Measure) -> float:
        """The least of the terms (the module's step 4), each a ramp clipped to [0, 1]; as
        clipping keeps order, the least clipped term is the least term clipped."""
        lo_r, hi_r = self.min_radius_px, self.max_radius_px
        least = min(
            (m.contrast - _MIN_CONTRAST) / (_FULL_CONTRAST - _MIN_CONTRAST),
            (m.radius - (lo_r - 0.5)) / 0.5,
            (m.radius - 1.1 * hi_r) / (-0.1 * hi_r),
        )
        if m.partial:
            least = min(
                least,
                (m.model_err - 0.25) / (0.16 - 0.25),
                (m.residual - (0.6 + 0.02 * m.radius)) / (0.4 - (0.6 + 0.02 * m.radius)),
                (m.iou - 0.8) / (0.9 - 0.8),
                (m.arc_deg - 90.0) / (130.0 - 90.0),
            )
            return min(1.0, max(0.0, least)) * min(1.0, m.visible)
        least = min(
            least,
            (m.fill - 0.85) / (0.95 - 0.85),
            (m.compact - 1.2) / (1.08 - 1.2),
            (m.compact - 0.85) / (0.93 - 0.85),
            (m.z2 - 0.15) / (0.07 - 0.15),
            (m.z3 - 0.15) / (0.07 - 0.15),
            (m.z4 - 0.15) / (0.07 - 0.15),
            (m.spill - 0.05) / (0.01 - 0.05),
        )
        return min(1.0, max(0.0, least))

    def _measures(self, frame: NDArray[np.uint8]) -> list[_Measure]:
        pin = self.pinhole
        gray = as_gray(frame, pin.width_px, pin.height_px)
        dark_max = math.floor(self.threshold)  # cv2.threshold's reading of it on uint8
        words = _NO_WORDS
        if dark_max < 128 and gray.shape[1] % 8 == 0 and gray.flags.c_contiguous:
            view = gray.view(np.uint64)
            if view.flags.aligned:
                words = view
        rows = _find_candidates(
            gray,
            words,
            dark_max,
            max(1.0, 2.0 * self.min_radius_px - 3.0),
            2.0 * self.max_radius_px + 3.0,
            self.max_candidates,
            _PAD_PX,
            _WINDOW_MARGIN_PX,
        )
        out = []
        for row in rows.tolist():
            if row[0] == _FIT_NONE:
                continue
            fill, a, b, c, core, contrast, u, v, radius, compact, e2, e3, e4, spill = row[12:]
            x0, y0 = int(row[6]), int(row[7])
            if row[0] == _FIT_DISC:
                out.append(
                    _Measure(u + x0, v + y0, radius, contrast, fill, compact, e2, e3, e4, spill)
                )
                continue
            bx, by, bw, bh, _, _, _, x1, y1, ky, kx = (int(x) for x in row[1:12])
            # cut by the frame's edge: the circle fit wants the blob's contour
            roi = gray[y0:y1, x0:x1]
            _, binary = cv2.threshold(roi, dark_max, 255, cv2.THRESH_BINARY_INV)
            found, _ = cv2.findContours(
                binary, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE, offset=(x0, y0)
            )
            for contour in found:
                if cv2.boundingRect(contour) == (bx, by, bw, bh) and (
                    int(contour[0, 0, 0]),
                    int(contour[0, 0, 1]),
                ) == (kx, ky):
                    break
            else:
                continue
            filled = np.zeros(roi.shape, np.uint8)
            cv2.drawContours(filled, [contour], 0, 1, -1, offset=(-x0, -y0))
            blob = (roi <= dark_max) & (filled != 0)
            plane = (a - b * x0 - c * y0, b, c)  # in frame coordinates
            m = self._partial(
                roi, blob, np.asarray(contour, np.int32), x0, y0, plane, contrast, core, fill
            )
            if m is not None:
                out.append(m)
        return out

    def _partial(
        self,
        roi: NDArray[np.uint8],
        blob: NDArray[np.bool_],
        contour: NDArray[np.int32],
        x0: int,
        y0: int,
        plane: tuple[float, float, float],
        contrast: float,
        core_grey: float,
        fill: float,
    ) -> _Measure | None:
        """A blob touching the frame border: a circle through its boundary off the border."""
        h, w = self.pinhole.height_px, self.pinhole.width_px
        pts = contour.reshape(-1, 2).astype(np.float64) + 0.5
        keep = (pts[:, 0] > 1.0) & (pts[:, 0] < w - 1.0) & (pts[:, 1] > 1.0) & (pts[:, 1] < h - 1.0)
        pts = pts[keep]
        if len(pts) < 8:
            return None
        circle = _fit_circle(pts)
        if circle is None:
            return None
        u, v, r_fit, residual, arc_deg = circle
        # boundary pixel centres lie where the coverage is `cut`, that far inside the edge
        cut = min(1.0, max(0.0, (contrast + core_grey - self.threshold) / contrast))
        radius = r_fit + cut
        if radius > 2.0 * self.max_radius_px:
            return None
        gx = np.arange(roi.shape[1], dtype=np.float64) + (x0 + 0.5)
        gy = np.arange(roi.shape[0], dtype=np.float64) + (y0 + 0.5)
        d = np.sqrt((gx[None, :] - u) ** 2 + (gy[:, None] - v) ** 2)
        cover = np.clip(radius + 0.5 - d, 0.0, 1.0)
        predicted = cover >= cut
        union = int((predicted | blob).sum())
        iou = int((predicted & blob).sum()) / union if union else 0.0
        # the observed coverage against the fitted disc's, near either
        near = cv2.dilate((blob | (cover > 0.0)).astype(np.uint8), _CORE_KERNEL).astype(bool)
        bg = plane[0] + plane[1] * gx[None, :] + plane[2] * gy[:, None]
        seen = (bg - roi) / np.maximum(bg - core_grey, 1.0)
        expected = float((cover[near] ** 2).sum())
        model_err = math.sqrt(float(((seen - cover)[near] ** 2).sum()) / max(expected, 1e-12))
        visible = _visible_fraction(u, v, radius, w, h)
        return _Measure(
            u,
            v,
            radius,
            contrast,
            fill,
            partial=True,
            visible=visible,
            iou=iou,
            residual=residual,
            model_err=model_err,
            arc_deg=arc_deg,
        )


def _fit_circle(pts: NDArray[np.float64]) -> tuple[float, float, float, float, float] | None:
    """The least-squares circle through ``pts`` ``(n, 2)`` (Kasa's fit): ``(u, v, radius,
    RMS residual, arc spanned in degrees)``, or ``None`` for an imaginary radius."""
    A = np.column_stack([pts, np.ones(len(pts))])
    b = -(pts**2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    u, v = -0.5 * float(sol[0]), -0.5 * float(sol[1])
    r_sq = u * u + v * v - float(sol[2])
    if not r_sq > 0.0:
        return None
    r_fit = math.sqrt(r_sq)
    dist = np.hypot(pts[:, 0] - u, pts[:, 1] - v)
    residual = float(np.sqrt(np.mean((dist - r_fit) ** 2)))
    angles = np.sort(np.arctan2(pts[:, 1] - v, pts[:, 0] - u))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2.0 * math.pi]))
    arc_deg = math.degrees(2.0 * math.pi - float(gaps.max()))
    return u, v, r_fit, residual, arc_deg


@numba.njit(cache=True, nogil=True)
def _mark_dark_cells(words: np.ndarray, below: int, cells: np.ndarray, marked: np.ndarray) -> None:
    """Mark (-1) the cells (rows of :data:`_CELL_H` pixels, columns of one 64-bit word, 8
    pixels) that hold a pixel ``< below`` (at most 128), and the rows of cells with a mark,
    the frame read 8 pixels at a time as ``words``.  A word has a byte below ``n <= 128``
    exactly when ``(x - n * 0x01..01) & ~x & 0x80..80`` is not 0."""
    h, nw = words.shape
    ones = np.uint64(0x0101010101010101) * np.uint64(below)
    high = np.uint64(0x8080808080808080)
    for y in range(h):
        row = words[y]
        hit = np.uint64(0)
        for i in range(nw):
            x = row[i]
            hit |= (x - ones) & ~x & high
        if hit == 0:
            continue
        gy = y // _CELL_H
        marked[gy] = True
        for i in range(nw):
            x = row[i]
            if (x - ones) & ~x & high:
                cells[gy, i] = -1


@numba.njit(cache=True, nogil=True)
def _mark_dark_cells_slow(
    gray: np.ndarray, dark_max: int, cells: np.ndarray, marked: np.ndarray
) -> None:
    """:func:`_mark_dark_cells` for any frame and threshold, a pixel at a time."""
    h, w = gray.shape
    for y in range(h):
        row = gray[y]
        gy = y // _CELL_H
        for x in range(w):
            if row[x] <= dark_max:
                cells[gy, x // _CELL_W] = -1
                marked[gy] = True


@numba.njit(cache=True, nogil=True)
def _group_cells(cells: np.ndarray, marked: np.ndarray) -> np.ndarray:
    """Number the 8-connected groups of marked (-1) cells 0, 1, ... (flood fill, in place;
    ``marked``: the rows of cells with a mark); their boxes ``(x0, y0, x1, y1)`` in cells,
    one row per group."""
    gh, gw = cells.shape
    stack = np.empty(gh * gw, np.int64)
    boxes: list[tuple[int, int, int, int]] = []
    for sy in range(gh):
        if not marked[sy]:
            continue
        row = cells[sy]
        for sx in range(gw):
            if row[sx] != -1:
                continue
            g = len(boxes)
            cells[sy, sx] = g
            stack[0] = sy * gw + sx
            top = 1
            x0, y0, x1, y1 = sx, sy, sx + 1, sy + 1
            while top:
                top -= 1
                cy, cx = divmod(stack[top], gw)
                x0, y0 = min(x0, cx), min(y0, cy)
                x1, y1 = max(x1, cx + 1), max(y1, cy + 1)
                for ny in range(max(0, cy - 1), min(gh, cy + 2)):
                    for nx in range(max(0, cx - 1), min(gw, cx + 2)):
                        if cells[ny, nx] == -1:
                            cells[ny, nx] = g
                            stack[top] = ny * gw + nx
                            top += 1
            boxes.append((x0, y0, x1, y1))
    out = np.empty((len(boxes), 4), np.int64)
    for k in range(len(boxes)):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = boxes[k]
    return out


@numba.njit(cache=True, nogil=True)
def _dark_runs(
    gray: np.ndarray, x0: int, y0: int, x1: int, y1: int, dark_max: int
) -> tuple[np.ndarray, np.ndarray]:
    """The runs of pixels ``<= dark_max`` in the rows of ``gray[y0:y1, x0:x1]``, in raster
    order (``runs[k] = (y, start, stop)``, frame coordinates), and each run's blob (the
    index of its blob's first run): runs in adjacent rows are joined when they touch,
    diagonally too (8-connected blobs; union-find over the runs)."""
    runs = []
    for y in range(y0, y1):
        row = gray[y, x0:x1]
        n = x1 - x0
        i = 0
        while i < n:
            if row[i] <= dark_max:
                j = i + 1
                while j < n and row[j] <= dark_max:
                    j += 1
                runs.append((y, x0 + i, x0 + j))
                i = j + 1  # row[j] is light
            else:
                i += 1
    nr = len(runs)
    arr = np.empty((nr, 3), np.int64)
    parent = np.arange(nr)
    for k in range(nr):
        arr[k, 0], arr[k, 1], arr[k, 2] = runs[k]
    # join each run with the runs of the previous row that it touches (two pointers)
    prev, cur = 0, 0
    while cur < nr:
        y = arr[cur, 0]
        end = cur
        while end < nr and arr[end, 0] == y:
            end += 1
        while prev < cur and arr[prev, 0] < y - 1:
            prev += 1
        p = prev
        for k in range(cur, end):
            while p < cur and arr[p, 2] < arr[k, 1]:  # p ends left of k's diagonal reach
                p += 1
            q = p
            while q < cur and arr[q, 1] <= arr[k, 2]:  # q starts within k's diagonal reach
                # union (the root is the lower index: the blob's first run)
                a, b = q, k
                while parent[a] != a:
                    a = parent[a]
                while parent[b] != b:
                    b = parent[b]
                if a != b:
                    parent[max(a, b)] = min(a, b)
                q += 1
        prev = cur
        cur = end
    for k in range(nr):
        r = k
        while parent[r] != r:
            r = parent[r]
        parent[k] = r
    return arr, parent


@numba.njit(cache=True, nogil=True)
def _fill_blob(
    runs: np.ndarray,
    blob: np.ndarray,
    first: int,
    box: tuple[int, int, int, int],
    out: np.ndarray,
    ox: int,
    oy: int,
) -> None:
    """Set (1) the blob whose first run is ``first`` (box ``(bx, by, bw, bh)``, frame
    coordinates), filled, holes too, in ``out`` (its pixel ``(0, 0)`` the frame's
    ``(ox, oy)``).  A hole is what the background in the box, flooded 4-connected from its
    edge, does not reach; a blob with one run a row has none."""
    bx, by, bw, bh = box
    several = False
    last = -1
    for k in range(first, runs.shape[0]):
        if blob[k] == first:
            several |= runs[k, 0] == last
            last = runs[k, 0]
            out[runs[k, 0] - oy, runs[k, 1] - ox : runs[k, 2] - ox] = 1
    if not several:
        return
    hh, ww = bh + 2, bw + 2  # the box and 1 px of background around it
    mask = np.zeros((hh, ww), np.uint8)
    for y in range(bh):
        mask[y + 1, 1 : bw + 1] = out[by - oy + y, bx - ox : bx - ox + bw]
    stack = np.empty(hh * ww, np.int64)
    mask[0, 0] = 2
    stack[0] = 0
    top = 1
    while top:
        top -= 1
        cy, cx = divmod(stack[top], ww)
        if cy > 0 and mask[cy - 1, cx] == 0:
            mask[cy - 1, cx] = 2
            stack[top] = (cy - 1) * ww + cx
            top += 1
        if cy + 1 < hh and mask[cy + 1, cx] == 0:
            mask[cy + 1, cx] = 2
            stack[top] = (cy + 1) * ww + cx
            top += 1
        if cx > 0 and mask[cy, cx - 1] == 0:
            mask[cy, cx - 1] = 2
            stack[top] = cy * ww + cx - 1
            top += 1
        if cx + 1 < ww and mask[cy, cx + 1] == 0:
            mask[cy, cx + 1] = 2
            stack[top] = cy * ww + cx + 1
            top += 1
    for y in range(bh):
        src = mask[y + 1]
        dst = out[by - oy + y, bx - ox : bx - ox + bw]
        for x in range(bw):
            dst[x] = src[x + 1] != 2


@numba.njit(cache=True, nogil=True)
def _blob_boxes(
    gray: np.ndarray, words: np.ndarray, dark_max: int, lo: float, hi: float
) -> tuple[
    list[tuple[int, int, int, int, int, bool, int, int]], list[tuple[np.ndarray, np.ndarray]]
]:
    """Steps 1 and 2 of :func:`_find_candidates`: the blobs that pass the size tests, each
    ``(area, bx, by, bw, bh, border, group, first run)`` in the order found, and each
    group's dark runs and their blobs (from :func:`_dark_runs`)."""
    h, w = gray.shape
    cells = np.zeros((-(-h // _CELL_H), -(-w // _CELL_W)), np.int32)
    marked = np.zeros(cells.shape[0], np.bool_)
    if words.size:
        _mark_dark_cells(words, dark_max + 1, cells, marked)
    else:
        _mark_dark_cells_slow(gray, dark_max, cells, marked)
    groups = _group_cells(cells, marked)
    found = []
    group_runs = []
    for g in range(groups.shape[0]):
        x0, y0 = _CELL_W * groups[g, 0], _CELL_H * groups[g, 1]
        x1, y1 = min(w, _CELL_W * groups[g, 2]), min(h, _CELL_H * groups[g, 3])
        runs, blob = _dark_runs(gray, x0, y0, x1, y1, dark_max)
        group_runs.append((runs, blob))
        nr = runs.shape[0]
        # each blob's box, at its first run (the runs are in raster order)
        left, right, bottom = runs[:, 1].copy(), runs[:, 2].copy(), runs[:, 0] + 1
        for j in range(nr):
            r = blob[j]
            left[r] = min(left[r], runs[j, 1])
            right[r] = max(right[r], runs[j, 2])
            bottom[r] = runs[j, 0] + 1
        for k in range(nr):
            if blob[k] != k or cells[runs[k, 0] // _CELL_H, runs[k, 1] // _CELL_W] != g:
                continue  # not a blob's first run, or another group's blob
            bx0, by0, bx1, by1 = left[k], runs[k, 0], right[k], bottom[k]
            bw, bh = bx1 - bx0, by1 - by0
            big = max(bw, bh)
            if big > hi:
                continue
            border = bx0 == 0 or by0 == 0 or bx1 == w or by1 == h
            if not border and (big < lo or big > 1.8 * min(bw, bh) + 2):
                continue
            found.append((bw * bh, bx0, by0, bw, bh, border, g, k))
    return found, group_runs


@numba.njit(cache=True, nogil=True)
def _find_candidates(
    gray: np.ndarray,
    words: np.ndarray,
    dark_max: int,
    lo: float,
    hi: float,
    max_candidates: int,
    pad: int,
    margin: float,
) -> np.ndarray:
    """Every candidate blob of ``gray`` measured, one row each (see :data:`_ROW`).

    1. Cells of :data:`_CELL_W` x :data:`_CELL_H` pixels that hold a dark pixel
       (``<= dark_max``) are marked (8 pixels at a time in ``words``, ``gray`` as 64-bit
       words, unless it is empty) and grouped, 8-connected.  A blob's pixels lie in one
       group's cells.
    2. In each group's box the dark runs are joined into blobs; a blob belongs to the group
       of its first pixel's cell (so a blob is taken once, by its own group).  Its box
       ``(bx, by, bw, bh)`` must pass the size tests: at most ``hi`` long; unless it touches
       the frame's edge, at least ``lo`` and at most ``1.8`` times its width plus 2.
    3. The ``max_candidates`` largest boxes are measured by :func:`_fit_window` in their
       windows (the box plus ``pad``, inside the frame), the blob filled (holes too).
    """
    h, w = gray.shape
    found, group_runs = _blob_boxes(gray, words, dark_max, lo, hi)
    # the largest boxes first (a stable sort: ties keep the order found)
    n = len(found)
    order = np.argsort(np.array([-f[0] for f in found], dtype=np.int64), kind="mergesort")
    n = min(n, max_candidates)
    out = np.zeros((n, _ROW_LEN))
    for i in range(n):
        _, bx, by, bw, bh, border, g, first = found[order[i]]
        runs, blob = group_runs[g]
        ky, kx = runs[first, 0], runs[first, 1]
        x0, y0 = max(0, bx - pad), max(0, by - pad)
        x1, y1 = min(w, bx + bw + pad), min(h, by + bh + pad)
        filled = np.zeros((y1 - y0 + 2 * _PAD, x1 - x0 + 2 * _PAD), np.uint8)
        _fill_blob(runs, blob, first, (bx, by, bw, bh), filled, x0 - _PAD, y0 - _PAD)
        fit = _fit_window(
            gray, x0, y0, filled, dark_max, (bx - x0, by - y0, bw, bh), not border, margin
        )
        row = out[i]
        row[0], row[1], row[2], row[3], row[4] = fit.status, bx, by, bw, bh
        row[5], row[6], row[7], row[8], row[9] = border, x0, y0, x1, y1
        row[10], row[11], row[12], row[13], row[14] = ky, kx, fit.fill, fit.a, fit.b
        row[15], row[16], row[17], row[18], row[19] = fit.c, fit.core, fit.contrast, fit.u, fit.v
        row[20], row[21], row[22] = fit.radius, fit.compact, fit.e2
        row[23], row[24], row[25] = fit.e3, fit.e4, fit.spill
    return out


@numba.njit(cache=True, nogil=True)
def _plane_fit(
    xs: np.ndarray, ys: np.ndarray, gs: np.ndarray, keep: np.ndarray, n: int
) -> tuple[bool, float, float, float]:
    """Least squares ``g = a + b x + c y`` over the kept of the first ``n`` points, by the
    normal equations (Cramer's rule); not ``ok`` when they are singular."""
    s0 = sx = sy = sxx = sxy = syy = sg = sxg = syg = 0.0
    for k in range(n):
        if keep[k]:
            x, y, g = xs[k], ys[k], gs[k]
            s0 += 1.0
            sx += x
            sy += y
            sxx += x * x
            sxy += x * y
            syy += y * y
            sg += g
            sxg += x * g
            syg += y * g
    # [[s0, sx, sy], [sx, sxx, sxy], [sy, sxy, syy]] (a, b, c) = (sg, sxg, syg)
    c00 = sxx * syy - sxy * sxy
    c01 = sx * syy - sxy * sy
    c02 = sx * sxy - sxx * sy
    det = s0 * c00 - sx * c01 + sy * c02
    if not abs(det) > 1e-9 * max(s0 * sxx * syy, 1e-300):
        return False, 0.0, 0.0, 0.0
    a = (sg * c00 - sx * (sxg * syy - sxy * syg) + sy * (sxg * sxy - sxx * syg)) / det
    b = (s0 * (sxg * syy - sxy * syg) - sg * c01 + sy * (sx * syg - sxg * sy)) / det
    c = (s0 * (sxx * syg - sxg * sxy) - sx * (sx * syg - sxg * sy) + sg * c02) / det
    return True, a, b, c


_PAD = 3  # the masks' margin in _fit_window (the 7 x 7 dilation reaches 3 px)


class _Fit(NamedTuple):
    """What :func:`_fit_window` made of a candidate (lengths in pixels, coordinates its
    window's, pixel centres at ``+ 0.5``); a field not reached by its ``status`` is 0."""

    status: int  # _FIT_NONE, _FIT_PARTIAL or _FIT_DISC
    fill: float  # the blob's pixels over its filled pixels (1: no light hole)
    a: float  # the background plane a + b x + c y
    b: float
    c: float
    core: float  # the mean grey of the blob's core
    contrast: float  # the plane at the box's centre less the core
    # from here on _FIT_DISC only
    u: float  # the centre
    v: float
    radius: float
    compact: float  # 2 pi E[rho^2] / area
    e2: float  # the normalised complex moments |E[a z^k]| / E[a |z|^k], k = 2, 3, 4
    e3: float
    e4: float
    spill: float  # the blob's fraction of dark pixels past the disc's edge


@numba.njit(cache=True, nogil=True)
def _no_fit() -> _Fit:
    return _Fit(_FIT_NONE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _window_masks(
    gray: np.ndarray, x0: int, y0: int, fil: np.ndarray, dark_max: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int, int]:
    """The window of ``gray`` (``roi``, without margin), its dark pixels and the blob's (with
    the margin; ``blob`` is set outside the window, for the core's erosion), how many pixels
    are filled and how many are the blob's, and the blob's darkest grey (255 if none)."""
    hy, wx = fil.shape
    ny, nx = hy - 2 * _PAD, wx - 2 * _PAD  # the indices below take _PAD = 3 as read
    roi = np.empty((ny, nx), np.uint8)
    for y in range(ny):
        roi[y] = gray[y0 + y, x0 : x0 + nx]
    dark = np.zeros((hy, wx), np.uint8)
    blob = np.ones((hy, wx), np.uint8)
    n_filled = 0
    n_blob = 0
    darkest = 255
    for y in range(ny):
        for x in range(nx):
            g = roi[y, x]
            d = np.uint8(g <= dark_max)
            f = fil[y + 3, x + 3]
            b = f & d
            dark[y + 3, x + 3] = d
            blob[y + 3, x + 3] = b
            n_filled += f
            n_blob += b
            darkest = min(darkest, g if b else 255)
    return roi, dark, blob, n_filled, n_blob, darkest


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _inner_mask(fil: np.ndarray) -> np.ndarray:
    """``fil`` dilated by the 5 x 5 ellipse: rows -1..1 of width 5, column 0 of height 5."""
    hy, wx = fil.shape
    ny, nx = hy - 2 * _PAD, wx - 2 * _PAD
    h2 = np.zeros((hy, wx), np.uint8)
    for y in range(hy):
        for x in range(wx - 4):
            h2[y, x + 2] = fil[y, x] | fil[y, x + 1] | fil[y, x + 2] | fil[y, x + 3] | fil[y, x + 4]
    inner = np.zeros((hy, wx), np.uint8)
    for y in range(ny):
        for x in range(nx):
            i = h2[y + 2, x + 3] | h2[y + 3, x + 3] | h2[y + 4, x + 3]
            inner[y + 3, x + 3] = i | fil[y + 1, x + 3] | fil[y + 5, x + 3]
    return inner


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _ring_points(
    roi: np.ndarray, dark: np.ndarray, inner: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The background ring's pixels ``(x, y, grey)`` (the first ``n`` of each array):
    ``inner`` dilated by the 7 x 7 ellipse (rows -1..1 of width 7, rows -2..2 of width 5,
    column 0 of height 7), less ``inner`` and the dark pixels."""
    hy, wx = inner.shape
    ny, nx = roi.shape
    h2i = np.zeros((hy, wx), np.uint8)
    h3i = np.zeros((hy, wx), np.uint8)
    for y in range(hy):
        for x in range(wx - 6):
            a2 = inner[y, x + 1] | inner[y, x + 2] | inner[y, x + 3] | inner[y, x + 4]
            a2 |= inner[y, x + 5]
            h2i[y, x + 3] = a2
            h3i[y, x + 3] = a2 | inner[y, x] | inner[y, x + 6]
    ring_x = np.empty(ny * nx)
    ring_y = np.empty(ny * nx)
    ring_g = np.empty(ny * nx)
    n_ring = 0
    for y in range(ny):
        for x in range(nx):
            o = h3i[y + 2, x + 3] | h3i[y + 3, x + 3] | h3i[y + 4, x + 3]
            o |= h2i[y + 1, x + 3] | h2i[y + 5, x + 3] | inner[y, x + 3] | inner[y + 6, x + 3]
            if o and not inner[y + 3, x + 3] and not dark[y + 3, x + 3]:
                ring_x[n_ring] = x + 0.5
                ring_y[n_ring] = y + 0.5
                ring_g[n_ring] = roi[y, x]
                n_ring += 1
    return ring_x, ring_y, ring_g, n_ring


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _background_plane(
    ring_x: np.ndarray, ring_y: np.ndarray, ring_g: np.ndarray, n_ring: int
) -> tuple[bool, float, float, float]:
    """The plane ``a + b x + c y`` fitted to the first ``n_ring`` ring points (least squares,
    then once more without residuals beyond three robust standard deviations and 3 grey
    levels); not ``ok`` on a singular fit.  ``ring_x`` and ``ring_y`` are centred in place."""
    # in centred coordinates: well-conditioned normal equations
    mx = ring_x[:n_ring].mean()
    my = ring_y[:n_ring].mean()
    ring_x[:n_ring] -= mx
    ring_y[:n_ring] -= my
    keep = np.ones(n_ring, dtype=np.bool_)
    ok, a, b, c = _plane_fit(ring_x, ring_y, ring_g, keep, n_ring)
    if not ok:
        return False, a, b, c
    res = np.empty(n_ring)
    for k in range(n_ring):
        res[k] = abs(ring_g[k] - (a + b * ring_x[k] + c * ring_y[k]))
    limit = max(3.0 * 1.4826 * np.median(res), 3.0)
    n_keep = 0
    for k in range(n_ring):
        keep[k] = res[k] <= limit
        n_keep += keep[k]
    if 6 <= n_keep < n_ring:
        ok, a, b, c = _plane_fit(ring_x, ring_y, ring_g, keep, n_ring)
        if not ok:
            return False, a, b, c
    a -= b * mx + c * my
    return True, a, b, c


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _core_grey(
    roi: np.ndarray, blob: np.ndarray, box: tuple[int, int, int, int], darkest: int
) -> float:
    """The mean grey of the blob's pixels whose 3 x 3 neighbours are all blob pixels: the
    blob (in its box) eroded by a 3 x 3 square, rows of 3 then columns, outside the window
    all set; ``darkest`` when none are."""
    hy, wx = blob.shape
    ny = hy - 2 * _PAD
    bx, by, bw, bh = box
    rows = np.ones((hy, wx), np.uint8)
    for y in range(max(0, by - 1), min(ny, by + bh + 1)):
        src = blob[y + 3]
        dst = rows[y + 3, bx + 3 : bx + bw + 3]
        for i in range(bw):
            dst[i] = src[bx + i + 2] & src[bx + i + 3] & src[bx + i + 4]
    total = 0
    count = 0
    for y in range(by, by + bh):
        up, mid, down = rows[y + 2], rows[y + 3], rows[y + 4]
        g_row = roi[y]
        for i in range(bw):
            e = up[bx + i + 3] & mid[bx + i + 3] & down[bx + i + 3]
            total += e * g_row[bx + i]
            count += e
    return total / count if count else float(darkest)


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _coverage(
    roi: np.ndarray,
    inner: np.ndarray,
    bounds: tuple[int, int, int, int],
    plane: tuple[float, float, float],
    core: float,
) -> tuple[np.ndarray, float, float, float]:
    """The fraction of each pixel the disc covers, ``grey = (1 - f) bg + f core``, over
    ``inner`` within ``bounds = (ia, ib, ja, jb)`` (columns, rows); and its sums
    ``(sum f, sum f x, sum f y)``."""
    ny, nx = roi.shape
    ia, ib, ja, jb = bounds
    a, b, c = plane
    cover = np.zeros((ny, nx))
    s0 = sx = sy = 0.0
    for y in range(ja, jb):
        yc = y + 0.5
        row_bg = a + c * yc
        src = roi[y, ia:ib]
        msk = inner[y + 3, ia + 3 : ib + 3]
        dst = cover[y, ia:ib]
        for i in range(ib - ia):
            xc = ia + i + 0.5
            bg = row_bg + b * xc
            f = msk[i] * ((bg - src[i]) / max(bg - core, 1.0))
            dst[i] = f
            s0 += f
            sx += f * xc
            sy += f * yc
    return cover, s0, sx, sy


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _refine_centre(
    cover: np.ndarray,
    bounds: tuple[int, int, int, int],
    area: float,
    u: float,
    v: float,
    margin: float,
) -> tuple[bool, float, float, float, float, float, float]:
    """Area and centre refined three times in a circular window reaching ``margin`` past
    the radius, so that little of the surroundings (clutter, a curved background) counts:
    ``(ok, area, u, v, cu, cv, lim)``, the last window centred at ``(cu, cv)`` with squared
    reach ``lim``; not ``ok`` when a window covers a pixel or less."""
    ia, ib, ja, jb = bounds
    cu, cv, lim = u, v, 0.0
    for _ in range(3):
        reach = math.sqrt(area / math.pi) + margin
        cu, cv, lim = u, v, reach * reach
        s0 = sx = sy = 0.0
        for y in range(max(ja, int(cv - reach)), min(jb, int(cv + reach) + 1)):
            yc = y + 0.5
            dy2 = (yc - cv) * (yc - cv)
            xa, xb = max(ia, int(cu - reach)), min(ib, int(cu + reach) + 1)
            src = cover[y, xa:xb]
            for i in range(xb - xa):
                xc = xa + i + 0.5
                f = src[i] if (xc - cu) * (xc - cu) + dy2 <= lim else 0.0
                s0 += f
                sx += f * xc
                sy += f * yc
        if s0 <= 1.0:
            return False, area, u, v, cu, cv, lim
        area, u, v = s0, sx / s0, sy / s0
    return True, area, u, v, cu, cv, lim


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _moments(
    cover: np.ndarray,
    bounds: tuple[int, int, int, int],
    u: float,
    v: float,
    window: tuple[float, float, float],
) -> tuple[float, float, float, float]:
    """Moments of the coverage in ``window = (cu, cv, lim)`` (centre, squared reach) about
    the centre ``(u, v)``, ``z = (x - u) + i (y - v)``: ``(sum f |z|^2, e2, e3, e4)``, ``ek``
    the normalised complex moment ``|sum f z^k| / sum |f| |z|^k``."""
    ia, ib, ja, jb = bounds
    cu, cv, lim = window
    m2 = z2r = z2i = z3r = z3i = z4r = z4i = d2 = d3 = d4 = 0.0
    reach = math.sqrt(lim)
    for y in range(max(ja, int(cv - reach)), min(jb, int(cv + reach) + 1)):
        yc = y + 0.5
        dy = yc - v
        dy2 = (yc - cv) * (yc - cv)
        xa, xb = max(ia, int(cu - reach)), min(ib, int(cu + reach) + 1)
        src = cover[y, xa:xb]
        for i in range(xb - xa):
            xc = xa + i + 0.5
            f = src[i] if (xc - cu) * (xc - cu) + dy2 <= lim else 0.0
            dx = xc - u
            x2, y2, xy = dx * dx, dy * dy, dx * dy
            r2 = x2 + y2
            m2 += f * r2
            z2r += f * (x2 - y2)
            z2i += f * 2.0 * xy
            z3r += f * dx * (x2 - 3.0 * y2)
            z3i += f * dy * (3.0 * x2 - y2)
            z4r += f * ((x2 - y2) * (x2 - y2) - 4.0 * x2 * y2)
            z4i += f * 4.0 * xy * (x2 - y2)
            af = abs(f)
            d2 += af * r2
            d3 += af * r2 * math.sqrt(r2)
            d4 += af * r2 * r2
    e2 = math.hypot(z2r, z2i) / max(d2, 1e-12)
    e3 = math.hypot(z3r, z3i) / max(d3, 1e-12)
    e4 = math.hypot(z4r, z4i) / max(d4, 1e-12)
    return m2, e2, e3, e4


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _spill(
    blob: np.ndarray, box: tuple[int, int, int, int], disc: tuple[float, float, float]
) -> int:
    """How many of the blob's pixels lie beyond ``disc = (u, v, reach)``: corners of a
    square, arms of an irregular blob."""
    bx, by, bw, bh = box
    u, v, reach = disc
    lim = reach**2
    beyond = 0
    for y in range(by, by + bh):
        yc = y + 0.5
        src = blob[y + 3, bx + 3 : bx + bw + 3]
        for i in range(bw):
            xc = bx + i + 0.5
            beyond += src[i] & ((xc - u) * (xc - u) + (yc - v) * (yc - v) > lim)
    return beyond


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _fit_window(
    gray: np.ndarray,
    x0: int,
    y0: int,
    fil: np.ndarray,
    dark_max: int,
    box: tuple[int, int, int, int],
    whole: bool,
    margin: float,
) -> _Fit:
    """One candidate in its window, of ``gray`` from ``(x0, y0)`` on and as large as ``fil``
    less its margin of :data:`_PAD` pixels (coordinates: the window's, pixel centres at
    ``+ 0.5``); ``fil`` (0/1) is the blob filled (holes too), ``box`` its box ``(bx, by, bw,
    bh)``, the blob its pixels ``<= dark_max``.  Status :data:`_FIT_NONE`: no blob, a ring of
    fewer than 6 pixels, a singular fit, no contrast, or (a whole blob) coverage adding up to
    a pixel or less or without spread; :data:`_FIT_PARTIAL`: ``whole`` is false and all up to
    ``contrast`` is filled in; :data:`_FIT_DISC`: all is.

    Masks are uint8 0/1 with the margin, so that the loops need no bounds tests.  Indices
    are loop variables plus constants >= 0, or run over row slices from 0: numba then drops
    its negative-index tests, and vectorises (a tenth of the time or less).
    """
    bx, by, bw, bh = box
    roi, dark, blob, n_filled, n_blob, darkest = _window_masks(gray, x0, y0, fil, dark_max)
    if n_blob == 0:
        return _no_fit()
    fill = n_blob / n_filled
    inner = _inner_mask(fil)
    ring_x, ring_y, ring_g, n_ring = _ring_points(roi, dark, inner)
    if n_ring < 6:
        return _no_fit()
    ok, a, b, c = _background_plane(ring_x, ring_y, ring_g, n_ring)
    if not ok:
        return _no_fit()
    core = _core_grey(roi, blob, box, darkest)
    contrast = a + b * (bx + 0.5 * bw) + c * (by + 0.5 * bh) - core
    if contrast <= 0.0:
        return _no_fit()
    if not whole:
        return _Fit(
            _FIT_PARTIAL, fill, a, b, c, core, contrast, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        )
    ny, nx = roi.shape
    # the coverage is taken over inner in the box, 2 px wider
    bounds = (max(0, bx - 2), min(nx, bx + bw + 2), max(0, by - 2), min(ny, by + bh + 2))
    cover, s0, sx, sy = _coverage(roi, inner, bounds, (a, b, c), core)
    if s0 <= 1.0:
        return _no_fit()
    ok, area, u, v, cu, cv, lim = _refine_centre(cover, bounds, s0, sx / s0, sy / s0, margin)
    if not ok:
        return _no_fit()
    m2, e2, e3, e4 = _moments(cover, bounds, u, v, (cu, cv, lim))
    if m2 <= 0.0:
        return _no_fit()
    radius = math.sqrt(area / math.pi)
    # a pixel is a box: its own spread adds 1/6 px^2 to E[rho^2] of what it samples
    compact = 2.0 * math.pi * (m2 / area - 1.0 / 6.0) / area
    spill = _spill(blob, box, (u, v, radius + margin)) / n_blob
    return _Fit(_FIT_DISC, fill, a, b, c, core, contrast, u, v, radius, compact, e2, e3, e4, spill)


def _visible_fraction(u: float, v: float, r: float, w: int, h: int) -> float:
    """Fraction of the disc ``(u, v, r)`` inside ``[0, w] x [0, h]`` (sampled on a grid)."""
    n = 48
    t = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    gx, gy = np.meshgrid(t, t)
    inside = gx * gx + gy * gy <= 1.0
    px, py = u + r * gx[inside], v + r * gy[inside]
    seen = (px >= 0.0) & (px <= w) & (py >= 0.0) & (py <= h)
    return float(seen.mean())


def bench_detection(
    sizes: tuple[tuple[int, int], ...] = ((640, 480), (1024, 768)),
    frames: int = 200,
    *,
    fov_h_rad: float = math.radians(60.0),
    seed: int = 0,
) -> dict[str, dict[str, float]]:
    """Detection speed and accuracy on rendered frames (a target at random positions).

    Frames are rendered in chunks (textured background, default noise, radius 4-20 px,
    the disc wholly inside the frame); only :meth:`Detector.detect` is timed.

    Returns
    -------
    ``{"640x480": {"frames": n, "frames_per_s": ..., "rms_px": ..., "missed": ...}, ...}``;
    ``rms_px`` is the RMS distance between the detected and true centres of the found
    targets, ``missed`` how many were not found.
    """
    from oculomotor.vision.render import Background, Disc, Renderer

    rng = np.random.default_rng(seed)
    out: dict[str, dict[str, float]] = {}
    for width, height in sizes:
        pin = Pinhole(int(width), int(height), fov_h_rad)
        renderer = Renderer(pin, Background("texture", seed=seed), rng=rng)
        detector = Detector(pin)
        f = pin.focal_px
        # one frame first: the compiled kernels load (or compile, on a fresh install) untimed
        warm = Disc(0.0, 0.0, math.atan(10.0 / f))
        detector.detect(renderer.render([warm]))
        elapsed, sq, found, done = 0.0, 0.0, 0, 0
        while done < frames:
            batch = []
            for _ in range(min(25, frames - done)):
                r = float(rng.uniform(4.0, 20.0))
                u = float(rng.uniform(r + 2.0, width - r - 2.0))
                v = float(rng.uniform(r + 2.0, height - r - 2.0))
                d_psi, d_theta = pin.angles_from_pixel(u, v)
                disc = Disc(d_psi, d_theta, math.atan(r / f))
                batch.append((renderer.render([disc]), u, v))
            t0 = time.perf_counter()
            results = [detector.detect(img) for img, _, _ in batch]
            elapsed += time.perf_counter() - t0
            for det, (_, u, v) in zip(results, batch, strict=True):
                if det is not None:
                    found += 1
                    sq += (det.u_px - u) ** 2 + (det.v_px - v) ** 2
            done += len(batch)
        out[f"{width}x{height}"] = {
            "frames": float(done),
            "frames_per_s": done / elapsed if elapsed > 0 else math.inf,
            "rms_px": math.sqrt(sq / found) if found else math.nan,
            "missed": float(done - found),
        }
    return out
