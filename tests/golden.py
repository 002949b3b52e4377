"""Regression traces of the paper scenarios: ``python -m tests.golden`` records them again.

``tests/data/golden/<scenario>.npz`` holds a run's time axis, every trace array of every eye
(``<eye>.<name>``) and its transitions as JSON. ``tests/test_loop.py`` requires a run to equal
them. Record again only when the behaviour changes on purpose, and say why in the commit:
the files were first recorded with the one-eye loop the loop of parts replaced (identical
then), and again when saccades became minimum-time over the whole range (issue 9: plans beyond
``K_nmax``, refused unreachable saccades, catch-up landings, pursuit riding out missing frames,
reacquire taking the target anywhere in the image); the pursuit-only scenarios did not change.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import oculomotor

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "tests" / "data" / "golden"
PAPER = ROOT / "scenarios" / "paper"


def transitions_as_dicts(res: oculomotor.SimResult) -> list[dict]:
    """A run's transitions as the JSON the files keep."""
    return [
        {
            "tick": t.tick,
            "time_s": t.time_s,
            "eye": t.eye,
            "source": t.source,
            "target": t.target,
            "cause": t.cause,
            "numbers": t.numbers,
        }
        for t in res.transitions
    ]


def record(scenario: Path, out: Path) -> None:
    sc = oculomotor.load_scenario(scenario)
    res = oculomotor.simulate(sc, stream=None)
    arrays: dict[str, np.ndarray] = {"t": np.asarray(res.t)}
    for eye, trace in res.eyes.items():
        for name, arr in trace.arrays().items():
            arrays[f"{eye}.{name}"] = np.asarray(arr)
    transitions = transitions_as_dicts(res)
    arrays["transitions_json"] = np.frombuffer(json.dumps(transitions).encode(), dtype=np.uint8)
    np.savez_compressed(out, **arrays)


def main() -> int:
    FOLDER.mkdir(parents=True, exist_ok=True)
    for path in sorted(PAPER.glob("*.toml")):
        record(path, FOLDER / f"{path.stem}.npz")
        print(f"recorded {path.stem}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
