"""The import graph of tifs_vss has no cycle: every module can be read, tested and changed from the bottom up.

Every import counts, at module top or inside a function (a late import hides an edge of the graph but does not
remove it); imports under ``if TYPE_CHECKING:`` do not, since they never run. ``from . import x`` is an edge to
the submodule ``x`` where there is one, else to the package, as Python resolves it.
"""

from __future__ import annotations

import ast
import graphlib
import importlib
from pathlib import Path

from conftest import ROOT

PACKAGE = "tifs_vss"


def _modules(root: Path) -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its own name, for its __init__)."""
    out = {}
    for path in (root / PACKAGE).rglob("*.py"):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _type_checking_lines(tree: ast.Module) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def _imports(name: str, path: Path, modules: dict[str, Path]) -> dict[str, int]:
    """The package's modules that ``name`` imports, each with the line of its first import."""
    tree = ast.parse(path.read_text(), str(path))
    skip = _type_checking_lines(tree)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: dict[str, int] = {}

    def add(target: str, line: int) -> None:
        while target and target not in modules:  # `import a.b.c` of a name that is not a module: its module
            target = target.rpartition(".")[0]
        if target and target != name:
            out.setdefault(target, line)

    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    add(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if source.split(".")[0] != PACKAGE:
                continue
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                add(sub if sub in modules else source, node.lineno)
    return out


def import_graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """module -> {imported module: line}, for every module of the package."""
    modules = _modules(root)
    return {name: _imports(name, path, modules) for name, path in sorted(modules.items())}


def find_cycle(graph: dict[str, dict[str, int]]) -> list[str] | None:
    """One import cycle (a list of modules, the first repeated at the end), or None."""
    try:
        graphlib.TopologicalSorter({m: set(deps) for m, deps in graph.items()}).prepare()
    except graphlib.CycleError as e:
        return list(reversed(e.args[1]))
    return None


def test_no_import_cycle_inside_the_package():
    graph = import_graph()
    cycle = find_cycle(graph)
    if cycle:
        hops = [f"{a} -> {b} (line {graph[a][b]})" for a, b in zip(cycle, cycle[1:], strict=False)]
        raise AssertionError("import cycle:\n  " + "\n  ".join(hops))


# the packages from the bottom up: each imports only those before it (docs/architecture.md, the package map)
LAYERS = ("core", "io", "nodes", "rig", "reduction", "stations", "cli")


def test_every_package_imports_only_the_layers_below_it():
    def layer(module: str) -> int:
        return LAYERS.index(module.split(".")[1]) if module.count(".") else len(LAYERS)

    graph = import_graph()
    up = [f"{a} -> {b} (line {line})" for a, deps in graph.items() for b, line in deps.items() if layer(b) > layer(a)]
    assert not up, "imports of a higher layer:\n  " + "\n  ".join(up)


def test_every_import_names_what_is_there():
    """Every name a module imports from the package, at its top or inside a function, exists (a late import
    runs only when its function does, so a moved name would otherwise fail in the field)."""
    modules = _modules(ROOT)
    missing = []
    for name, path in sorted(modules.items()):
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level > len(package.split(".")):
                missing.append(f"{name} (line {node.lineno}): a relative import beyond the package")
                continue
            base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
            source = ".".join(base + [node.module]) if node.module and node.level else node.module or ".".join(base)
            if source.split(".")[0] != PACKAGE:
                continue
            module = importlib.import_module(source)
            for alias in node.names:
                if not hasattr(module, alias.name) and f"{source}.{alias.name}" not in modules:
                    missing.append(f"{name} (line {node.lineno}): {source}.{alias.name}")
    assert not missing, "imports of names that are not there:\n  " + "\n  ".join(missing)


def test_the_cycle_finder_finds_a_cycle(tmp_path):
    """The check itself, on a package with a three-module cycle through a late import."""
    pkg = tmp_path / PACKAGE / "core"
    pkg.mkdir(parents=True)
    (tmp_path / PACKAGE / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("from .c import thing\n")
    (pkg / "c.py").write_text("def thing():\n    from .a import x\n")
    (pkg / "d.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import a\n")
    graph = import_graph(tmp_path)
    assert graph[f"{PACKAGE}.core.d"] == {}
    cycle = find_cycle(graph)
    assert cycle is not None and set(cycle) == {f"{PACKAGE}.core.{m}" for m in "abc"}
