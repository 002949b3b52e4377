"""Hardware: Directed Perception PTU-D46 pan-tilt units over RS-232.

:mod:`.d46` the protocol and motion model (pure), :mod:`.emulator` an emulated unit (pty or
the in-process ``ptuemu://`` pyserial handler; its parts in :mod:`.emu`), :mod:`.driver` the
driver, :mod:`.unit` the frame loop's actuator (the ``emulate-ptu`` command is
:mod:`oculomotor.cli.emulate_ptu`).
"""

from typing import TYPE_CHECKING

from oculomotor._lazy import attach

if TYPE_CHECKING:
    from oculomotor.hw.d46 import (
        Axis,
        Cmd,
        Kind,
        LineSplitter,
        Reply,
        Resolution,
        encode,
        parse_reply,
    )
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
else:  # type checkers read the imports above; at run time the names come on first use
    __getattr__, __dir__ = attach(
        __name__,
        {
            "oculomotor.hw.d46": (
                "Axis",
                "Cmd",
                "Kind",
                "LineSplitter",
                "Reply",
                "Resolution",
                "encode",
                "parse_reply",
            ),
            "oculomotor.hw.driver": (
                "LinkStats",
                "PtuDisconnected",
                "PtuDriver",
                "PtuError",
                "PtuLimitError",
                "PtuProtocolError",
                "PtuTimeout",
            ),
            "oculomotor.hw.emulator": ("Emulator", "PtyServer", "emulator_for", "serve_pty"),
            "oculomotor.hw.unit": ("PtuUnit",),
        },
    )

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
