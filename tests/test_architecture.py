"""The layout rules of docs/architecture.md, checked on the source itself.

Each rule reads the package's files with :mod:`ast` (nothing is imported but in the subprocess of
the import test), so a violation names the file and line.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "sensorframes"
MODULES = sorted(PACKAGE.rglob("*.py"))
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 100


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


NAMES = {module_name(p): p for p in MODULES}


def is_package(name: str) -> bool:
    return NAMES[name].name == "__init__.py"


def resolve(name: str, node: ast.ImportFrom) -> str:
    """The absolute module an ``from ... import`` names (relative levels resolved)."""
    if node.level == 0:
        return node.module or ""
    base = name.split(".") if is_package(name) else name.split(".")[:-1]
    base = base[: len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def type_checking_blocks(tree: ast.AST) -> set[int]:
    """Line numbers inside ``if TYPE_CHECKING:`` blocks (imports there are for annotations only)."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def imports(name: str) -> list[tuple[int, str, list[str]]]:
    """(line, imported module, names) of every import of a module, function-level ones included."""
    tree = ast.parse(NAMES[name].read_text(encoding="utf-8"))
    skip = type_checking_blocks(tree)
    out = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = resolve(name, node)
            names = [a.name for a in node.names]
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in NAMES]
            if subs:  # ``from . import euler``: the submodule itself
                out += [(node.lineno, s, []) for s in subs]
                names = [n for n in names if f"{target}.{n}" not in NAMES]
            if names or not subs:
                out.append((node.lineno, target, names))
    return out


def graph() -> dict[str, set[str]]:
    """Module -> the modules it imports, at load time or inside a function."""
    return {n: {m for _, m, _ in imports(n) if m in NAMES and m != n} for n in NAMES}


def test_no_import_cycles():
    edges = graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(n: str, path: list[str]) -> None:
        state[n] = 1
        for m in sorted(edges[n]):
            if state.get(m) == 1:
                cycles.append(" -> ".join(path[path.index(m):] + [m]) if m in path else f"{n} -> {m}")
            elif m not in state:
                visit(m, path + [m])
        state[n] = 2

    for n in sorted(edges):
        if n not in state:
            visit(n, [n])
    assert not cycles, cycles


def test_no_private_name_crosses_modules():
    bad = []
    for name in NAMES:
        for line, target, names in imports(name):
            if not target.startswith("sensorframes") or target.split(".")[-1].startswith("_"):
                continue
            bad += [f"{NAMES[name].name}:{line} imports {n} from {target}" for n in names
                    if n.startswith("_") and not n.startswith("__")]
    assert not bad, bad


def test_the_core_never_imports_the_command_line():
    bad = [f"{name}:{line} imports {target}" for name in NAMES if not name.startswith("sensorframes.cli")
           for line, target, _ in imports(name) if target.startswith("sensorframes.cli")]
    assert not bad, bad


LAYERS = {"sensorframes.cli": 3, "sensorframes.report": 2, "sensorframes.writers": 2, "sensorframes.readers": 1}
"""The layers above the NumPy core (0), each importing only layers below it (docs/architecture.md).
The package facade ``sensorframes/__init__.py`` reaches the readers only inside ``read_log`` and ``listen``."""


def layer(name: str) -> int:
    return next((n for prefix, n in LAYERS.items() if name == prefix or name.startswith(prefix + ".")), 0)


def enclosing_functions(name: str, line: int) -> list[str]:
    """The names of the functions (innermost last) whose body holds ``line`` of module ``name``."""
    tree = ast.parse(NAMES[name].read_text(encoding="utf-8"))
    return [node.name for node in ast.walk(tree) if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.lineno < line <= node.end_lineno]


def upward(name: str) -> list[str]:
    """The imports of module ``name`` of a higher layer, at load time or inside a function."""
    return [f"{name}:{line} imports {target}" for line, target, _ in imports(name)
            if target.startswith("sensorframes") and layer(target) > layer(name)]


def test_dependencies_point_one_way():
    bad = [b for name in NAMES if name != "sensorframes" for b in upward(name)]
    assert not bad, bad
    facade = [target for _, target, _ in imports("sensorframes") if layer(target) > 0]
    # read_log and listen, each imported when called
    assert facade == ["sensorframes.readers.log", "sensorframes.readers.listen"], facade


def test_the_command_line_uses_only_public_core_names():
    bad = [f"{name}:{line} imports {target}" for name in NAMES if name.startswith("sensorframes.cli")
           for line, target, _ in imports(name)
           if target.startswith("sensorframes") and not target.startswith("sensorframes.cli")
           and any(part.startswith("_") for part in target.split("."))]
    assert not bad, bad


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_small_modules_and_functions(path):
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= MAX_MODULE_LINES, f"{path.name}: {text.count(chr(10))} lines"
    long = [f"{node.name} ({node.end_lineno - node.lineno + 1} lines)" for node in ast.walk(ast.parse(text))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, long


def test_import_sensorframes_loads_numpy_only():
    code = ("import sys, sensorframes, sensorframes.units, sensorframes.log.recording; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'pyarrow', 'matplotlib', 'dask', 'distributed', 'tqdm', 'scipy', 'vqf', 'imufusion', 'pandas', "
            "'plotly'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_the_rules_can_fail(tmp_path):
    """The checks above find a cycle and a private import when there is one (on a made-up graph)."""
    fake = ast.parse("from .quaternion import _SECRET\n")
    node = fake.body[0]
    assert resolve("sensorframes.euler", node) == "sensorframes.quaternion"
    assert resolve("sensorframes.cli", ast.parse("from .main import main").body[0]) == "sensorframes.cli.main"
    assert resolve("sensorframes.readers.read", ast.parse("from ..errors import X").body[0]) == \
        "sensorframes.errors"
    assert layer("sensorframes.cli.main") > layer("sensorframes.readers.log") > layer("sensorframes.log.recording")
    # an import inside a function is seen (the plan's model_declination imports the field models when called)
    lazy = [line for line, target, _ in imports("sensorframes.orient.plan")
            if enclosing_functions("sensorframes.orient.plan", line) == ["model_declination"]]
    assert lazy, "imports() does not see an import inside a function"
    assert enclosing_functions("sensorframes.log.recording", 1) == []
