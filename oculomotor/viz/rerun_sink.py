"""A rerun recorder of runs: mode timelines, transitions, angle series and a 3D view.

:class:`RerunSink` is a sink of the loop (:mod:`oculomotor.sim.parts`) writing to an explicit
``rerun.RecordingStream`` (never the global one). What it logs, on the timelines ``sim_time``
(seconds) and ``tick``:

* ``head/<eye>/mode`` — the eye's mode as a state timeline (``StateChange``; labels and
  colours once, static, as a ``StateConfiguration``): the initial mode at tick 0, then one
  change per transition, at its tick;
* ``head/<eye>/transitions`` — every transition as a ``TextLog``: source, target, cause and
  numbers;
* ``head/coordination/mode`` and ``head/coordination/transitions`` — the head coordinator's
  region (``independent`` / ``synchronous``) as a state timeline, and its changes (heads of
  two eyes or more);
* ``head/<eye>/<axis>/{angle_deg,target_deg,error_deg,input}`` and
  ``head/<eye>/horizon/<axis>`` — scalar series, one row per tick;
* ``world/...`` — the head's eyes (a camera frustum each, turned by its mount, pan and tilt),
  the targets, and each eye's line of sight to the primary target.

With ``batch=True`` (simulations) everything is kept in columns and sent at the end with
``send_columns`` (well under a microsecond per tick); with ``batch=False`` (real-time runs)
each tick is logged as it comes. :func:`blueprint` opens a state timeline of the eyes, the angle
plots, the 3D view and the transition log.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from oculomotor.automaton.chart import Mode, Region, Transition
from oculomotor.automaton.head import HEAD
from oculomotor.models.head import Head, Mount
from oculomotor.sim.parts import BaseSink, RunInfo, Tick

MODE_COLORS = {
    Mode.SCAN: 0x9E9E9EFF,
    Mode.SMOOTH_PURSUIT: 0x4CAF50FF,
    Mode.SACCADE: 0xEF5350FF,
    Mode.REACQUIRE: 0xFFB300FF,
}
REGION_COLORS = {Region.INDEPENDENT: 0x90A4AEFF, Region.SYNCHRONOUS: 0x7E57C2FF}
COORDINATION = "coordination"  # head/coordination/mode: the coordinator's region
AXES = ("pan", "tilt")
_SERIES = ("angle_deg", "target_deg", "error_deg", "input")


def camera_quaternions(rest: tuple[float, float], pan: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """World-from-camera rotations ``rot_z(az) rot_y(-el) rot_z(pan) rot_y(-tilt)`` as
    ``(n, 4)`` quaternions x, y, z, w (the camera looks along +X, Y left, Z up)."""
    mount = Rotation.from_euler("ZY", [rest[0], -rest[1]])
    unit = Rotation.from_euler("ZY", np.column_stack([pan, -np.asarray(tilt)]))
    return np.asarray((mount * unit).as_quat(), dtype=float).reshape(-1, 4)


class RerunSink(BaseSink):
    """Logs a run to ``recording`` (see the module docstring for the entity paths)."""

    def __init__(self, recording: rr.RecordingStream, *, batch: bool = True) -> None:
        self.rec = recording
        self.batch = batch
        self._info: RunInfo | None = None
        self._cols: dict[str, dict[str, list[Any]]] = {}
        self._states: dict[str, list[tuple[int, float, str]]] = {}
        self._texts: dict[str, list[tuple[int, float, str]]] = {}
        self._started: set[str] = set()
        self._mounts: dict[str, Mount] = {}

    # ------------------------------------------------------------------ the loop's calls
    def on_start(self, info: RunInfo) -> None:
        self._info = info
        self._mounts = {e.name: e.mount for e in info.head.eyes} if info.head else {}
        self._cols = {e: {} for e in info.eyes}
        self._states = {e: [] for e in info.eyes}
        self._texts = {e: [] for e in info.eyes}
        self._started = set()
        for eye in info.eyes:
            self.rec.log(
                f"head/{eye}/mode",
                rr.StateConfiguration(
                    values=[m.label for m in Mode],
                    labels=[m.label.replace("_", " ") for m in Mode],
                    colors=np.array([MODE_COLORS[m] for m in Mode], dtype=np.uint32),
                ),
                static=True,
            )
        if len(info.eyes) >= 2:
            self._states[COORDINATION] = []
            self._texts[COORDINATION] = []
            self.rec.log(
                f"head/{COORDINATION}/mode",
                rr.StateConfiguration(
                    values=[r.label for r in Region],
                    labels=[r.label for r in Region],
                    colors=np.array([REGION_COLORS[r] for r in Region], dtype=np.uint32),
                ),
                static=True,
            )
        if info.head is not None:
            self._log_rig(info.head)

    def on_transition(self, transition: Transition) -> None:
        eye = COORDINATION if transition.eye == HEAD else transition.eye
        if eye == COORDINATION:
            self._start_region(transition.tick, transition.time_s)
        numbers = ", ".join(f"{k}={v}" for k, v in transition.numbers.items())
        text = f"{transition.source} -> {transition.target} ({transition.cause}) {numbers}"
        self._change(eye, transition.tick, transition.time_s, transition.target)
        self._text(eye, transition.tick, transition.time_s, text.strip())

    def on_tick(self, tick: Tick) -> None:
        if self.batch:
            self._append(tick)
        else:
            self._log_tick(tick)

    def on_end(self) -> None:
        if self.batch:
            self._send_columns()
        self.rec.flush()

    # ------------------------------------------------------------------ state and text
    def _change(self, eye: str, tick: int, time_s: float, state: str) -> None:
        if self.batch:
            self._states[eye].append((tick, time_s, state))
        else:
            self.rec.set_time("tick", sequence=tick)
            self.rec.set_time("sim_time", duration=time_s)
            self.rec.log(f"head/{eye}/mode", rr.StateChange(state=state))

    def _text(self, eye: str, tick: int, time_s: float, text: str) -> None:
        if self.batch:
            self._texts[eye].append((tick, time_s, text))
        else:
            self.rec.set_time("tick", sequence=tick)
            self.rec.set_time("sim_time", duration=time_s)
            self.rec.log(f"head/{eye}/transitions", rr.TextLog(text, level="INFO"))

    # ------------------------------------------------------------------ per tick
    def _rows(self, tick: Tick) -> dict[str, dict[str, Any]]:
        """The scalar and 3D values of one tick, per eye."""
        out: dict[str, dict[str, Any]] = {}
        points = tick.scene.points
        for e in tick.eyes:
            row: dict[str, Any] = {}
            for i, ax in enumerate(AXES):
                angle = e.state[i][0]
                target = e.truth[i]
                err = math.remainder(target - angle, 2 * math.pi) if i == 0 else target - angle
                row[f"{ax}/angle_deg"] = math.degrees(angle)
                row[f"{ax}/target_deg"] = math.degrees(target)
                row[f"{ax}/error_deg"] = math.degrees(err)
                row[f"{ax}/input"] = e.applied[i]
            row["horizon/pan"] = float(e.command.horizon_pan)
            row["horizon/tilt"] = float(e.command.horizon_tilt)
            mount = self._mounts.get(e.name)
            if mount is not None:
                row["pose"] = (e.state[0][0], e.state[1][0])
                row["sight"] = [list(mount.position_m), list(points[0])] if points else None
            out[e.name] = row
        return out

    def _start_region(self, tick: int, time_s: float) -> None:
        """The coordination region a run starts in (a coordinator starts independent), logged
        once, before the coordinator's first change or on the first tick."""
        if COORDINATION in self._started or COORDINATION not in self._states:
            return
        self._started.add(COORDINATION)
        self._change(COORDINATION, tick, time_s, Region.INDEPENDENT.label)

    def _append(self, tick: Tick) -> None:
        if tick.coordination >= 0:
            self._start_region(tick.tick, tick.time_s)
        for eye, row in self._rows(tick).items():
            if eye not in self._started:
                self._started.add(eye)
                first = next(x for x in tick.eyes if x.name == eye)
                self._states[eye].insert(0, (tick.tick, tick.time_s, first.command.mode.label))
            cols = self._cols[eye]
            cols.setdefault("tick", []).append(tick.tick)
            cols.setdefault("time", []).append(tick.time_s)
            for k, v in row.items():
                cols.setdefault(k, []).append(v)
        self._cols.setdefault("__world__", {}).setdefault("tick", []).append(tick.tick)
        self._cols["__world__"].setdefault("time", []).append(tick.time_s)
        self._cols["__world__"].setdefault("points", []).append(list(tick.scene.points))

    def _log_tick(self, tick: Tick) -> None:
        rec = self.rec
        rec.set_time("tick", sequence=tick.tick)
        rec.set_time("sim_time", duration=tick.time_s)
        if tick.coordination >= 0:
            self._start_region(tick.tick, tick.time_s)
        for eye, row in self._rows(tick).items():
            if eye not in self._started:
                self._started.add(eye)
                first = next(x for x in tick.eyes if x.name == eye)
                rec.log(f"head/{eye}/mode", rr.StateChange(state=first.command.mode.label))
            for k, v in row.items():
                if k == "pose":
                    mount = self._mount(eye)
                    q = camera_quaternions(mount.rest_rad, np.array([v[0]]), np.array([v[1]]))
                    rec.log(f"world/{eye}/camera", rr.Transform3D(quaternion=q[0]))
                elif k == "sight":
                    if v is not None:
                        rec.log(f"world/{eye}/sight", rr.LineStrips3D([v]))
                else:
                    rec.log(f"head/{eye}/{k}", rr.Scalars(v))
        if tick.scene.points:
            rec.log("world/targets", rr.Points3D(tick.scene.points, radii=0.02))

    # ------------------------------------------------------------------ batch
    def _send_columns(self) -> None:
        rec = self.rec
        for eye in self._states:
            cols = self._cols.get(eye, {})
            states = self._states[eye]
            if states:
                rec.send_columns(
                    f"head/{eye}/mode",
                    indexes=self._index([s[0] for s in states], [s[1] for s in states]),
                    columns=rr.StateChange.columns(state=[s[2] for s in states]),
                )
            texts = self._texts[eye]
            if texts:
                rec.send_columns(
                    f"head/{eye}/transitions",
                    indexes=self._index([t[0] for t in texts], [t[1] for t in texts]),
                    columns=rr.TextLog.columns(
                        text=[t[2] for t in texts], level=["INFO"] * len(texts)
                    ),
                )
            if not cols:
                continue
            index = self._index(cols["tick"], cols["time"])
            for ax in AXES:
                for s in _SERIES:
                    rec.send_columns(
                        f"head/{eye}/{ax}/{s}",
                        indexes=index,
                        columns=rr.Scalars.columns(scalars=np.asarray(cols[f"{ax}/{s}"])),
                    )
                rec.send_columns(
                    f"head/{eye}/horizon/{ax}",
                    indexes=index,
                    columns=rr.Scalars.columns(scalars=np.asarray(cols[f"horizon/{ax}"])),
                )
            if "pose" in cols:
                self._send_pose(eye, cols, index)
        world = self._cols.get("__world__")
        if world and world["points"] and world["points"][0]:
            n = len(world["points"][0])
            flat = np.asarray([p for pts in world["points"] for p in pts], dtype=float)
            rec.send_columns(
                "world/targets",
                indexes=self._index(world["tick"], world["time"]),
                columns=rr.Points3D.columns(positions=flat).partition([n] * len(world["tick"])),
            )

    def _send_pose(self, eye: str, cols: dict[str, list[Any]], index: list[rr.TimeColumn]) -> None:
        """``eye``'s camera pose and line of sight, as columns."""
        rec = self.rec
        pose = np.asarray(cols["pose"], dtype=float)
        q = camera_quaternions(self._mount(eye).rest_rad, pose[:, 0], pose[:, 1])
        rec.send_columns(
            f"world/{eye}/camera",
            indexes=index,
            columns=rr.Transform3D.columns(quaternion=q),
        )
        ok = [i for i, v in enumerate(cols["sight"]) if v is not None]
        if ok:
            rec.send_columns(
                f"world/{eye}/sight",
                indexes=self._index([cols["tick"][i] for i in ok], [cols["time"][i] for i in ok]),
                columns=rr.LineStrips3D.columns(strips=[[cols["sight"][i]] for i in ok]).partition(
                    [1] * len(ok)
                ),
            )

    def _mount(self, eye: str) -> Mount:
        return self._mounts.get(eye, Mount())

    @staticmethod
    def _index(ticks: list[int], times: list[float]) -> list[rr.TimeColumn]:
        return [
            rr.TimeColumn("tick", sequence=np.asarray(ticks, dtype=np.int64)),
            rr.TimeColumn("sim_time", duration=np.asarray(times, dtype=float)),
        ]

    # ------------------------------------------------------------------ static
    def _log_rig(self, head: Head) -> None:
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(
            "world/head",
            rr.Points3D([e.mount.position_m for e in head.eyes], radii=0.015, labels=[
                e.name for e in head.eyes
            ]),
            static=True,
        )  # fmt: skip
        for e in head.eyes:
            cam = e.plant.camera
            focal = (cam.width_px / 2.0) / math.tan(cam.fov_h_rad / 2.0)
            rec.log(
                f"world/{e.name}/camera",
                rr.Transform3D(translation=e.mount.position_m),
                static=True,
            )
            rec.log(
                f"world/{e.name}/camera",
                rr.Pinhole(
                    focal_length=focal,
                    width=cam.width_px,
                    height=cam.height_px,
                    camera_xyz=rr.ViewCoordinates.FLU,
                    image_plane_distance=0.3,
                ),
                static=True,
            )


