"""``--ptu EYE=emulate[:PROFILE][+KEY=VALUE...]``: which emulated unit, with which line faults.

The hardware run's claims (a run survives lost, garbled and late replies, a replug) are only
measured if the faults can be asked for from the command line the run is started with; each
``+KEY=VALUE`` becomes an ``oculomotor emulate-ptu`` option of the eye's emulator process:
``lost=P``, ``garbled=P``, ``delayed=P`` (each reply lost, garbled, or 1.5 s late with
probability P), ``seed=N`` (the draws repeatable), ``replug-at=S`` (the unit unplugged S
seconds after the emulator starts, plugged back in ``replug-after`` seconds later, 0.5 by
default, as from power-up).
"""

from __future__ import annotations

from oculomotor.errors import ConfigError

EMULATE = "emulate"
_RATES = ("lost", "garbled", "delayed")
KEYS = (*_RATES, "seed", "replug-at", "replug-after")


def is_emulated(url: str) -> bool:
    return url == EMULATE or url.startswith((EMULATE + ":", EMULATE + "+"))


def emulator_args(url: str, eye: str) -> tuple[str, list[str]]:
    """The profile and the extra ``emulate-ptu`` arguments of the spec ``url`` (ConfigError
    naming the eye, the key and what was expected otherwise)."""
    from oculomotor.hw.emu.profile import PROFILES

    head, *options = url.split("+")
    profile = head.partition(":")[2] or "manual"
    if head not in (EMULATE, f"{EMULATE}:{profile}") or profile not in PROFILES:
        raise ConfigError(
            f"eye '{eye}': expected emulate or emulate:PROFILE with a profile in "
            f"{sorted(PROFILES)}, got {url!r}",
            key="--ptu",
        )
    args: list[str] = []
    for opt in options:
        key, eq, value = opt.partition("=")
        if key not in KEYS or not eq:
            raise ConfigError(
                f"eye '{eye}': expected +KEY=VALUE with KEY in {list(KEYS)}, got {opt!r}",
                key="--ptu",
            )
        try:
            number = float(value)
        except ValueError:
            number = -1.0
        ok = (
            0.0 <= number <= 1.0
            if key in _RATES
            else number >= 0 and (key != "seed" or value.isdigit())
        )
        if not ok:
            want = "a probability in [0, 1]" if key in _RATES else "a number >= 0"
            raise ConfigError(f"eye '{eye}': expected {key}= {want}, got {value!r}", key="--ptu")
        if key in _RATES:
            args += ["--fault", f"{key}={value}"]
        else:
            args += [f"--{key}", value]
    return profile, args
