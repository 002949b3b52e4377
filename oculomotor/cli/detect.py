"""``oculomotor detect``: the target detector on a video file or a camera (:func:`cmd_detect`)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from oculomotor.cli.common import Command, integer
from oculomotor.errors import ConfigError


def add_arguments(dt: argparse.ArgumentParser) -> None:
    dt.add_argument("source", help="a video file, a device index (0, 1, ...) or /dev/videoN")
    dt.add_argument(
        "--plant",
        "--camera",
        dest="plant",
        default="ptu-d46-17.5",
        help="plant file whose camera model to use (--camera: its older name)",
    )
    dt.add_argument("--json", action="store_true", help="one JSON object per frame")
    dt.add_argument(
        "--max-frames", type=integer(1, 10**9), default=None, help="stop after N frames"
    )


def cmd_detect(args: argparse.Namespace) -> int:
    """The target detector on a video file or a live device, one line (or JSON object) per
    frame, through the camera model of a plant file: check a camera sees the target before a
    hardware run."""
    from oculomotor.models.kinematics import Pinhole
    from oculomotor.scenario import load_plant, resolve_reference
    from oculomotor.vision import Detector, open_source

    plant = load_plant(resolve_reference("plants", args.plant, Path.cwd() / "detect"))
    cam = plant.camera
    detector = None
    n = 0
    with open_source(args.source) as source:
        while args.max_frames is None or n < args.max_frames:
            frame = source.read()
            if frame is None:
                break
            h, w = frame.shape[:2]
            if detector is None:
                if (w, h) != (cam.width_px, cam.height_px):
                    print(
                        f"note: frames are {w}x{h}, the plant's camera {cam.width_px}x"
                        f"{cam.height_px}: its {math.degrees(cam.fov_h_rad):.1f} deg field of "
                        "view is kept across the frame's width",
                        file=sys.stderr,
                    )
                detector = Detector(Pinhole(w, h, cam.fov_h_rad))
            det = detector.detect(frame)
            row: dict[str, Any] = {"frame": n, "found": det is not None}
            if det is not None:
                row |= {
                    "u_px": round(det.u_px, 3),
                    "v_px": round(det.v_px, 3),
                    "confidence": round(det.confidence, 3),
                    "d_psi_deg": round(math.degrees(det.d_psi_rad), 4),
                    "d_theta_deg": round(math.degrees(det.d_theta_rad), 4),
                }
            if args.json:
                print(json.dumps(row), flush=True)
            elif det is None:
                print(f"frame {n:6d}  not found", flush=True)
            else:
                print(
                    f"frame {n:6d}  u {row['u_px']:9.3f} px  v {row['v_px']:9.3f} px  "
                    f"confidence {row['confidence']:.3f}  d_psi {row['d_psi_deg']:+8.3f} deg  "
                    f"d_theta {row['d_theta_deg']:+8.3f} deg",
                    flush=True,
                )
            n += 1
    if n == 0:
        raise ConfigError(f"expected frames from {args.source!r}, got none", key="SOURCE")
    return 0


COMMAND = Command(
    "detect",
    "run the target detector on a video file or a camera",
    add_arguments,
    cmd_detect,
    description="Run the target detector on a video file or a camera: one line (or JSON object) "
    "per frame. u_px and v_px put pixel centres at +0.5 (the top-left pixel's centre is "
    "(0.5, 0.5)); OpenCV puts it at (0, 0): subtract 0.5 to compare with OpenCV.",
)
