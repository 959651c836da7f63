"""The import graph of the house: no import cycle among modules, no private name imported from another module.

Every ``import`` and ``from ... import`` of both packages counts, also those inside functions and under
``TYPE_CHECKING``: a cycle hidden in a function is still a cycle a reader has to untangle.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("drillstring_sim", "drillstring_observer")


def modules() -> dict[str, tuple[Path, bool]]:
    """{dotted module name: (file, is a package __init__)} of both packages."""
    out = {}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            is_pkg = parts[-1] == "__init__"
            out[".".join(parts[:-1] if is_pkg else parts)] = (f, is_pkg)
    return out


def _resolve(name: str, mods) -> str | None:
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def edges() -> tuple[dict[str, set[str]], list[str]]:
    """(module -> the modules it imports, private names imported across modules as 'mod <- target.name')."""
    mods = modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    private = []
    for m, (f, is_pkg) in mods.items():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                for a in node.names:
                    t = _resolve(a.name, mods)
                    if t and t != m:
                        graph[m].add(t)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    here = m.split(".") if is_pkg else m.split(".")[:-1]
                    here = here[: len(here) - node.level + 1]
                    base = ".".join(here + ([node.module] if node.module else []))
                for a in node.names:
                    t = _resolve(f"{base}.{a.name}", mods)
                    if t and t != m:
                        graph[m].add(t)
                        if t == _resolve(base, mods) and a.name.startswith("_") and not a.name.startswith("__"):
                            private.append(f"{m} <- {t}.{a.name}")
    return graph, private


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    graph, _ = edges()
    assert cycles(graph) == []


def test_no_private_name_imported_from_another_module():
    _, private = edges()
    assert private == []


MAX_ATTRIBUTES = 15  # a class holding more is several concepts in one (configs as dataclasses excepted)


def _is_dataclass(cls: ast.ClassDef) -> bool:
    for d in cls.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        if (isinstance(target, ast.Name) and target.id == "dataclass") or (
            isinstance(target, ast.Attribute) and target.attr == "dataclass"
        ):
            return True
    return False


def _instance_attributes(cls: ast.ClassDef) -> set[str]:
    names = set()
    for fn in cls.body:
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            targets = []
            if isinstance(node, ast.Assign):
                targets = node.targets
            elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
                targets = [node.target]
            for t in targets:
                for el in t.elts if isinstance(t, ast.Tuple) else [t]:
                    if isinstance(el, ast.Attribute) and isinstance(el.value, ast.Name) and el.value.id == "self":
                        names.add(el.attr)
    return names


def test_no_class_holds_more_than_15_attributes():
    """Every class but a dataclass (a configuration or a record) keeps at most 15 attributes."""
    over = []
    for name, (path, _) in sorted(modules().items()):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and not _is_dataclass(node):
                attrs = _instance_attributes(node)
                if len(attrs) > MAX_ATTRIBUTES:
                    over.append(f"{name}.{node.name}: {len(attrs)} ({', '.join(sorted(attrs))})")
    assert not over, "classes over the attribute budget:\n" + "\n".join(over)
