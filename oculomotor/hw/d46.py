"""The PTU-D46 ASCII protocol and the unit's motion model, as pure functions (no I/O).

* :class:`Cmd` and :func:`encode` turn a command into the bytes the unit reads;
* :func:`parse_reply` turns one reply line into a :class:`Reply`;
* :class:`LineSplitter` cuts a byte stream (CR, LF or CRLF endings, partial reads) into lines;
* :class:`Resolution` converts steps <-> radians through the unit's arc-seconds per step;
* :class:`AxisMotion` is the motion law of one axis (velocity ramps and trapezoidal moves at a
  constant acceleration, hard stop at enforced limits), integrated exactly. The emulator runs it
  as the unit, the driver runs it as its prediction of the unit.
"""

from __future__ import annotations

import enum
import math
import numbers
import re
from dataclasses import dataclass, field, replace

from oculomotor.errors import ConfigError, EncodeError, ReplyError

#: the byte that ends each command the driver sends (the unit also takes CR)
DELIMITER = b" "
#: bits per character on the wire (8N1: start + 8 data + stop)
BITS_PER_CHAR = 10
#: the largest magnitude a numeric argument may have (the firmware's field width)
MAX_ARGUMENT = 9_999_999


class Axis(enum.Enum):
    PAN = "P"
    TILT = "T"

    @property
    def label(self) -> str:
        return "Pan" if self is Axis.PAN else "Tilt"


class Arg(enum.Enum):
    """What a command takes after its letters."""

    NONE = 0  # a bare command (no query form)
    QUERY = 1  # query only
    SIGNED = 2  # a signed integer sets, nothing queries
    SIGNED_OR_QUERY = 3
    UNSIGNED_OR_QUERY = 4


class Cmd(enum.Enum):
    """Every command of the unit: ``(letters, per axis, argument)``.

    Axis commands are spelled axis letter first (``PP``, ``TS``), except the one-axis halt,
    which is ``H`` then the axis letter (``HP``, ``HT``).
    """

    POSITION = ("P", True, Arg.SIGNED_OR_QUERY)
    OFFSET = ("O", True, Arg.SIGNED)
    SPEED = ("S", True, Arg.SIGNED_OR_QUERY)
    ACCEL = ("A", True, Arg.UNSIGNED_OR_QUERY)
    BASE_SPEED = ("B", True, Arg.UNSIGNED_OR_QUERY)
    UPPER_SPEED = ("U", True, Arg.UNSIGNED_OR_QUERY)
    LOWER_SPEED = ("L", True, Arg.UNSIGNED_OR_QUERY)
    MIN_POSITION = ("N", True, Arg.QUERY)
    MAX_POSITION = ("X", True, Arg.QUERY)
    RESOLUTION = ("R", True, Arg.QUERY)
    CURRENT_SPEED = ("D", True, Arg.QUERY)
    HALT_AXIS = ("H", True, Arg.NONE)
    LIMITS = ("L", False, Arg.QUERY)
    LIMITS_ENABLE = ("LE", False, Arg.NONE)
    LIMITS_DISABLE = ("LD", False, Arg.NONE)
    IMMEDIATE = ("I", False, Arg.NONE)
    SLAVED = ("S", False, Arg.NONE)
    AWAIT = ("A", False, Arg.NONE)
    HALT = ("H", False, Arg.NONE)
    RESET = ("R", False, Arg.NONE)
    CONTROL_INDEPENDENT = ("CI", False, Arg.NONE)
    CONTROL_VELOCITY = ("CV", False, Arg.NONE)
    ECHO_ON = ("EE", False, Arg.NONE)
    ECHO_OFF = ("ED", False, Arg.NONE)
    TERSE = ("FT", False, Arg.NONE)
    VERBOSE = ("FV", False, Arg.NONE)
    VERSION = ("V", False, Arg.QUERY)

    @property
    def letters(self) -> str:
        return self.value[0]

    @property
    def per_axis(self) -> bool:
        return self.value[1]

    @property
    def arg(self) -> Arg:
        return self.value[2]

    @property
    def settable(self) -> bool:
        return self.arg in (Arg.SIGNED, Arg.SIGNED_OR_QUERY, Arg.UNSIGNED_OR_QUERY)

    @property
    def queryable(self) -> bool:
        return self.arg in (Arg.QUERY, Arg.SIGNED_OR_QUERY, Arg.UNSIGNED_OR_QUERY)

    def spelled(self, axis: Axis | None = None) -> str:
        """The command's letters for ``axis`` (``PP``, ``HT``, ``LE``)."""
        if not self.per_axis:
            return self.letters
        if axis is None:
            raise EncodeError(
                f"{self.name}: expected an axis (Axis.PAN or Axis.TILT), got None", key="axis"
            )
        if self is Cmd.HALT_AXIS:
            return "H" + axis.value
        return axis.value + self.letters


