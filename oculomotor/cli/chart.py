"""``oculomotor chart``: draw the eye statechart, or the head statechart, as Mermaid, Graphviz
dot or SVG."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from oculomotor.cli.common import Command, add_json_option, path_arg
from oculomotor.errors import ConfigError

# what an --out file of each format is called
SUFFIXES = {"mermaid": (".mmd", ".mermaid", ".md"), "dot": (".dot", ".gv"), "svg": (".svg",)}


def add_arguments(ch: argparse.ArgumentParser) -> None:
    ch.add_argument("--format", choices=("mermaid", "dot", "svg"), default="mermaid")
    ch.add_argument(
        "--head", action="store_true", help="the head chart: two eyes and the coordination"
    )
    ch.add_argument("--out", type=path_arg, default=None, help="write to FILE (default: stdout)")
    add_json_option(ch, "print one JSON object: the format, the chart's text (SVG as text)")


def cmd_chart(args: argparse.Namespace) -> int:
    """The eye statechart, or with ``--head`` the head statechart (both eyes in parallel with
    the coordination region), drawn from the chart class itself (python-statemachine's
    diagram renderers): Mermaid text, Graphviz dot text, or SVG (which needs Graphviz's
    ``dot``)."""
    from oculomotor.outputs import Output, check_outputs

    check_outputs([Output("--out", args.out, SUFFIXES[args.format])])
    from oculomotor.automaton.chart import EyeChart, head_chart

    chart: type = head_chart(("left", "right")) if args.head else EyeChart
    text: str | bytes
    if args.format == "mermaid":
        from statemachine.contrib.diagram import MermaidGraphMachine

        text = MermaidGraphMachine(chart).get_mermaid()
    else:
        from statemachine.contrib.diagram import DotGraphMachine

        graph = DotGraphMachine(chart).get_graph()
        if args.format == "dot":
            text = graph.to_string()
        else:
            try:
                text = graph.create_svg()
            except (FileNotFoundError, OSError, AssertionError) as exc:
                raise ConfigError(
                    "--format svg needs Graphviz's dot program on PATH (e.g. apt install "
                    f"graphviz); --format dot or mermaid need nothing more ({exc})",
                    key="--format",
                ) from None
    data = text if isinstance(text, bytes) else text.encode()
    if args.json:
        chart_text = None if args.out is not None else data.decode()
        print(json.dumps({"format": args.format, "head": args.head, "chart": chart_text,
                          "out": None if args.out is None else str(args.out)}))  # fmt: skip
    if args.out is None:
        if args.json:
            return 0
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
        return 0
    out = Path(args.out)
    partial = out.with_name(out.name + ".partial")
    partial.write_bytes(data)
    partial.replace(out)
    print(f"chart written to {out}", file=sys.stderr)
    return 0


COMMAND = Command(
    "chart", "draw the eye or head statechart (mermaid, dot or svg)", add_arguments, cmd_chart
)
