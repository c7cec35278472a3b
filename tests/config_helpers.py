"""Shared by the preset tests: a config as one flat ``{"section.key": value}`` dict."""

from __future__ import annotations

from typing import Any


def flatten(cfg: Any, ignore: set[str] | frozenset[str] = frozenset()) -> dict[str, Any]:
    """``cfg`` (a pydantic config) dumped to JSON values, nested keys joined with dots, minus ``ignore``."""
    out: dict[str, Any] = {}

    def walk(d: dict, prefix: str = "") -> None:
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            else:
                out[f"{prefix}{k}"] = v

    walk(cfg.model_dump(mode="json"))
    return {k: v for k, v in out.items() if k not in ignore}