def blueprint(eyes: tuple[str, ...]) -> rrb.Blueprint:
    """The layout a recording opens with: the eyes' mode timelines over the angle plots, the
    3D view and the transition log beside them."""
    plots = [
        rrb.TimeSeriesView(origin=f"head/{eye}/{ax}", name=f"{eye} {ax} (deg)")
        for eye in eyes
        for ax in AXES
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.StateTimelineView(origin="head", contents="head/*/mode", name="modes"),
                *plots,
                row_shares=[1] + [2] * len(plots),
            ),
            rrb.Vertical(
                rrb.Spatial3DView(origin="world", name="head"),
                rrb.TextLogView(origin="head", contents="head/*/transitions", name="transitions"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def recording(
    name: str, eyes: tuple[str, ...], *, path: str | None = None, spawn: bool = False
) -> rr.RecordingStream:
    """A new recording of a run (``path``: saved to an .rrd file; ``spawn``: shown in a
    viewer) with :func:`blueprint` sent."""
    rec = rr.RecordingStream("oculomotor", recording_id=None)
    if path is not None:
        rec.save(path)
    if spawn:
        rec.spawn()
    rec.send_blueprint(blueprint(eyes))
    rec.log("run", rr.TextDocument(f"scenario {name}"), static=True)
    return rec
