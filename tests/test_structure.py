"""The shape of pdlib itself: its import graph, its function-level imports, its module sizes.

Read from the source with :mod:`ast` (nothing is imported), so a violation names the file and line.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pdlib"

#: The floors of pdlib, from the ground up. A module may import from its own floor or below,
#: never above, and the graph has no circle.
LAYERS = [
    ["_validate"],
    ["model"],
    ["analytic", "lambertw"],
    ["steps"],
    ["integrators", "stability", "settling"],
    ["bvp", "keyframes", "tracking", "arm", "engines", "protocol"],
    ["figures", "checks", "exercises"],
    ["__init__"],
]
FLOOR = {name: level for level, names in enumerate(LAYERS) for name in names}

#: Command-line entry points, which may import lazily to start fast.
ENTRY_POINTS = {"pdlib.exercises.__main__"}

MAX_LINES = 600


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _floor(module: str) -> int:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else "__init__"
    return FLOOR[top]


def _resolve(
    module: str, path: Path, node: ast.ImportFrom | ast.Import
) -> list[tuple[str, list[str]]]:
    """The pdlib modules an import statement reads, each with the names it takes from it."""
    out = []
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name == "pdlib" or alias.name.startswith("pdlib."):
                out.append((alias.name, []))
        return out
    if node.level:
        package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
        base = package[: len(package) - (node.level - 1)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    if not (target == "pdlib" or target.startswith("pdlib.")):
        return out
    names = []
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        if sub in MODULES:
            out.append((sub, []))  # `from . import model` reads the module model
        else:
            names.append(alias.name)
    if names:
        out.append((target, names))
    return out


def _imports():
    """(importer, imported, names, line, in_function) for every pdlib-internal import."""
    found = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        functions = [
            n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
        ]
        inside = {
            id(n)
            for f in functions
            for n in ast.walk(f)
            if isinstance(n, (ast.Import, ast.ImportFrom))
        }
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target, names in _resolve(module, path, node):
                    found.append((module, target, names, node.lineno, id(node) in inside))
    return found


IMPORTS = _imports()


def test_every_module_named_here_exists():
    """The floors and the entry points name only modules of pdlib (no stale name lingers)."""
    tops = {m.split(".")[1] if "." in m else "__init__" for m in MODULES}
    assert set(FLOOR) == tops, f"floors without a module: {sorted(set(FLOOR) - tops)}; " \
        f"modules without a floor: {sorted(tops - set(FLOOR))}"
    assert ENTRY_POINTS <= set(MODULES), sorted(ENTRY_POINTS - set(MODULES))


def test_every_module_has_a_floor():
    for module in MODULES:
        assert _floor(module) >= 0, module


def test_no_upward_import():
    upward = [f"{a} (line {line}) imports {b}, a higher floor"
              for a, b, _, line, _ in IMPORTS
              if b in MODULES and _floor(b) > _floor(a)]
    assert not upward, "\n".join(upward)


def test_import_graph_has_no_circle():
    graph = {m: set() for m in MODULES}
    for a, b, _, _, _ in IMPORTS:
        if b in MODULES and a != b:
            graph[a].add(b)
    # a package's __init__ importing its own submodules is how a package shows its face
    for a in list(graph):
        if MODULES[a].name == "__init__.py":
            graph[a] = {b for b in graph[a] if not b.startswith(a + ".")}
    state, circles = {}, []

    def visit(node, stack):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                circles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not circles, "\n".join(circles)


def test_no_function_level_import_between_pdlib_modules():
    late = [f"{a} (line {line}) imports {b} inside a function"
            for a, b, _, line, in_function in IMPORTS if in_function and a not in ENTRY_POINTS]
    assert not late, "\n".join(late)


def test_no_private_name_crosses_a_module():
    crossing = [f"{a} (line {line}) takes {', '.join(n for n in names if n.startswith('_'))}"
                f" from {b}"
                for a, b, names, line, _ in IMPORTS
                if b != a and not b.startswith(a + ".") and any(n.startswith("_") for n in names)]
    assert not crossing, "\n".join(crossing)


def test_no_private_attribute_of_another_module():
    """``module._name`` on an imported pdlib module is a private name crossing too."""
    crossing = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target, names in _resolve(module, path, node):
                    if not names and target in MODULES:
                        for alias in node.names:
                            local = alias.asname or alias.name.split(".")[-1]
                            if target.endswith("." + alias.name) or target == alias.name:
                                aliases[local] = target
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")
                    and f"{aliases[node.value.id]}.{node.attr}" not in MODULES):
                crossing.append(f"{module} (line {node.lineno}) uses {node.value.id}.{node.attr}")
    assert not crossing, "\n".join(crossing)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_is_small_enough_to_read(module):
    lines = MODULES[module].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{module} has {lines} lines (at most {MAX_LINES})"
