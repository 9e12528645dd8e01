"""The packages' import graph has no circles (tier: unit).

Read statically from the ast of every module of renderer/ and reference/: each `import` and `from ... import`,
wherever it stands (module level or inside a function, where the project defers its heavy imports), is an edge
from the importing module to the module it names. A `from package import name` whose name is a submodule is an
edge to the submodule. Modules are placed on floors (docs/architecture.md): a module imports only from floors
below its own, so a circle means a shared piece has to move down.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("renderer", "reference")


def module_files() -> dict[str, Path]:
    """Module name -> file, for every module of the project's packages."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def _is_package(name: str, modules: dict[str, Path]) -> bool:
    return modules[name].name == "__init__.py"


def imports_of(name: str, modules: dict[str, Path]) -> set[str]:
    """The project modules that module `name` imports, anywhere in its text."""
    tree = ast.parse(modules[name].read_text(), filename=str(modules[name]))
    package = name if _is_package(name, modules) else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            # `from origin import name`: the submodule origin.name where there is one, else origin itself.
            targets = [f"{origin}.{alias.name}" if f"{origin}.{alias.name}" in modules else origin
                       for alias in node.names]
        else:
            continue
        for target in targets:
            # `import a.b.c` names a.b.c; a name below a module (a.b.attribute) is that module.
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def import_graph() -> dict[str, set[str]]:
    modules = module_files()
    return {name: imports_of(name, modules) for name in modules}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan's algorithm), each sorted."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []

    def visit(node: str):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def floors(graph: dict[str, set[str]]) -> dict[str, int]:
    """Each module's floor: 0 for a module that imports no project module, else one above its highest import.
    Defined only for a graph without circles."""
    found: dict[str, int] = {}

    def floor(node: str) -> int:
        if node not in found:
            found[node] = 1 + max((floor(t) for t in graph.get(node, ())), default=-1)
        return found[node]

    for node in graph:
        floor(node)
    return found


def test_no_module_imports_itself_back():
    found = circles(import_graph())
    assert found == [], "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_graph_sees_relative_lazy_and_submodule_imports():
    # A circle finder that reads no edges finds no circles: check it reads the forms the project uses.
    graph = import_graph()
    assert "renderer.errors" in graph["renderer.api"]  # from .errors import ... (module level)
    assert "renderer.vulkan" in graph["renderer.api"]  # from .vulkan import VulkanRenderer (in a function)
    assert "renderer.scene.prepared" in graph["renderer.api"]  # from .scene.prepared import ...
    assert "renderer.interfaces" in graph["renderer.equivalence"]  # from . import interfaces
    assert "reference" in graph["renderer.equivalence"]  # import reference (in a function)
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []
    assert floors({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == {"a": 2, "b": 1, "c": 0}


if __name__ == "__main__":  # python tests/test_import_graph.py: the modules, floor by floor (docs/architecture.md)
    by_floor: dict[int, list[str]] = {}
    for name, level in floors(import_graph()).items():
        by_floor.setdefault(level, []).append(name)
    for level in sorted(by_floor):
        print(f"{level:2d}  {' '.join(sorted(by_floor[level]))}")