#: the axis commands by their second letter (what the unit reads after ``P`` / ``T``)
AXIS_COMMANDS = {c.letters: c for c in Cmd if c.per_axis and c is not Cmd.HALT_AXIS}
#: the unit-wide commands by their letters
UNIT_COMMANDS = {c.letters: c for c in Cmd if not c.per_axis}


def encode(
    cmd: Cmd, axis: Axis | None = None, value: int | None = None, *, delimiter: bytes = DELIMITER
) -> bytes:
    """The bytes of one command, delimiter included.

    ``value`` None queries (for a queryable command) or sends a bare command; an integer sets.
    Raises :class:`EncodeError` (a ``ValueError`` and a ``ConfigError``) naming the argument.
    """
    if not isinstance(cmd, Cmd):
        raise EncodeError(f"expected a Cmd, got {cmd!r}", key="cmd")
    if delimiter not in (b" ", b"\r"):
        raise EncodeError(f"expected b' ' or b'\\r', got {delimiter!r}", key="delimiter")
    if cmd.per_axis:
        if not isinstance(axis, Axis):
            raise EncodeError(
                f"{cmd.name}: expected an axis (Axis.PAN or Axis.TILT), got {axis!r}", key="axis"
            )
    elif axis is not None:
        raise EncodeError(
            f"{cmd.name} is a unit-wide command: expected no axis, got {axis!r}", key="axis"
        )
    letters = cmd.spelled(axis)
    if value is None:
        if cmd.arg in (Arg.SIGNED,):
            raise EncodeError(
                f"{letters}: expected an integer value (it has no query form), got None",
                key="value",
            )
        return letters.encode("ascii") + delimiter
    if not cmd.settable:
        raise EncodeError(
            f"{letters}: expected no value (it cannot be set), got {value!r}", key="value"
        )
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise EncodeError(
            f"{letters}: expected an integer number of steps (or steps/s), got {value!r}",
            key="value",
        )
    v = int(value)
    if cmd.arg is Arg.UNSIGNED_OR_QUERY and v < 0:
        raise EncodeError(f"{letters}: expected a non-negative integer, got {v}", key="value")
    if abs(v) > MAX_ARGUMENT:
        raise EncodeError(f"{letters}: expected |value| <= {MAX_ARGUMENT}, got {v}", key="value")
    return f"{letters}{v}".encode("ascii") + delimiter


def wire_time_s(n_chars: int, baud: float) -> float:
    """Seconds ``n_chars`` characters take on the wire at ``baud`` (8N1)."""
    return n_chars * BITS_PER_CHAR / baud


# ---------------------------------------------------------------- replies
class Kind(enum.Enum):
    SUCCESS = "*"
    ERROR = "!"
    NOTICE = "!axis"


@dataclass(frozen=True)
class Reply:
    """One reply line: its kind, its value (int, float, str or None), its text.

    ``message`` is the text after the marker; ``echo`` what preceded the marker on the line
    (the unit's echo of the command when echo is on); ``axis`` the axis of a notice;
    ``notices`` the limit notices that came first on the same line (an older firmware's ``R``
    replies ``!T!T!P!P*``: the limits its homing touches, then the acknowledgement).
    """

    kind: Kind
    value: int | float | str | None
    message: str
    echo: str = ""
    axis: Axis | None = None
    notices: tuple[Axis, ...] = ()

    @property
    def ok(self) -> bool:
        return self.kind is Kind.SUCCESS


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_MARKER = re.compile(r"(?:^|(?<=\s))([*!])")
_LEADING_NOTICES = re.compile(r"^((?:![PT])+)([*!].*)?$")


