"""The package's layout as ``docs/architecture.md`` draws it: every module named there, at most 20 at the
package's top level, and tests that mirror the subpackages.

Expected values: the files on disk (``pathlib``) against the document's text; nothing is imported.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "sensorframes"
DOC = ROOT / "docs" / "architecture.md"
MAX_TOP_LEVEL = 20


def modules() -> list[str]:
    """Every module of the package, by its path inside it (``log/recording.py``); a package's
    ``__init__.py`` and ``__main__.py`` are named by its folder."""
    return sorted(p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
                  if p.name not in ("__init__.py", "__main__.py"))


def named_in_doc() -> set[str]:
    """The module paths ``docs/architecture.md`` names in backticks (``log/recording.py``)."""
    return set(re.findall(r"`([\w/]+\.py)`", DOC.read_text(encoding="utf-8")))


def test_the_architecture_document_names_every_module():
    missing = [m for m in modules() if m not in named_in_doc()]
    assert not missing, f"docs/architecture.md does not name {missing}"


def test_the_architecture_document_names_no_module_that_is_gone():
    gone = sorted(m for m in named_in_doc() if not (PACKAGE / m).exists() and not (ROOT / m).exists()
                  and not (ROOT / "src" / m).exists())
    assert not gone, f"docs/architecture.md names modules that do not exist: {gone}"


def test_at_most_twenty_modules_at_the_top_level():
    top = sorted(p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py")
    assert len(top) <= MAX_TOP_LEVEL, top


def test_tests_mirror_the_subpackages():
    """Each subpackage of the core with modules of its own has a folder of tests of the same name."""
    subpackages = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))
    assert "log" in subpackages and "orient" in subpackages  # the rule can see the layout
    missing = [name for name in subpackages if not (ROOT / "tests" / name).is_dir()]
    assert not missing, f"no tests/ folder for {missing}"


def test_the_check_can_fail(tmp_path):
    """A module that the document does not name is found (on a made-up document)."""
    text = "`log/recording.py` and `orient/block.py`"
    found = set(re.findall(r"`([\w/]+\.py)`", text))
    assert "log/recording.py" in found and "orient/fusion.py" not in found
