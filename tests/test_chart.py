"""``oculomotor chart``: the eye statechart drawn from the chart class itself — every mode and
every transition of ``EyeChart.guard_table()`` appears, in Mermaid and in dot; SVG needs
Graphviz's ``dot`` and says so when it is missing."""

from __future__ import annotations

import shutil

import pydot
import pytest

from oculomotor.automaton.chart import EyeChart
from oculomotor.cli import main

# pydot's dot parser (used here only to read the output back) warns about pyparsing names
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _edges() -> set[tuple[str, str, str]]:
    table = EyeChart.guard_table()
    return {(src.label, dst.label, ev.value) for src, row in table.items() for ev, dst in row}


def test_mermaid_has_every_transition(capsys):
    assert main(["chart"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("stateDiagram-v2")
    for src, dst, ev in _edges():
        label = ev.replace("_", " ").capitalize()
        assert f"{src} --> {dst} : {label}" in text, (src, dst, ev)


def test_dot_parses_with_every_state_and_transition(tmp_path, capsys):
    out = tmp_path / "eye.dot"
    assert main(["chart", "--format", "dot", "--out", str(out)]) == 0
    (graph,) = pydot.graph_from_dot_data(out.read_text())
    edges = {(e.get_source().strip('"'), e.get_destination().strip('"')) for e in graph.get_edges()}
    assert {(s, d) for s, d, _ in _edges()} <= edges
    assert not list(tmp_path.glob("*.partial"))


@pytest.mark.skipif(shutil.which("dot") is not None, reason="Graphviz is installed")
def test_svg_without_graphviz_is_a_clear_error(tmp_path, capsys):
    assert main(["chart", "--format", "svg", "--out", str(tmp_path / "eye.svg")]) == 2
    err = capsys.readouterr().err
    assert "key '--format'" in err and "Graphviz" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_an_out_folder_that_does_not_exist_is_refused(tmp_path, capsys):
    assert main(["chart", "--out", str(tmp_path / "no" / "eye.mmd")]) == 2
    assert "key '--out'" in capsys.readouterr().err


def test_head_chart_has_both_eyes_and_the_coordination(capsys):
    assert main(["chart", "--head"]) == 0
    text = capsys.readouterr().out
    for eye in ("left", "right"):
        for table_row in EyeChart.guard_table().values():
            for ev, target in table_row:
                assert (
                    f"--> {eye}_{target.label} : {eye.capitalize()} {ev.value.replace('_', ' ')}"
                    in text
                )
    assert "independent --> synchronous : Both tracking" in text
    assert "synchronous --> independent : Both lost" in text
    assert text.count("\n    --") + text.count("\n        --") >= 2  # parallel regions


def test_head_chart_refuses_eye_names_that_collide():
    from oculomotor.automaton.chart import head_chart
    from oculomotor.errors import ConfigError

    with pytest.raises(ConfigError, match=r"head\.eyes"):
        head_chart(("a-b", "a_b"))
    with pytest.raises(ConfigError, match="coordination"):
        head_chart(("coordination", "right"))
