"""Shared pytest fixtures."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="module")
def one_torch_thread():
    """Tiny models run fastest single-threaded on a shared CPU (what the policy itself does); modules
    that build them use it with ``pytestmark = pytest.mark.usefixtures("one_torch_thread")``."""
    from panovln_cli.policy.model import torch_threads

    with torch_threads(1):
        yield


@pytest.fixture
def run_cli():
    """Invoke ``panovln`` in-process; returns (exit_code, stdout, stderr)."""
    from panovln_cli.cli import main

    def _run(*args: str, capsys=None):
        return main(list(args))

    return _run
