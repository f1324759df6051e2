"""No import circles in flexarm, counting the imports inside functions (issue 22).

Every ``import`` / ``from ... import`` statement of every module is an edge, wherever
it stands (module level, inside a function, under ``try``), except under
``if TYPE_CHECKING:`` (never executed). Importing ``a.b.c`` also runs the packages
``a.b`` and ``a`` (their ``__init__``), so the edge goes to each of them too, unless
the importer lies inside that package (its own parents are being imported already).
The graph must be acyclic; the checker itself is tested on a small package with a
circle through a function-level import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import flexarm

#: Known circles, to be removed by another part of the renovation; each entry is the
#: exact set of modules of one strongly connected component. None left: the last one,
#: cli <-> cli_bound, went with cli_common (the helpers the registered commands share).
KNOWN: list[frozenset[str]] = []


def _modules(root: Path) -> dict[str, tuple[Path, bool]]:
    mods = {}
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        mods[".".join(parts)] = (path, is_pkg)
    return mods


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the nodes under ``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``)."""
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            t = node.test
            name = t.id if isinstance(t, ast.Name) else t.attr if isinstance(
                t, ast.Attribute) else None
            if name == "TYPE_CHECKING":
                for child in node.body:
                    skip.update(id(n) for n in ast.walk(child))
    return skip


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the modules it imports (see the module docstring), for the package
    directory ``root``."""
    mods = _modules(root)
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for mod, (path, is_pkg) in mods.items():
        tree = ast.parse(path.read_text())
        skip = _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    base = base[:len(base) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module
                targets = [target] + [f"{target}.{a.name}" for a in node.names
                                      if f"{target}.{a.name}" in mods]
            else:
                continue
            for target in targets:
                parts = target.split(".")
                for k in range(1, len(parts) + 1):
                    anc = ".".join(parts[:k])
                    if anc in mods and not (mod == anc or mod.startswith(anc + ".")):
                        edges[mod].add(anc)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[frozenset[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(frozenset(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_flexarm_has_no_import_circle():
    found = cycles(import_graph(Path(flexarm.__file__).parent))
    unexpected = [sorted(c) for c in found if c not in KNOWN]
    assert unexpected == []


def test_the_checker_finds_a_circle_through_a_function_level_import(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from .b import B\n")
    (pkg / "a.py").write_text("from typing import TYPE_CHECKING\n"
                              "if TYPE_CHECKING:\n    from pkg import c\n"
                              "def f():\n    from pkg.sub.b import B\n    return B\n")
    (pkg / "sub" / "b.py").write_text("import numpy\nB = 1\n")
    (pkg / "c.py").write_text("from pkg import a\n")
    edges = import_graph(pkg)
    assert edges["pkg.a"] == {"pkg.sub", "pkg.sub.b"}       # not pkg.c (TYPE_CHECKING)
    assert cycles(edges) == []
    (pkg / "sub" / "b.py").write_text("B = 1\ndef g():\n    import pkg.a\n")
    found = cycles(import_graph(pkg))
    assert found == [frozenset({"pkg.a", "pkg.sub", "pkg.sub.b"})]
