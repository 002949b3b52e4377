"""The records an eye takes and gives: the unit's state, the camera's observation, the command,
the target estimate, and the record of one step (:class:`EyeStep`).

They are named tuples: one of each is made per eye and frame, and a frozen dataclass costs
several times as much to build.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

from oculomotor.automaton.chart import Event, Mode, Transition

AXES = ("pan", "tilt")


class AxisState(NamedTuple):
    """One axis of a unit as the controller may use it."""

    angle_rad: float
    rate_rad_s: float


class EyeState(NamedTuple):
    """Both axes of an eye's unit (angles in the unit's own frame)."""

    pan: AxisState
    tilt: AxisState


class Observation(NamedTuple):
    """Image errors of the target the camera found (radians): azimuth and elevation of its
    direction in the camera frame (:func:`oculomotor.models.kinematics.k_im`)."""

    d_psi_rad: float
    d_theta_rad: float


class Command(NamedTuple):
    """What an eye asks of its unit for one period, and why.

    ``u_*``: the axis input (commanded rate for a velocity servo, acceleration for a double
    integrator); ``horizon_*``: the saccade's frames left to landing per axis (0 landed, -1
    outside saccades or when no landing exists).
    """

    mode: Mode
    u_pan: float
    u_tilt: float
    horizon_pan: int
    horizon_tilt: int


class TargetEstimate(NamedTuple):
    """The eye's belief about the target on one axis (unit frame): angle, rate, and the
    model input ``v_bar`` a saccade would use."""

    angle_rad: float
    rate_rad_s: float
    accel_rad_s2: float


class SensorModel(NamedTuple):
    """What the eye knows of its camera (from the scenario's ``[camera]``, or a real camera's
    own figures): the standard deviation of a detection's image errors per axis
    (``noise_rad``), the frames between an image's capture and its observation reaching the
    eye (``latency_frames``), and the fractions of frames with no detection
    (``dropout_probability``) and with a false one (``outlier_probability``). The defaults are
    a perfect camera."""

    noise_rad: float = 0.0
    latency_frames: int = 0
    dropout_probability: float = 0.0
    outlier_probability: float = 0.0


class EyeStep(NamedTuple):
    """What happened in one frame of an eye (sismic's macro step, in spirit).

    ``observation``: the frame the eye took in (None when it took none in: ballistic, a scan
    move, or nothing seen); ``transitions``: the transitions of this frame, in order (they
    also reached the eye's listeners as they happened); ``command``: what the unit is asked.
    """

    tick: int
    observation: Observation | None
    transitions: tuple[Transition, ...]
    command: Command


class EyeHooks(Protocol):
    """What a coordinator may decide for an eye during its frame, handed to
    :meth:`~oculomotor.automaton.eye.Eye.update` (the eye asks; it never stores them).

    ``hold_exit``: asked before a saccade ends by one of the eye's own guards (``landed``,
    ``saccade_timeout``); True keeps the eye in the saccade (the coordinator lands its eyes
    together, then releases them with :meth:`~oculomotor.automaton.eye.Eye.release`).
    ``leave_fixation``: asked when a fixation's dwell ends; False keeps the eye on it (yoked
    scanning).
    """

    def hold_exit(self, eye: str, event: Event, numbers: dict) -> bool: ...

    def leave_fixation(self, eye: str) -> bool: ...
