""":class:`PtuUnit`: a :class:`PtuDriver` as an actuator of the frame loop
(:class:`oculomotor.sim.parts.Actuator`)."""

from __future__ import annotations

import time

from oculomotor.automaton.eye import AxisState, Command, EyeState
from oculomotor.hw.d46 import Axis
from oculomotor.hw.driver import PtuDriver, PtuError


class PtuUnit:
    """One pan-tilt unit in the loop: ``apply`` commands the rates (non-blocking), ``state``
    is the driver's prediction now (or at a frame's time).

    ``pan_axis_sign`` / ``tilt_axis_sign`` (+1 or -1) map the controller's frame onto the
    unit's step directions; ``pan_zero_rad`` / ``tilt_zero_rad`` is the controller's angle at
    step 0.
    """

    def __init__(
        self,
        driver: PtuDriver,
        pan_axis_sign: int = 1,
        tilt_axis_sign: int = 1,
        pan_zero_rad: float = 0.0,
        tilt_zero_rad: float = 0.0,
    ):
        for name, s in (("pan_axis_sign", pan_axis_sign), ("tilt_axis_sign", tilt_axis_sign)):
            if s not in (1, -1):
                raise ValueError(f"{name}: expected +1 or -1, got {s!r}")
        self.driver = driver
        self.signs = {Axis.PAN: pan_axis_sign, Axis.TILT: tilt_axis_sign}
        self.zeros = {Axis.PAN: pan_zero_rad, Axis.TILT: tilt_zero_rad}

    def state(self, at: float | None = None) -> EyeState:
        """The predicted pose now, or at ``at`` (monotonic, a frame's time the loop is late
        to): the prediction now carried back at its rates over the lateness (a poll's
        correction since is in it; a ramp's curvature is not, ``accel x lateness^2 / 2``:
        0.03 deg for 15 ms at the plant's 300 deg/s^2, where the lateness itself would be
        0.5 deg at 38 deg/s)."""
        now = time.monotonic()
        pred = self.driver.predicted_rad(now)
        back = 0.0 if at is None else max(0.0, now - at)
        axes = [
            AxisState(self.zeros[a] + self.signs[a] * (p - v * back), self.signs[a] * v)
            for a, (p, v) in ((a, pred[a]) for a in (Axis.PAN, Axis.TILT))
        ]
        return EyeState(axes[0], axes[1])

    def apply(self, command: Command) -> tuple[float, float]:
        sp, st = self.signs[Axis.PAN], self.signs[Axis.TILT]
        pan, tilt = self.driver.set_velocity(sp * command.u_pan, st * command.u_tilt)
        return sp * pan, st * tilt

    def halt(self) -> None:
        self.driver.halt(wait=False)

    def close(self) -> None:
        self.driver.close()

    @property
    def healthy(self) -> bool:
        return self.driver.healthy

    @property
    def fault(self) -> PtuError | None:
        return self.driver.fault

    def __enter__(self) -> PtuUnit:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
