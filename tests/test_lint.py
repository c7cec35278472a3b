"""``ruff check`` with the rules pyproject.toml selects explicitly reports nothing (issue 17)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_is_clean():
    pytest.importorskip("ruff", reason="ruff comes with the dev extra: pip install -e '.[dev]'")
    from ruff.__main__ import find_ruff_bin

    p = subprocess.run([find_ruff_bin(), "check", "--no-cache", "--output-format", "concise", "."], cwd=ROOT,
                       capture_output=True, text=True, check=False)
    assert p.returncode == 0, f"ruff findings:\n{p.stdout}{p.stderr}"