#: an error reply that is a position limit's (``! Maximum allowable Pan position is 3090``), as
#: opposed to any other error whose text happens to name a position
_LIMIT_ERROR = re.compile(r"\b(?:maximum|minimum)\b.*\bposition\b", re.IGNORECASE)


def is_limit_error(message: str) -> bool:
    """Whether the ``!`` reply text ``message`` refuses a move beyond a position limit."""
    return _LIMIT_ERROR.search(message) is not None


def parse_number(text: str) -> int | float | None:
    """``text`` as an int (no point) or float, or None when it is not exactly a number."""
    t = text.strip()
    if not _NUMBER.fullmatch(t):
        return None
    if re.fullmatch(r"[-+]?\d+", t):
        return int(t)
    return float(t)


_VALUE_AFTER = ("is", ":", "=")  # the words after which a verbose sentence puts its value


def _value_of(text: str) -> int | float | str | None:
    """A reply's value: the text itself as a number; in a sentence (a verbose reply, whose
    wording differs between firmware versions) its only number, else the number right after
    ``is`` / ``:`` / ``=``, else its first; the text when it holds no number."""
    if not text:
        return None
    n = parse_number(text)
    if n is not None:
        return n
    words = text.replace(":", " : ").replace("=", " = ").split()
    found: list[tuple[int, int | float]] = []
    for i, word in enumerate(words):
        n = parse_number(word.rstrip(".,;)").lstrip("("))
        if n is not None:
            found.append((i, n))
    if not found:
        return text
    if len(found) > 1:
        for i, n in found:
            if i > 0 and words[i - 1].lower() in _VALUE_AFTER:
                return n
    return found[0][1]


def parse_reply(line: str | bytes) -> Reply:
    """One line of the unit's output (line ending optional) as a :class:`Reply`.

    ``*`` success, ``* 1000`` / ``* Current Pan position is 1000`` success with a value,
    ``! message`` an error (its number, if any, as the value), ``!P`` / ``!T`` a limit notice.
    Text before the marker is kept as ``echo``. Raises :class:`ReplyError` when the line has
    no marker (garbage or a banner).
    """
    if isinstance(line, bytes | bytearray):
        line = bytes(line).decode("latin-1")
    text = line.strip("\r\n").strip()
    lead = _LEADING_NOTICES.match(text)
    if lead is not None and lead.group(2):
        # notices, then a reply on the same line: the reply, with the notices it carries
        inner = parse_reply(lead.group(2))
        axes = tuple(Axis(c) for c in lead.group(1).replace("!", ""))
        return replace(inner, notices=axes + inner.notices)
    if lead is not None and len(text) > 2:  # several notices on one line: the first, and the rest
        axes = tuple(Axis(c) for c in text.replace("!", ""))
        return Reply(
            Kind.NOTICE, axes[0].value, f"{axes[0].label} limit hit", "", axes[0], axes[1:]
        )
    m = _MARKER.search(text)
    if m is None:
        raise ReplyError(f"expected a reply ('*' or '!' first), got {text!r}")
    echo = text[: m.start(1)].strip()
    marker = m.group(1)
    rest = text[m.end(1) :]
    if marker == "*":
        body = rest.strip()
        return Reply(Kind.SUCCESS, _value_of(body), body, echo)
    if rest[:1] in ("P", "T") and rest[1:].strip() == "":
        axis = Axis(rest[:1])
        return Reply(Kind.NOTICE, axis.value, f"{axis.label} limit hit", echo, axis)
    body = rest.strip()
    if not body:
        raise ReplyError(f"expected an error message after '!', got {text!r}")
    return Reply(Kind.ERROR, _value_of(body), body, echo)


class LineSplitter:
    """Incremental line splitter: :meth:`feed` bytes, get the complete lines.

    A line ends at CR, LF or CRLF (a CRLF split across two feeds still ends one line); empty
    lines are dropped; ``pending`` is the partial line so far.
    """

    def __init__(self, max_line: int = 4096):
        self._buf = bytearray()
        self._after_cr = False
        self.max_line = max_line

    @property
    def pending(self) -> bytes:
        return bytes(self._buf)

    def clear(self) -> None:
        self._buf.clear()
        self._after_cr = False

    def feed(self, data: bytes) -> list[str]:
        lines: list[str] = []
        for b in data:
            if b == 0x0A and self._after_cr:
                self._after_cr = False
                continue
            self._after_cr = b == 0x0D
            if b in (0x0A, 0x0D):
                if self._buf:
                    lines.append(self._buf.decode("latin-1"))
                self._buf.clear()
            else:
                self._buf.append(b)
                if len(self._buf) > self.max_line:  # a runaway line: cut it
                    lines.append(self._buf.decode("latin-1"))
                    self._buf.clear()
        return lines


