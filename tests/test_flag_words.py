"""The core speaks in parameters: no string literal outside ``cli/`` and ``report/`` names a command-line flag.

The core's messages name a parameter (``accel_sign``) through ``sensorframes.log.settle.spell``; the command
line renders it as its flag, Python as its keyword. Expected values: every string constant of every core
module, docstrings and f-string parts included, read with ``ast`` (not the package's own code).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "sensorframes"
INTERFACES = ("cli", "report")
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9]*(?:-[a-z0-9]+)*")
CORE = sorted(p for p in PACKAGE.rglob("*.py") if p.relative_to(PACKAGE).parts[0] not in INTERFACES)


def flag_words(path: Path) -> list[tuple[int, str]]:
    """(line, flag) of every flag spelled in a string constant of the module at ``path``."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            found += [(node.lineno, m) for m in FLAG.findall(node.value)]
    return found


def test_the_scan_sees_the_core_and_finds_a_flag_where_one_is():
    assert len(CORE) > 40 and not any("cli" in p.parts for p in CORE)
    assert FLAG.findall('x = "give --accel-sign gravity"') == ["--accel-sign"]
    assert FLAG.findall("a range 1--2, a rule ----------") == []


@pytest.mark.parametrize("path", CORE, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_core_string_names_a_flag(path):
    assert flag_words(path) == []
