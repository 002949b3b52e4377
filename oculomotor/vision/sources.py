"""Where frames come from: a video file, a live camera, or the renderer.

Every source has the :class:`FrameSource` interface: ``read()`` gives the next frame (uint8
grayscale ``(H, W)`` by default) or ``None`` at the end, ``close()`` releases it, and it is a
context manager.  Opening problems are :class:`~oculomotor.errors.ConfigError` (key
``source``) raised at construction; a live camera that stops delivering frames mid-stream
raises :class:`~oculomotor.errors.SimulationError` (the run cannot continue).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Protocol, Self, runtime_checkable

import cv2
import numpy as np
from numpy.typing import NDArray

from oculomotor.errors import ConfigError, SimulationError
from oculomotor.vision.render import Disc, Renderer


@runtime_checkable
class FrameSource(Protocol):
    """A stream of frames.

    Attributes
    ----------
    name : what the source is, for messages (a path, a device).
    """

    name: str

    def read(self) -> NDArray[np.uint8] | None:
        """The next frame, or ``None`` at the end of the stream."""
        ...

    def close(self) -> None:
        """Release the source (idempotent)."""
        ...

    def __enter__(self) -> Self: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...


class _Closing:
    """Context-manager plumbing shared by the sources."""

    def close(self) -> None:  # pragma: no cover - every source overrides it
        pass

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _to_gray(frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
    if frame.ndim == 3 and frame.shape[2] == 3:
        return np.asarray(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    if frame.ndim == 3 and frame.shape[2] == 4:
        return np.asarray(cv2.cvtColor(frame, cv2.COLOR_BGRA2GRAY), dtype=np.uint8)
    if frame.ndim == 3 and frame.shape[2] == 1:
        return np.ascontiguousarray(frame[:, :, 0])
    return frame


class _Capture(_Closing):
    """A ``cv2.VideoCapture`` that has delivered its first frame."""

    name: str

    def __init__(self, capture: cv2.VideoCapture, name: str, gray: bool, what: str) -> None:
        self.name = name
        self.gray = gray
        self.frames_read = 0
        self._cap: cv2.VideoCapture | None = capture
        ok, first = capture.read()
        if not ok or first is None:
            capture.release()
            self._cap = None
            raise ConfigError(f"expected {what}, got no frame from it", key="source")
        self._first: NDArray[np.uint8] | None = self._convert(first)

    def _convert(self, raw: np.ndarray) -> NDArray[np.uint8]:
        frame = np.asarray(raw if raw.dtype == np.uint8 else np.clip(raw, 0, 255), dtype=np.uint8)
        return _to_gray(frame) if self.gray else frame

    @property
    def frame_rate_hz(self) -> float | None:
        """The frame rate the stream reports, or ``None`` when it reports none."""
        if self._cap is None:
            return None
        fps = float(self._cap.get(cv2.CAP_PROP_FPS))
        return fps if fps > 0.0 else None

    def _next(self) -> NDArray[np.uint8] | None:
        if self._first is not None:
            frame, self._first = self._first, None
            self.frames_read += 1
            return frame
        if self._cap is None:
            return None
        ok, raw = self._cap.read()
        if not ok or raw is None:
            return None
        self.frames_read += 1
        return self._convert(raw)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None
        self._first = None


class VideoFileSource(_Capture):
    """Frames of a video file, decoded by OpenCV (FFmpeg).

    Parameters
    ----------
    path : the file.
    gray : give grayscale frames (else the decoded BGR frames).

    Raises
    ------
    ConfigError (key ``source``, naming the file) when the file is missing or OpenCV cannot
    open it or decode a first frame.
    """

    def __init__(self, path: str | Path, gray: bool = True) -> None:
        p = Path(path)
        self.path = p
        if not p.is_file():
            what = "a directory" if p.is_dir() else "no such file"
            raise ConfigError(f"expected a video file, got {what}", file=p, key="source")
        cap = cv2.VideoCapture(str(p))
        if not cap.isOpened():
            cap.release()
            raise ConfigError(
                "expected a video file OpenCV can decode, got one it cannot open",
                file=p,
                key="source",
            )
        try:
            super().__init__(cap, str(p), gray, "a video file OpenCV can decode")
        except ConfigError as exc:
            raise ConfigError(exc.detail, file=p, key="source") from None

    def read(self) -> NDArray[np.uint8] | None:
        """The next frame, or ``None`` at the end of the file."""
        return self._next()


class DeviceSource(_Capture):
    """Frames of a live camera (``cv2.VideoCapture`` on a device index or path).

    Parameters
    ----------
    index_or_path : a device index (``0``) or path (``/dev/video0``).
    width, height : requested frame size (the device may choose another).
    gray : give grayscale frames (else the BGR frames).

    Raises
    ------
    ConfigError (key ``source``, naming the device) when it cannot be opened or delivers no
    first frame.  :meth:`read` raises :class:`SimulationError` when the device stops
    delivering frames.
    """

    def __init__(
        self,
        index_or_path: int | str | Path,
        width: int | None = None,
        height: int | None = None,
        gray: bool = True,
    ) -> None:
        for key, val in (("source.width", width), ("source.height", height)):
            if val is not None and (isinstance(val, bool) or not isinstance(val, int) or val <= 0):
                raise ConfigError(f"expected a positive integer, got {val!r}", key=key)
        if isinstance(index_or_path, bool) or not isinstance(index_or_path, int | str | Path):
            raise ConfigError(
                f"expected a device index or path, got {index_or_path!r}", key="source"
            )
        if isinstance(index_or_path, int):
            if index_or_path < 0:
                raise ConfigError(
                    f"expected a device index >= 0, got {index_or_path!r}", key="source"
                )
            name = f"camera device {index_or_path}"
            cap = cv2.VideoCapture(index_or_path)
        else:
            name = f"camera device {index_or_path}"
            if not Path(index_or_path).exists():
                raise ConfigError(
                    f"expected a camera device, got no such path: {name}", key="source"
                )
            cap = cv2.VideoCapture(str(index_or_path))
        if not cap.isOpened():
            cap.release()
            raise ConfigError(f"expected a camera OpenCV can open, got {name}", key="source")
        if width is not None:
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        if height is not None:
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        super().__init__(cap, name, gray, f"a camera that delivers frames ({name})")

    def read(self) -> NDArray[np.uint8]:
        """The next frame.

        Raises
        ------
        SimulationError when the device fails to deliver one (unplugged, busy) or is closed.
        """
        if self._cap is None and self._first is None:
            raise SimulationError(f"{self.name}: read after close")
        frame = self._next()
        if frame is None:
            raise SimulationError(
                f"{self.name}: expected a frame, got a read failure after {self.frames_read} "
                "frames (camera unplugged or busy?)"
            )
        return frame


class SyntheticSource(_Closing):
    """Rendered frames through the :class:`FrameSource` interface.

    Parameters
    ----------
    renderer : draws the frames.
    discs_per_frame : frame index -> the discs in that frame.
    frames : how many frames before the end (``None``: endless).
    name : for messages.
    """

    def __init__(
        self,
        renderer: Renderer,
        discs_per_frame: Callable[[int], Sequence[Disc]],
        frames: int | None = None,
        name: str = "synthetic",
    ) -> None:
        if frames is not None and (
            isinstance(frames, bool) or not isinstance(frames, int) or frames < 0
        ):
            raise ConfigError(f"expected a frame count >= 0, got {frames!r}", key="source.frames")
        self.renderer = renderer
        self.discs_per_frame = discs_per_frame
        self.frames = frames
        self.name = name
        self.frames_read = 0
        self._closed = False

    def read(self) -> NDArray[np.uint8] | None:
        """The next rendered frame, or ``None`` after ``frames`` frames or once closed."""
        if self._closed or (self.frames is not None and self.frames_read >= self.frames):
            return None
        frame = self.renderer.render(self.discs_per_frame(self.frames_read))
        self.frames_read += 1
        return frame

    def close(self) -> None:
        self._closed = True


def open_source(
    spec: str | int | Path, width: int | None = None, height: int | None = None
) -> VideoFileSource | DeviceSource:
    """A source from a command-line style spec.

    ``"0"``, ``"1"``, ... (or an int) is a device index, a path under ``/dev/`` a device, and
    anything else a video file (``width``/``height`` apply to devices only).

    Raises
    ------
    ConfigError (key ``source``) when the spec is empty or the source cannot be opened.
    """
    if isinstance(spec, int) and not isinstance(spec, bool):
        return DeviceSource(spec, width, height)
    if not isinstance(spec, str | Path):
        raise ConfigError(
            f"expected a device index, device path or video file, got {spec!r}", key="source"
        )
    text = str(spec).strip()
    if not text:
        raise ConfigError(
            "expected a device index, device path or video file, got an empty string",
            key="source",
        )
    if text.isdigit():
        return DeviceSource(int(text), width, height)
    if text.startswith("/dev/"):
        return DeviceSource(text, width, height)
    return VideoFileSource(text)
