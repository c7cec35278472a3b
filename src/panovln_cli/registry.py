"""Name → factory registries whose entries may be lazy ``"module:attribute.path"`` strings.

Simulator backends and policies register this way, so naming them costs no import until used.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, Generic, TypeVar

from .errors import ConfigError

T = TypeVar("T")


class Registry(Generic[T]):
    def __init__(self, what: str, where: str, entries: dict[str, str | Callable[..., T]], hint: str = ""):
        self.what, self.where, self.hint = what, where, hint
        self._entries: dict[str, str | Callable[..., T]] = dict(entries)

    def register(self, name: str, factory: str | Callable[..., T]) -> None:
        self._entries[name] = factory

    def names(self) -> list[str]:
        return sorted(self._entries)

    def factory(self, name: str) -> Callable[..., T]:
        if name not in self._entries:
            raise ConfigError(f"unknown {self.what} '{name}'", where=self.where,
                              fix=f"use one of: {', '.join(self.names())}{self.hint}")
        fac = self._entries[name]
        if isinstance(fac, str):
            mod, attr = fac.split(":")
            obj: Any = importlib.import_module(mod)
            for part in attr.split("."):
                obj = getattr(obj, part)
            fac = obj
            self._entries[name] = fac
        return fac