# ---------------------------------------------------------------- units
ARCSEC_PER_RAD = 180.0 * 3600.0 / math.pi


@dataclass(frozen=True)
class Resolution:
    """An axis's resolution: arc-seconds per step (the unit's ``PR`` / ``TR`` reply)."""

    arcsec_per_step: float

    def __post_init__(self) -> None:
        a = self.arcsec_per_step
        if (
            isinstance(a, bool)
            or not isinstance(a, numbers.Real)
            or not (math.isfinite(a) and a > 0)
        ):
            raise ConfigError(
                f"expected a finite positive number of arc-seconds per step, got {a!r}",
                key="arcsec_per_step",
            )

    @property
    def rad_per_step(self) -> float:
        return self.arcsec_per_step / ARCSEC_PER_RAD

    def to_rad(self, steps: float) -> float:
        return steps * self.rad_per_step

    def to_steps(self, rad: float) -> int:
        """The nearest whole number of steps to ``rad`` (halves away from zero)."""
        x = rad / self.rad_per_step
        if not math.isfinite(x):
            raise ValueError(f"expected a finite angle (rad), got {rad!r}")
        return int(math.copysign(math.floor(abs(x) + 0.5), x))

    def to_steps_float(self, rad: float) -> float:
        return rad / self.rad_per_step


# ---------------------------------------------------------------- motion
def _first_crossing(p: float, v: float, a: float, dur: float, bound: float) -> float | None:
    """The first time in (0, dur] at which p + v t + a t^2 / 2 reaches ``bound``, or None."""
    d = bound - p
    if d == 0.0:
        return None
    roots: list[float] = []
    if a == 0.0:
        if v != 0.0:
            roots.append(d / v)
    else:
        disc = v * v + 2.0 * a * d
        if disc >= 0.0:
            s = math.sqrt(disc)
            roots += [(-v + s) / a, (-v - s) / a]
    good = [r for r in roots if 1e-12 < r <= dur]
    return min(good) if good else None


