"""Issue 27, class 7: a sweep resumes on the content of everything its runs depend on.

A sweep re-run into the same ``--out`` after its scenario, behaviour or plant file was edited
used to skip every run as done and keep the old results under the new file. Now a run's id
digests the scenario as loaded (after the overrides), so an edited file reruns its runs, and
the table holds this plan's rows only.
"""

from __future__ import annotations

import glob
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from oculomotor import load_scenario
from oculomotor.errors import ConfigError
from oculomotor.research.sweep import Param, _content, plan_sweep, run_spec, run_sweep

ROOT = Path(__file__).resolve().parents[1]
SHORT = (ROOT / "scenarios" / "paper" / "accel-100.toml").read_text()
PLANT = (ROOT / "plants" / "ptu-d46-17.5-lab.toml").read_text()
ACCEL = Param("targets[0].azimuth.acceleration_deg_s2", (60.0, 100.0))


@pytest.fixture
def files(tmp_path):
    """A scenario naming a behaviour and a plant file of its own folder, so each can be
    edited."""
    (tmp_path / "mine.toml").write_text(
        '[behavior]\nname = "mine"\nbase = "paper"\n\n[reacquire]\nframes = 3\nradius_deg = 3.0\n'
    )
    (tmp_path / "plant.toml").write_text(PLANT)
    sc = tmp_path / "s.toml"
    sc.write_text(
        SHORT.replace('behavior = "paper"', 'behavior = "mine.toml"').replace(
            'plant = "ptu-d46-17.5-lab"', 'plant = "plant.toml"'
        )
    )
    return tmp_path


def _sweep(folder: Path):
    plan = plan_sweep(folder / "s.toml", [ACCEL], backend="online")
    return plan, run_sweep(plan, folder / "out.parquet", workers=1, stream=None)


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new))


@pytest.mark.parametrize(
    "edit",
    [
        ("s.toml", "duration_s = 1.45", "duration_s = 1.2"),
        ("mine.toml", "radius_deg = 3.0", "radius_deg = 3.5"),
        ("plant.toml", "fov_h_deg = 50", "fov_h_deg = 52"),
    ],
    ids=["scenario", "behavior", "plant"],
)
def test_an_edited_file_reruns_its_runs(files, edit):
    plan, first = _sweep(files)
    assert first.ran == 2
    again_plan, again = _sweep(files)  # nothing edited: nothing runs
    assert again.ran == 0 and again.skipped == 2
    assert [s.run_id for s in again_plan.runs] == [s.run_id for s in plan.runs]
    name, old, new = edit
    _edit(files / name, old, new)
    edited_plan, edited = _sweep(files)
    assert edited.ran == 2 and edited.skipped == 0, edited.summary()
    assert edited.dropped == 2  # the rows of the files before the edit
    rows = pq.read_table(files / "out.parquet").to_pylist()
    assert [r["run_id"] for r in rows] == [s.run_id for s in edited_plan.runs]
    if name == "s.toml" and "duration" in old:
        assert all(r["sim_time_s"] < 1.3 for r in rows)


@pytest.mark.parametrize(
    "edit",
    [
        ("s.toml", "# Paper Fig. 5", "# edited: Paper Fig. 5"),
        ("s.toml", 'name = "dot"', 'name = "spot"'),  # a target's name is for people only
    ],
    ids=["a comment", "the target's name"],
)
def test_an_edit_no_run_depends_on_reruns_nothing(files, edit):
    _sweep(files)
    _edit(files / edit[0], edit[1], edit[2])
    _, again = _sweep(files)
    assert again.ran == 0 and again.skipped == 2 and again.dropped == 0


def test_a_file_edited_after_planning_is_an_error_row(files):
    plan = plan_sweep(files / "s.toml", [ACCEL], backend="online")
    _edit(files / "mine.toml", "radius_deg = 3.0", "radius_deg = 2.5")
    row = run_spec(plan.runs[0])
    assert row["status"] == "error" and "edited since" in row["error"]


def test_the_content_digest_is_of_records_only():
    """Every shipped scenario's repr is made of values (no object addresses that would
    differ between processes), and two loads digest the same."""
    for path in sorted(glob.glob(str(ROOT / "scenarios" / "**" / "*.toml"), recursive=True)):
        try:
            sc = load_scenario(path)
        except ConfigError:
            continue  # (a scenario that needs hardware, say)
        assert " at 0x" not in repr(sc), path
        assert _content(sc) == _content(load_scenario(path)), path
