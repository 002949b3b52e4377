"""The two behaviour studies (``oculomotor study``), on small grids: each gives its table,
its PNG and its Parquet rows, and the figures follow the physics they claim to measure."""

from __future__ import annotations

import pyarrow.parquet as pq

from oculomotor.research.studies import (
    POLICIES,
    acceleration_study,
    random_directions,
    run_duration_s,
    search_study,
)


def test_random_directions_are_reproducible_and_in_range():
    a = random_directions(12)
    assert a == random_directions(12)
    assert all(-150.0 <= x <= 150.0 for x in a) and len(set(a)) == 12


def test_the_accelerating_target_stays_inside_the_unit_range():
    # start -140 deg; travel v^2 / 2a (capped at 260 deg) must end inside +158.9 deg
    for a in (5.0, 20.0, 60.0, 400.0):
        d = run_duration_s(a) - 0.2
        assert -140.0 + 0.5 * a * d * d <= 120.0 + 0.1  # 260 deg of travel at most
        assert a * d <= 100.0 + 0.05  # never faster than 100 deg/s


def test_acceleration_study_on_a_small_grid(tmp_path):
    res = acceleration_study(
        tmp_path,
        accelerations=(40, 90, 250, 400),
        v_max=(10.0, 2000.0),
        unit_accel_steps_s2=(2000, 5833),
        workers=2,
        stream=None,
    )
    assert res.figure.stat().st_size > 10_000 and res.parquet.exists()
    assert pq.read_table(res.parquet).num_rows == 4 * 2 * 2
    rows = {(r["v_max_deg_s2"], r["unit_accel_deg_s2"]): r for r in res.table}
    # a v_max the unit cannot hold: no laws, no answer, not a crashed study
    assert rows[(2000.0, 102.9)]["laws"] == "cannot be built"
    assert rows[(2000.0, 102.9)]["not_lost_max_deg_s2"] is None
    slow, fast = rows[(10.0, 102.9)], rows[(10.0, 300.0)]
    # pursuit alone holds the slow acceleration; saccades add reach; a faster unit more
    assert slow["pursuit_alone_max_deg_s2"] == 40
    assert slow["not_lost_max_deg_s2"] >= slow["pursuit_alone_max_deg_s2"]
    assert fast["not_lost_max_deg_s2"] > slow["not_lost_max_deg_s2"]
    assert "largest tracked" in res.markdown


def test_search_study_on_two_directions(tmp_path):
    # the command's default backend, "auto" (the belief figures' run once refused it)
    res = search_study(
        tmp_path, directions=2, duration_s=8.0, workers=2, backend="auto", stream=None
    )
    want = [("paper", p.removeprefix("paper-")) for p in POLICIES]
    want += [("chameleon", p) for p in ("chameleon", "human", "owl", "belief")]
    assert [(r["head"], r["policy"]) for r in res.table] == want
    by = {(r["head"], r["policy"]): r for r in res.table}
    for r in res.table:
        assert r["runs"] == 2
        if r["policy"] != "human":  # conjugate eyes see a narrow field (11 of 48 found)
            assert r["found"] >= 1 and r["latency_median_s"] is not None
    # the owl's eyes look the same way, the chameleon's apart
    assert by["paper", "owl"]["overlap_scan"] > by["paper", "chameleon"]["overlap_scan"]
    assert by["paper", "owl"]["scan_correlation"] > 0.9
    assert res.figure.stat().st_size > 10_000
    assert (tmp_path / "search.md").read_text().startswith("| head | policy")
    # the belief itself over time, as a figure and a rerun recording, for each head
    for head in ("paper", "chameleon"):
        assert (tmp_path / f"belief-{head}.png").stat().st_size > 10_000
        assert (tmp_path / f"belief-{head}.rrd").stat().st_size > 10_000
    assert [p.name for p in res.parquets] == ["search-paper.parquet", "search-chameleon.parquet"]
