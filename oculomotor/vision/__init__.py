"""Vision core: synthetic frames, the target detector and frame sources.

* :mod:`oculomotor.vision.render`: :class:`Background`, :class:`Disc`, :class:`Renderer`.
* :mod:`oculomotor.vision.detect`: :class:`Detector`, :class:`Detection`,
  :func:`bench_detection`.
* :mod:`oculomotor.vision.sources`: :class:`FrameSource` and its video-file, device and
  synthetic implementations, :func:`open_source`.
"""

from typing import TYPE_CHECKING

from oculomotor._lazy import attach

if TYPE_CHECKING:
    from oculomotor.vision.detect import Detection, Detector, as_gray, bench_detection
    from oculomotor.vision.render import Background, Disc, Projected, Renderer
    from oculomotor.vision.sources import (
        DeviceSource,
        FrameSource,
        SyntheticSource,
        VideoFileSource,
        open_source,
    )
else:  # type checkers read the imports above; at run time the names come on first use
    __getattr__, __dir__ = attach(
        __name__,
        {
            "oculomotor.vision.detect": ("Detection", "Detector", "as_gray", "bench_detection"),
            "oculomotor.vision.render": ("Background", "Disc", "Projected", "Renderer"),
            "oculomotor.vision.sources": (
                "DeviceSource",
                "FrameSource",
                "SyntheticSource",
                "VideoFileSource",
                "open_source",
            ),
        },
    )

__all__ = [
    "Background",
    "Detection",
    "Detector",
    "DeviceSource",
    "Disc",
    "FrameSource",
    "Projected",
    "Renderer",
    "SyntheticSource",
    "VideoFileSource",
    "as_gray",
    "bench_detection",
    "open_source",
]
