"""No import cycle between subpackages of panovln_cli (DESIGN §2).

Every module under ``src/panovln_cli`` is parsed with ``ast``; each import of a panovln_cli module,
at module level or inside a function, adds an edge between the subpackages involved (the top-level
folder under ``panovln_cli``; a module at the root is a node of its own, the package ``__init__``
too). Any cycle fails the test, named with the imports that make it.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from itertools import pairwise
from pathlib import Path

import panovln_cli

ROOT = Path(panovln_cli.__file__).resolve().parent

# Edges ignored when looking for cycles, each with the reason it is still there. Keep it short:
# a cycle through any other edge still fails.
ALLOWED_EDGES: dict[tuple[str, str], str] = {}  # none left: the build-data pipeline moved to datagen/ (issue 17)


def _node(parts: list[str]) -> str:
    return parts[0] if parts else "__init__"


def _exists(name: str) -> bool:
    return (ROOT / name).is_dir() or (ROOT / f"{name}.py").is_file()


def import_edges() -> dict[tuple[str, str], list[str]]:
    """(from node, to node) -> ["module.py:line", ...] for every import between two nodes."""
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        parts = list(rel.with_suffix("").parts)
        package = parts[:-1]  # the package the module is in (for __init__, the package itself)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        src = _node(parts)
        for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            targets: list[list[str]] = []
            if isinstance(n, ast.ImportFrom):
                head = n.module.split(".") if n.module else []
                if n.level:  # relative: climb level - 1 packages up from the module's own
                    if n.level - 1 > len(package):
                        continue
                    mod = package[: len(package) - (n.level - 1)] + head
                elif head[:1] == ["panovln_cli"]:
                    mod = head[1:]
                else:
                    continue
                # "from .. import x": x is a module or subpackage of panovln_cli, else a name of __init__
                targets = [mod] if mod else [[a.name] if _exists(a.name) else [] for a in n.names]
            elif isinstance(n, ast.Import):
                targets = [a.name.split(".")[1:] for a in n.names if a.name.split(".")[0] == "panovln_cli"]
            for t in targets:
                dst = _node(t)
                if dst != src:
                    edges[(src, dst)].append(f"{rel}:{n.lineno}")
    return dict(edges)


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as [a, b, ..., a], or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state and (c := visit(w)):
                return c
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (c := visit(v)):
            return c
    return None


def test_the_graph_sees_known_edges():
    edges = import_edges()
    assert ("evaluation", "rundir") in edges and ("cli", "evaluation") in edges
    assert any(w.startswith("replay/trial.py") for w in edges[("replay", "metrics")])  # inside a function


def test_allow_list_is_still_needed():
    edges = import_edges()
    stale = [e for e in ALLOWED_EDGES if e not in edges or (e[1], e[0]) not in edges]
    assert not stale, f"these allowed edges no longer close a cycle; remove them from ALLOWED_EDGES: {stale}"


def test_no_import_cycle_between_subpackages():
    edges = import_edges()
    graph: dict[str, set[str]] = defaultdict(set)
    for a, b in edges:
        if (a, b) not in ALLOWED_EDGES:
            graph[a].add(b)
    cycle = find_cycle(graph)
    if cycle:
        lines = [f"  {a} -> {b}: {', '.join(edges[(a, b)][:4])}" for a, b in pairwise(cycle)]
        raise AssertionError("import cycle between subpackages " + " -> ".join(cycle) + "\n" + "\n".join(lines))
