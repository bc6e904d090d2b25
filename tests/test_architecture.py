"""The package's dependency rules, read from the source: one-way imports, private names, sizes.

Every import counts, including imports inside functions; only ``if TYPE_CHECKING:`` blocks are
left out (they never run).
"""

from __future__ import annotations

import ast
from pathlib import Path

import sensorframes

ROOT = Path(sensorframes.__file__).resolve().parent
CORE = [
    "__init__", "_arrays", "_angles", "_euler_kernels", "_quaternion_kernels", "frames", "euler", "quaternion",
    "rotation", "conversion", "ecompass", "filters", "conventions.__init__", "conventions.android",
    "conventions.windows", "conventions.scipy",
]


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        out[".".join(parts)] = path
    return out


def _package_of(name: str) -> list[str]:
    """Package parts of module ``name`` (``conventions.android`` -> ['conventions'], ``conventions.__init__`` too)."""
    parts = name.split(".")
    return parts[:-1]


def _runtime_nodes(tree: ast.AST):
    """Every node except those under ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            stack.extend(node.orelse)
            continue
        yield node
        stack.extend(ast.iter_child_nodes(node))


def _imports(name: str, path: Path, modules: dict[str, Path]):
    """(target module, imported names) for each import of the package's own modules in ``name``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "sensorframes" or alias.name.startswith("sensorframes."):
                    target = alias.name.removeprefix("sensorframes").lstrip(".") or "__init__"
                    yield _as_module(target, modules), []
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(name)[: len(_package_of(name)) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.split(".")[0] == "sensorframes":
                mod = node.module.removeprefix("sensorframes").lstrip(".")
            else:
                continue
            names = [a.name for a in node.names]
            subs = [n for n in names if _as_module(f"{mod}.{n}" if mod else n, modules)]
            for n in subs:  # ``from . import x`` of a submodule depends on x, not on the package
                yield _as_module(f"{mod}.{n}" if mod else n, modules), []
            rest = [n for n in names if n not in subs]
            if rest:
                yield _as_module(mod or "__init__", modules), rest


def _as_module(dotted: str, modules: dict[str, Path]) -> str | None:
    if dotted in modules:
        return dotted
    if f"{dotted}.__init__" in modules:
        return f"{dotted}.__init__"
    return None


def _graph():
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        graph[name] = [(t, names) for t, names in _imports(name, path, modules) if t is not None]
    return graph


def test_no_import_cycles():
    graph = {k: {t for t, _ in v} for k, v in _graph().items()}
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                raise AssertionError("import cycle: " + " -> ".join(trail + [node, nxt]))
            if nxt not in state:
                visit(nxt, trail + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_the_frame_table_depends_on_the_operations_not_the_reverse():
    graph = {k: {t for t, _ in v} for k, v in _graph().items()}
    assert {"euler", "ecompass"} <= graph["frames"]
    for name in ("euler", "_euler_kernels", "ecompass", "filters", "quaternion", "_angles", "_arrays"):
        assert "frames" not in graph[name], name


def test_private_names_come_only_from_private_modules():
    for name, edges in _graph().items():
        for target, names in edges:
            private = [n for n in names if n.startswith("_")]
            if private:
                assert target.split(".")[-1].startswith("_"), f"{name} imports {private} from {target}"


def test_module_and_function_sizes():
    modules = _modules()
    for name in CORE:
        source = modules[name].read_text(encoding="utf-8")
        assert source.count("\n") <= 500, f"{name}: {source.count(chr(10))} lines"
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                assert length <= 100, f"{name}.{node.name}: {length} lines"
