"""No function over MAX_LINES lines in cli/, replay/ and robot/server.py (DESIGN §2: thin CLI, short functions).

A function's length is its span in the file from the ``def`` line to its last line (decorators, e.g.
click's option lists, are declarations and not counted); nested functions count in their parent's span."""

from __future__ import annotations

import ast
from pathlib import Path

MAX_LINES = 80
SRC = Path(__file__).resolve().parents[1] / "src" / "panovln_cli"
CHECKED = [*sorted((SRC / "cli").glob("*.py")), *sorted((SRC / "replay").glob("*.py")), SRC / "robot" / "server.py"]


def function_lengths(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            out.append((node.name, node.end_lineno - node.lineno + 1))
    return out


def test_no_long_functions():
    long = [f"{p.relative_to(SRC)}:{name} ({n} lines)" for p in CHECKED if p.exists()
            for name, n in function_lengths(p) if n > MAX_LINES]
    assert not long, f"functions over {MAX_LINES} lines (split them into named helpers): " + ", ".join(long)
