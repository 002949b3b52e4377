"""Issue 27, class 9: ``oculomotor check`` refuses exactly what ``oculomotor run`` refuses.

Each case is a scenario file one edit away from a shipped one; ``check`` and ``run`` must agree
on it: both exit 0, or both exit 2 naming the same key. They agree because they share one
path: the scenario's own checks (``check_eye_names`` among them) and
:func:`oculomotor.sim.run.preflight`, which a run calls before building its laws.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from oculomotor.cli import main

ROOT = Path(__file__).resolve().parents[1]
ONE = (ROOT / "scenarios" / "paper" / "sinusoid-0.10hz.toml").read_text()
TWO = (ROOT / "scenarios" / "head" / "search-human.toml").read_text()
EYE = '[[head.eyes]]\nname = "left"\nstart = "on_target"\n'


def _one(eyes: str = EYE, target: str = "range_m = 2.0") -> str:
    text = ONE.replace("duration_s = 8.0", "duration_s = 0.3")
    return text.replace('[[head.eyes]]\nname = "left"\nstart = "on_target"\n', eyes).replace(
        "range_m = 2.0", target
    )


def _eyes(*names: str, y: float = 0.05) -> str:
    return "".join(
        f'[[head.eyes]]\nname = "{n}"\nposition_m = [0.0, {y * (1 - 2 * i)}, 0.0]\n'
        'start = "on_target"\n\n'
        for i, n in enumerate(names)
    )


NEAR = '[behavior]\nname = "near"\nbase = "paper-human"\n\n[scan]\npolicy = "human"\n'

# name: (scenario text, extra files, the key both name, or None: both accept)
CASES = {
    "an eye named head": (_one(_eyes("head")), {}, "head.eyes"),
    "eyes a-b and a_b": (_one(_eyes("a-b", "a_b")), {}, "head.eyes"),
    "an eye named coordination": (_one(_eyes("left", "coordination")), {}, "head.eyes"),
    "eyes 1 and eye_1": (_one(_eyes("1", "eye_1")), {}, "head.eyes"),
    "the range exactly at the 1 cm clearance": (
        _one(_eyes("left"), "range_m = 0.06\nradius_m = 0.005"),
        {},
        None,
    ),
    "two eyes at the clearance": (
        _one(_eyes("left", "right"), "range_m = 0.06\nradius_m = 0.005"),
        {},
        None,
    ),
    "the range under the clearance": (
        _one(_eyes("left"), "range_m = 0.0599\nradius_m = 0.005"),
        {},
        "targets[0].range_m",
    ),
    "a fixation distance inside the head": (
        TWO.replace('behavior = "paper-human"', 'behavior = "near.toml"').replace(
            "duration_s = 60.0", "duration_s = 0.3"
        ),
        {"near.toml": NEAR + "distance_m = 0.05\n"},
        "scan.distance_m",
    ),
    "a fixation distance beyond the eyes": (
        TWO.split("[expect]")[0]  # no expectations: a run that goes is exit 0
        .replace('behavior = "paper-human"', 'behavior = "near.toml"')
        .replace("duration_s = 60.0", "duration_s = 0.3"),
        {"near.toml": NEAR + "distance_m = 0.5\n"},
        None,
    ),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_check_and_run_agree(case, tmp_path, capsys):
    text, files, key = CASES[case]
    for name, body in files.items():
        (tmp_path / name).write_text(body)
    path = tmp_path / "s.toml"
    path.write_text(text)
    checked = main(["check", str(path)])
    check_err = capsys.readouterr().err
    ran = main(["run", str(path)])
    run_err = capsys.readouterr().err
    if key is None:
        assert (checked, ran) == (0, 0), (check_err, run_err)
        return
    assert (checked, ran) == (2, 2), (check_err, run_err)
    assert f"'{key}'" in check_err and f"'{key}'" in run_err, (check_err, run_err)
    # the run refuses it before building any law (the refusal comes from the same checks)
    assert "Traceback" not in check_err + run_err


def test_a_run_refuses_before_building_its_laws(tmp_path, capsys):
    """The preflight comes before the laws: a refused scenario leaves an empty cache."""
    (tmp_path / "near.toml").write_text(NEAR + "distance_m = 0.05\n")
    path = tmp_path / "s.toml"
    path.write_text(TWO.replace('behavior = "paper-human"', 'behavior = "near.toml"'))
    cache = tmp_path / "cache"
    cache.mkdir()
    assert main(["run", str(path), "--cache", str(cache)]) == 2
    assert "scan.distance_m" in capsys.readouterr().err
    assert not any(p.suffix == ".npz" for p in cache.rglob("*"))
