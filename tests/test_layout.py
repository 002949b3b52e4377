"""Layout (issue 21, item 10): no function or method under oculomotor/ longer than 60 lines and
no class longer than 300, unless a ``# long: <reason>`` comment says why - on the line before
its ``def``/``class`` (or before its first decorator) or on the ``def``/``class`` line itself.

A definition's length runs from its first decorator (or its ``def``/``class`` line) to its last
line, docstring and comments included: what a reader has to hold in view.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_FUNCTION_LINES = 60
MAX_CLASS_LINES = 300
_LONG = re.compile(r"#\s*long:\s*\S")

def _has_reason(lines: list[str], node: ast.AST, first: int) -> bool:
    """Whether a ``# long:`` comment stands on the definition's line or the line before it
    or before its first decorator (1-based ``first``)."""
    candidates = {first - 1, node.lineno - 1, node.lineno}  # type: ignore[attr-defined]
    return any(1 <= n <= len(lines) and _LONG.search(lines[n - 1]) for n in candidates)


def long_definitions(source: str, rel: str) -> list[tuple[str, int, int, int]]:
    """Every function, method or class of ``source`` over its limit and without a reason:
    ``(rel:qualified name, line, length, limit)``."""
    lines = source.splitlines()
    out: list[tuple[str, int, int, int]] = []

    def walk(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                name = f"{prefix}{child.name}"
                first = min([child.lineno] + [d.lineno for d in child.decorator_list])
                length = (child.end_lineno or child.lineno) - first + 1
                limit = MAX_CLASS_LINES if isinstance(child, ast.ClassDef) else MAX_FUNCTION_LINES
                if length > limit and not _has_reason(lines, child, first):
                    out.append((f"{rel}:{name}", child.lineno, length, limit))
                walk(child, f"{name}.")
            else:
                walk(child, prefix)

    walk(ast.parse(source), "")
    return out


def _all_offenders() -> list[tuple[str, int, int, int]]:
    found = []
    for path in sorted((ROOT / "oculomotor").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        found += long_definitions(path.read_text(encoding="utf-8"), rel)
    return found


def test_no_long_functions_or_classes_without_a_reason():
    found = _all_offenders()
    bad = [
        f"{key.split(':')[0]}:{line}: {key.split(':')[1]} is {length} lines (limit {limit}); "
        "split it, or say why on the line before it with '# long: <reason>'"
        for key, line, length, limit in found
    ]
    assert not bad, "\n".join(bad)


def _function(n_lines: int, before: str = "", on_def: str = "") -> str:
    body = "".join(f"    x{i} = {i}\n" for i in range(n_lines - 1))
    return f"{before}def f():{on_def}\n{body}"


def test_the_check_counts_lines_and_honours_a_reason():
    assert long_definitions(_function(60), "m.py") == []
    assert long_definitions(_function(61), "m.py") == [("m.py:f", 1, 61, 60)]
    assert long_definitions(_function(61, before="# long: a table, read as one\n"), "m.py") == []
    assert long_definitions(_function(61, on_def="  # long: a table"), "m.py") == []
    assert long_definitions(_function(61, before="# long:\n"), "m.py") != []  # no reason given
    assert long_definitions(_function(61, before="# longer\n"), "m.py") != []
    decorated = "@staticmethod\n" + _function(60)  # the decorator counts: 61 lines
    assert long_definitions(decorated, "m.py") == [("m.py:f", 2, 61, 60)]
    method = "class C:\n" + "".join("    " + line + "\n" for line in _function(61).splitlines())
    assert [key for key, *_ in long_definitions(method, "m.py")] == ["m.py:C.f"]


def test_imports_point_down_the_layers():
    """The layered import contract of pyproject.toml (``[tool.importlinter]``): a module imports
    only from layers below its own (import-linter reads every import, in functions too)."""
    # in a fresh interpreter: import-linter reconfigures logging, which would hide the
    # warnings later tests of this session look for
    code = (
        "from importlinter.cli import lint_imports; "
        f"raise SystemExit(lint_imports(config_filename={str(ROOT / 'pyproject.toml')!r}, "
        "no_cache=True, no_logo=True))"
    )
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