@dataclass
class AxisMotion:
    """One axis under piecewise-constant acceleration, integrated exactly.

    The state at ``t`` is ``(position, velocity)``; the plan is a list of ``(duration, accel)``
    segments from ``t``, then constant velocity (0 after a move). With ``enforce`` the axis
    stops dead at ``lo`` / ``hi`` (the unit's limit stop); :meth:`advance` reports when.
    """

    position: float = 0.0
    velocity: float = 0.0
    t: float = 0.0
    lo: float = -math.inf
    hi: float = math.inf
    enforce: bool = True
    plan: list[tuple[float, float]] = field(default_factory=list)
    end_position: float | None = None  # a move's exact landing point
    cruise: float | None = None  # a velocity ramp's exact final speed

    # -- evaluation
    def _walk(
        self, t: float
    ) -> tuple[float, float, float | None, list[tuple[float, float]], float | None]:
        """Integrate from the state to ``t``: (pos, vel, limit-hit time or None, plan left,
        landing point left)."""
        p, v, now = self.position, self.velocity, self.t
        plan = list(self.plan)
        end = self.end_position
        while now < t:
            if plan:
                dur, a = plan[0]
                step = min(dur, t - now)
            else:
                dur, a, step = math.inf, 0.0, t - now
            if self.enforce and end is None:  # moves are checked when commanded
                hits = [
                    c
                    for c in (
                        _first_crossing(p, v, a, step, self.hi) if p < self.hi else None,
                        _first_crossing(p, v, a, step, self.lo) if p > self.lo else None,
                    )
                    if c is not None
                ]
                if hits:
                    tau = min(hits)
                    pos = p + v * tau + 0.5 * a * tau * tau
                    bound = self.hi if abs(pos - self.hi) < abs(pos - self.lo) else self.lo
                    return bound, 0.0, now + tau, [], None
            p += v * step + 0.5 * a * step * step
            v += a * step
            now += step
            if plan:
                if step >= dur:
                    plan.pop(0)
                    if not plan and end is not None:
                        p, v, end = end, 0.0, None
                    elif not plan and self.cruise is not None:
                        v = self.cruise
                else:
                    plan[0] = (dur - step, a)
        return p, v, None, plan, end

    def at(self, t: float) -> tuple[float, float]:
        """(position, velocity) at ``t`` (>= the state's time), without changing the state."""
        p, v, _, _, _ = self._walk(max(t, self.t))
        return p, v

    def advance(self, t: float) -> float | None:
        """Move the state to ``t``; the time a limit stopped the axis, or None."""
        if t <= self.t:
            return None
        p, v, hit, plan, end = self._walk(t)
        self.position, self.velocity, self.plan, self.end_position = p, v, plan, end
        self.t = t  # after a limit stop the axis rests at the bound, so the state holds to t
        return hit

    @property
    def moving(self) -> bool:
        return bool(self.plan) or self.velocity != 0.0

    def settle_time(self) -> float:
        """The time the plan ends (the state's time when idle; inf when cruising)."""
        if not self.plan:
            return self.t if self.velocity == 0.0 else math.inf
        end_v = self.velocity + sum(d * a for d, a in self.plan)
        if abs(end_v) > 1e-9 and self.end_position is None:
            return math.inf
        return self.t + sum(d for d, _ in self.plan)

    # -- commands
    def command_velocity(self, t: float, v_cmd: float, accel: float) -> float | None:
        """From ``t`` ramp toward ``v_cmd`` at ``accel`` and hold it; the limit-hit time if the
        advance to ``t`` stopped the axis."""
        hit = self.advance(t)
        self.end_position = None
        self.cruise = float(v_cmd)
        dv = v_cmd - self.velocity
        self.plan = [] if dv == 0 or accel <= 0 else [(abs(dv) / accel, math.copysign(accel, dv))]
        if accel <= 0:
            self.velocity = v_cmd
        return hit

    def halt(self, t: float, accel: float) -> float | None:
        return self.command_velocity(t, 0.0, accel)

    def command_position(self, t: float, target: float, speed: float, accel: float) -> float | None:
        """From ``t`` move to ``target`` and stop there: trapezoid bounded by ``speed`` and
        ``accel`` from the current velocity (reversing first if it points away)."""
        hit = self.advance(t)
        self.cruise = None
        self.plan = plan_move(self.position, self.velocity, target, speed, accel)
        self.end_position = float(target) if self.plan else None
        if not self.plan:
            self.position, self.velocity = float(target), 0.0
        return hit


def plan_move(
    p: float, v: float, target: float, speed: float, accel: float
) -> list[tuple[float, float]]:
    """The ``(duration, accel)`` segments that bring ``(p, v)`` to rest at ``target``."""
    speed = abs(speed)
    if accel <= 0 or speed <= 0:
        return []
    segs: list[tuple[float, float]] = []
    d = target - p
    if d == 0 and v == 0:
        return []
    s = math.copysign(1.0, d if d != 0 else -v)
    vs = v * s  # velocity toward the target
    stop = vs * vs / (2 * accel) if vs > 0 else 0.0
    if vs < 0 or stop > abs(d) + 1e-12:
        # brake to rest first, then move from where it stopped
        t_stop = abs(v) / accel
        segs.append((t_stop, -math.copysign(accel, v)))
        p_stop = p + v * t_stop / 2.0
        return segs + plan_move(p_stop, 0.0, target, speed, accel)
    D = abs(d)
    vp = math.sqrt(accel * D + vs * vs / 2.0)
    if vp <= speed:
        if vp > vs:
            segs.append(((vp - vs) / accel, s * accel))
        segs.append((vp / accel, -s * accel))
        return [x for x in segs if x[0] > 0]
    if vs < speed:
        segs.append(((speed - vs) / accel, s * accel))
    elif vs > speed:
        segs.append(((vs - speed) / accel, -s * accel))
    ramp = abs(speed * speed - vs * vs) / (2 * accel)
    cruise = D - ramp - speed * speed / (2 * accel)
    if cruise > 0:
        segs.append((cruise / speed, 0.0))
    segs.append((speed / accel, -s * accel))
    return [x for x in segs if x[0] > 0]
