"""The house's layout: no import cycle among the bindings' modules (crates/py/src) nor among
the Python package's (python/springsat).

A module's imports are read from its source: ``crate::<module>`` in Rust (``lib.rs``, the
crate's root that declares and registers every module, is left out), ``springsat.<module>``
in Python (a package's ``__init__`` stands for the package). A cycle is reported with its
modules in order.
"""

from __future__ import annotations

import ast
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent
BINDINGS = ROOT / "crates" / "py" / "src"
PACKAGE = ROOT / "python" / "springsat"


def cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of `graph` (module -> the modules it imports), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for child in sorted(graph.get(node, ())):
            if state.get(child) == 1:
                return [*path[path.index(child) :], child]
            if child not in state and (found := visit(child)) is not None:
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


def rust_modules(src: pathlib.Path) -> dict[str, set[str]]:
    """Each module of a crate's src/ (one file each) -> the crate's modules it uses."""
    files = {p.stem: p for p in src.glob("*.rs") if p.stem != "lib"}
    graph = {}
    for name, path in files.items():
        used = set(re.findall(r"\bcrate::([a-z_][a-z0-9_]*)", path.read_text(encoding="utf-8")))
        graph[name] = {m for m in used if m in files and m != name}
    return graph


def python_modules(package: pathlib.Path) -> dict[str, set[str]]:
    """Each module of the package (dotted, under ``springsat``) -> the package's modules it
    imports. The native module (its stub ``_springsat.pyi``) imports none of them."""
    files = {}
    for path in [*package.rglob("*.py"), *package.rglob("*.pyi")]:
        parts = path.relative_to(package.parent).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        imported: set[str] = set()
        if path.suffix == ".pyi":
            graph[name] = set()
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                # `from springsat import _store` imports the submodule; `from springsat
                # import PARAMETERS`, the package.
                for alias in node.names:
                    submodule = f"{node.module}.{alias.name}"
                    imported.add(submodule if submodule in files else node.module)
        graph[name] = {m for m in imported if m in files and m != name}
    return graph


def test_the_cycle_finder_finds_cycles() -> None:
    assert cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"a"}}) == ["a", "a"]


def test_the_bindings_have_no_import_cycle() -> None:
    graph = rust_modules(BINDINGS)
    assert {"options", "simulate", "solution", "dense", "ensemble"} <= set(graph)
    assert "options" in graph["dense"] and "dense" in graph["solution"]
    assert cycle(graph) is None, " -> ".join(cycle(graph) or [])


def test_the_python_package_has_no_import_cycle() -> None:
    graph = python_modules(PACKAGE)
    assert "springsat._ensemble.inputs" in graph["springsat._ensemble.run"]
    assert "springsat._chunk" in graph["springsat._store"]
    assert cycle(graph) is None, " -> ".join(cycle(graph) or [])
