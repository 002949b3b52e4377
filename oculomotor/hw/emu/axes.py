"""The two axes of the emulated unit: their settings and their motion.

Each axis keeps the settings the command set changes (speeds, acceleration, bounds) and an
:class:`oculomotor.hw.d46.AxisMotion`, integrated exactly, so a client can predict it.
:class:`Axes` moves both: position moves, halts, the homing cycle, the limit stops. Kept apart
from the command set because this is the unit's mechanics, whatever the protocol says; a
profile with ramped or instant speed changes changes this module, not the replies."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from oculomotor.hw.d46 import Axis, AxisMotion, plan_move


@dataclass(frozen=True)
class Factory:
    """The unit's factory settings (what a power cycle restores)."""

    speed: int = 1000  # desired speed for position moves (steps/s)
    accel: int = 2000  # steps/s^2
    base: int = 0  # start-up speed (stored, not modelled)
    upper: int = 2902  # upper speed bound
    lower: int = 0  # lower speed bound
    echo: bool = True
    verbose: bool = True


class EmuAxis:
    """One axis: its range (steps), resolution (arc-seconds per step), settings and motion."""

    def __init__(self, axis: Axis, lo: int, hi: int, arcsec: float, factory: Factory):
        self.axis = axis
        self.lo, self.hi, self.arcsec = lo, hi, arcsec
        self.motion = AxisMotion(lo=lo, hi=hi)
        self.factory(factory)

    def factory(self, f: Factory) -> None:
        """The factory settings restored; no velocity commanded, no slaved target."""
        self.move_speed = f.speed
        self.vel_cmd = 0
        self.accel = f.accel
        self.base = f.base
        self.upper = f.upper
        self.lower = f.lower
        self.slaved_target: int | None = None

    def target(self) -> int:
        """Where the axis is going (the end of its move), else where it is, in whole steps."""
        m = self.motion
        if m.end_position is not None:
            return round(m.end_position)
        return round(m.position)


class Axes:
    """Pan and tilt, and what moves them. ``axes[Axis.PAN]``; iteration: pan, then tilt."""

    def __init__(
        self,
        pan_range: tuple[int, int],
        tilt_range: tuple[int, int],
        arcsec_per_step: float,
        factory: Factory,
        ramps: bool = True,
    ):
        self.ramps = ramps  # False: velocity-mode speed changes and halts are instant
        self._by_axis = {
            Axis.PAN: EmuAxis(Axis.PAN, *pan_range, arcsec_per_step, factory),
            Axis.TILT: EmuAxis(Axis.TILT, *tilt_range, arcsec_per_step, factory),
        }

    def __getitem__(self, axis: Axis) -> EmuAxis:
        return self._by_axis[axis]

    def __iter__(self) -> Iterator[EmuAxis]:
        return iter(self._by_axis.values())

    def power_up(self, f: Factory) -> None:
        """Factory settings on both axes, limits enforced."""
        for ax in self:
            ax.factory(f)
            ax.motion.enforce = True

    def advance(self, t: float) -> list[tuple[EmuAxis, float]]:
        """Both motions run to ``t``; the axes stopped at a limit on the way, with the time
        (their commanded velocity is cleared)."""
        hits = []
        for ax in self:
            hit = ax.motion.advance(t)
            if hit is not None:
                ax.vel_cmd = 0
                hits.append((ax, hit))
        return hits

    def halt(self, ax: EmuAxis, t: float, velocity_mode: bool) -> None:
        """Decelerate ``ax`` to rest from ``t``; its slaved target (and, in velocity mode,
        its commanded velocity) dropped; at once on a unit without ramps in velocity mode."""
        ax.motion.halt(t, ax.accel if self.ramps or not velocity_mode else 0)
        ax.slaved_target = None
        if velocity_mode:
            ax.vel_cmd = 0

    def velocity(self, ax: EmuAxis, t: float, v: int) -> None:
        """Velocity mode: ``ax`` ramps to ``v`` from ``t`` at its acceleration (at once on a
        unit without ramps)."""
        ax.motion.command_velocity(t, float(v), ax.accel if self.ramps else 0)

    def move(self, ax: EmuAxis, target: int, t: float, velocity_mode: bool) -> None:
        """A position move of ``ax`` to ``target`` from ``t``: at its move speed, or at its
        upper speed bound in velocity mode."""
        speed = ax.move_speed if not velocity_mode else ax.upper
        ax.motion.command_position(t, target, speed, ax.accel)

    def enforce_limits(self, on: bool, t: float) -> None:
        """Position limits enforced (or not) from ``t``."""
        for ax in self:
            ax.motion.advance(t)
            ax.motion.enforce = on

    def settled(self, t: float) -> float:
        """When both axes are at rest (``t`` if they are)."""
        end = t
        for ax in self:
            s = ax.motion.settle_time()
            if math.isfinite(s):
                end = max(end, s)
        return end

    @staticmethod
    def homing_plan(ax: EmuAxis, p: float, v: float) -> list[tuple[float, float]]:
        """The homing cycle of ``ax`` from position ``p`` and velocity ``v``: to its upper
        limit, its lower limit, then 0, at its upper speed bound."""
        speed, accel = ax.upper, ax.accel
        plan = plan_move(p, v, ax.hi, speed, accel)
        plan += plan_move(ax.hi, 0.0, ax.lo, speed, accel)
        plan += plan_move(ax.lo, 0.0, 0.0, speed, accel)
        return plan

    def start_homing(self, t: float) -> float:
        """Both axes start their homing cycle at ``t``; when the last one ends."""
        end = t
        for ax in self:
            m = ax.motion
            m.advance(t)
            m.plan = self.homing_plan(ax, m.position, m.velocity)
            m.end_position = 0.0
            end = max(end, m.settle_time())
        return end

    def homing_time_s(self) -> float:
        """How long the homing cycle takes from rest at 0."""
        m = [AxisMotion(), AxisMotion()]
        for mm, ax in zip(m, self, strict=True):
            mm.plan = self.homing_plan(ax, 0.0, 0.0)
        return max(sum(d for d, _ in mm.plan) for mm in m)
