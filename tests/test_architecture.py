"""The package structure: no import cycle between the packages of zmpwalk, no private name
imported from another module.

Every module of ``src/zmpwalk`` is parsed (``ast``), with its imports anywhere in it (module
level and inside functions: a lazy import is a dependency too), except those under
``if TYPE_CHECKING:`` (names for annotations only, never imported at run time). Each import
is mapped to the top-level package or module of zmpwalk it reaches (``zmpwalk.engine.walk`` ->
``engine``; ``zmpwalk.config.sim`` -> ``config``), and the graph of these must be acyclic.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "zmpwalk"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, module: str, is_package: bool):
    """``(imported module, line, imported names)`` of every run-time import in ``tree``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)  # the body only names types for annotations
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield target, node.lineno, tuple(a.name for a in node.names)
        stack.extend(ast.iter_child_nodes(node))


def _top(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] != PACKAGE:
        return None
    return parts[1] if len(parts) > 1 else PACKAGE


def _modules():
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        module = _module_name(path)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        yield path, module, tree


def package_graph() -> dict[str, dict[str, list[str]]]:
    """``graph[a][b]``: the ``file:line`` imports by which package ``a`` imports package ``b``."""
    graph: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    for path, module, tree in _modules():
        source = _top(module)
        for target, line, _ in _imports(tree, module, path.name == "__init__.py"):
            dest = _top(target)
            if dest is not None and dest != source and source != PACKAGE:
                graph[source][dest].append(f"{path.relative_to(SRC.parent)}:{line}")
    return graph


def find_cycle(graph) -> list[str] | None:
    """A cycle ``[a, b, ..., a]`` of ``graph`` (node -> successors), or None."""
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_find_cycle_finds_a_cycle_and_only_a_cycle():
    assert find_cycle({"a": ["b"], "b": ["c"], "c": []}) is None
    assert find_cycle({"a": ["b", "c"], "b": ["c"], "c": []}) is None  # a diamond is no cycle
    assert find_cycle({"a": ["b"], "b": ["c"], "c": ["a"]}) == ["a", "b", "c", "a"]
    assert find_cycle({"x": ["y"], "y": ["z"], "z": ["y"]}) == ["y", "z", "y"]


def test_imports_are_read_inside_functions_and_type_checking_is_left_out():
    code = (
        "from typing import TYPE_CHECKING\n"
        "import zmpwalk.a\n"
        "if TYPE_CHECKING:\n    import zmpwalk.b\n"
        "def f():\n    from zmpwalk.c.d import x\n    from . import e\n"
    )
    found = {t for t, _, _ in _imports(ast.parse(code), "zmpwalk.pkg.mod", False)}
    assert found == {"typing", "zmpwalk.a", "zmpwalk.c.d", "zmpwalk.pkg"}


def tangles(graph) -> list[set[str]]:
    """The sets of two or more packages that all reach each other (each holds a cycle)."""
    def reach(start: str) -> set[str]:
        seen, todo = set(), [start]
        while todo:
            for nxt in graph.get(todo.pop(), ()):
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen

    reached = {node: reach(node) for node in graph}
    groups = []
    for node in sorted(graph):
        group = {node} | {o for o in reached[node] if node in reached.get(o, ())}
        if len(group) > 1 and group not in groups:
            groups.append(group)
    return groups


def test_no_import_cycle_between_packages():
    graph = package_graph()
    assert {"config", "engine", "sim", "lola", "backends"} <= set(graph)  # the graph was read
    cycle = find_cycle(graph)
    if cycle:
        lines = [f"import cycle between packages {' -> '.join(cycle)}; every import inside a "
                 "set of packages that reach each other:"]  # fmt: skip
        for group in tangles(graph):
            lines += [
                f"  {a} -> {b}: {', '.join(graph[a][b])}"
                for a in sorted(group) for b in sorted(graph[a]) if b in group
            ]  # fmt: skip
        pytest.fail("\n".join(lines))


def test_no_private_name_is_imported_from_another_module():
    used = []
    for path, module, tree in _modules():
        for target, line, names in _imports(tree, module, path.name == "__init__.py"):
            if _top(target) is None:
                continue
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if private and target != module:
                used.append(f"{path.relative_to(SRC.parent)}:{line}: {target} {private}")
    assert not used, "private names imported across modules:\n" + "\n".join(used)


def test_no_private_attribute_is_reached_through_another_object():
    """``obj._name`` only in the module that defines ``_name`` (as ``self._name``, a class
    attribute, a function or a class): another module's private attribute is its own business.
    (Other libraries' names, such as ``argparse._SubParsersAction`` in the commands'
    signatures, are theirs to keep.)"""
    used = set()
    for path, _, tree in _modules():
        foreign = {"self", "cls"} | {
            (a.asname or a.name).split(".")[0]
            for node in ast.walk(tree) if isinstance(node, ast.Import)
            for a in node.names if not a.name.startswith(PACKAGE)
        }  # fmt: skip
        own = set()  # the private names this module defines
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                own.add(node.name)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                own.add(node.id)
            elif (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                  and node.value.id in ("self", "cls")):  # fmt: skip
                own.add(node.attr)
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
                and node.attr not in own
                and not (isinstance(node.value, ast.Name) and node.value.id in foreign)
            ):
                used.add(f"{path.relative_to(SRC.parent)}:{node.lineno}: .{node.attr}")
    assert not used, "private attributes reached through another object:\n" + "\n".join(
        sorted(used)
    )
