"""Hardware: Directed Perception PTU-D46 pan-tilt units over RS-232.

:mod:`.d46` the protocol and motion model (pure), :mod:`.emulator` an emulated unit (pty or
the in-process ``ptuemu://`` pyserial handler), :mod:`.driver` the driver, :mod:`.unit` the
frame loop's actuator, :mod:`.cli` the ``emulate-ptu`` subcommand.
"""

from oculomotor.hw.d46 import Axis, Cmd, Kind, LineSplitter, Reply, Resolution, encode, parse_reply
from oculomotor.hw.driver import (
    LinkStats,
    PtuDisconnected,
    PtuDriver,
    PtuError,
    PtuLimitError,
    PtuProtocolError,
    PtuTimeout,
)
from oculomotor.hw.emulator import Emulator, PtyServer, emulator_for, serve_pty
from oculomotor.hw.unit import PtuUnit

__all__ = [
    "Axis",
    "Cmd",
    "Emulator",
    "Kind",
    "LineSplitter",
    "LinkStats",
    "PtuDisconnected",
    "PtuDriver",
    "PtuError",
    "PtuLimitError",
    "PtuProtocolError",
    "PtuTimeout",
    "PtuUnit",
    "PtyServer",
    "Reply",
    "Resolution",
    "emulator_for",
    "encode",
    "parse_reply",
    "serve_pty",
]
