"""The command and the sans-IO modules import lightly, and the global options work anywhere.

``oculomotor --help`` (and a command's ``--help``) and ``import oculomotor.hw.d46`` must load
none of CasADi, numba, OpenCV or HiGHS: each is checked in a fresh interpreter, by reading its
``sys.modules``. The lazy package ``__init__``s are held to their ``TYPE_CHECKING`` imports,
so the names a type checker sees are the names the package serves.
"""

from __future__ import annotations

import ast
import importlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import oculomotor
from oculomotor.cli import main

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("casadi", "numba", "cv2", "highspy")
LAZY_PACKAGES = (
    "oculomotor",
    "oculomotor.hw",
    "oculomotor.research",
    "oculomotor.scenario",
    "oculomotor.vision",
)


def _heavy_after(code: str) -> list[str]:
    """The heavy modules in ``sys.modules`` after ``code`` runs in a fresh interpreter."""
    report = f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    probe = f"{code}\nimport json, sys\n{report}"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_sans_io_protocol_imports_no_heavy_library():
    assert _heavy_after("import oculomotor.hw.d46") == []


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["hw", "--help"]])
def test_help_imports_no_heavy_library(argv):
    code = (
        "import contextlib, io\n"
        "from oculomotor.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    try:\n        main({argv!r})\n    except SystemExit:\n        pass"
    )
    assert _heavy_after(code) == []


def test_version_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"oculomotor {oculomotor.__version__}"
    assert re.fullmatch(r"\d+\.\d+\.\d+", oculomotor.__version__)


@pytest.mark.parametrize(
    "argv",
    [
        ["check", "PLANT", "--verbose"],
        ["check", "PLANT", "--debug"],
        ["check", "-v", "PLANT"],
        ["--debug", "check", "PLANT"],
        ["--verbose", "check", "PLANT", "--debug"],
    ],
)
def test_global_options_go_before_or_after_the_command(argv, capsys):
    plant = str(ROOT / "plants" / "ptu-d46-17.5.toml")
    assert main([plant if a == "PLANT" else a for a in argv]) == 0
    assert capsys.readouterr().out.startswith(f"ok: {plant}")


def test_a_global_option_before_the_command_is_kept_by_it():
    """argparse copies a subcommand's namespace over the main one: the subcommand's copy of an
    option must not reset the value given before the command."""
    from oculomotor.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["--debug", "check", "x"]).debug is True
    assert parser.parse_args(["check", "x", "--verbose"]).verbose is True
    plain = parser.parse_args(["check", "x"])
    assert plain.debug is False and plain.verbose is False


def _type_checking_imports(package: str) -> dict[str, str]:
    """``name -> module`` of the imports under ``if TYPE_CHECKING:`` in ``package``'s
    ``__init__``."""
    path = Path(importlib.import_module(package).__file__ or "")
    names: dict[str, str] = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom) and imp.module, ast.unparse(imp)
                names |= {a.name: imp.module for a in imp.names}
    return names


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_lazy_names_are_the_type_checked_ones(package):
    pkg = importlib.import_module(package)
    declared = _type_checking_imports(package)
    assert sorted(declared) == sorted(pkg.__all__)
    for name, module in declared.items():
        assert getattr(pkg, name) is getattr(importlib.import_module(module), name), name
    assert set(pkg.__all__) <= set(dir(pkg))
    with pytest.raises(AttributeError, match="no_such_name"):
        pkg.no_such_name  # noqa: B018
