"""Name -> implementation registries (tracer, trajectory kind, CFAR detector, metric family,
macro family, figure, executor, ...).

A registry maps a manifest string to an object. Optional backends register *lazily* as
``"module:attribute"`` so their name is known (and validated) without importing a heavy
extra; the module is imported on first :meth:`Registry.get`.
"""

from __future__ import annotations

import importlib
from typing import Callable, Generic, Iterator, TypeVar

T = TypeVar("T")


class RegistryError(KeyError):
    """An unknown name; the message lists the registered ones."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


class Registry(Generic[T]):
    def __init__(self, what: str):
        self.what = what
        self._items: dict[str, T] = {}
        self._lazy: dict[str, str] = {}

    def register(self, name: str, obj: T | None = None):
        """Register ``obj`` under ``name``; without ``obj``, a decorator."""
        if obj is not None:
            self._items[name] = obj
            return obj

        def deco(o: T) -> T:
            self._items[name] = o
            return o

        return deco

    def register_lazy(self, name: str, target: str) -> None:
        """Register ``"package.module:attribute"``, imported on first use (a module that
        registers ``name`` itself when imported needs no attribute)."""
        self._lazy[name] = target

    def unregister(self, name: str) -> None:
        self._items.pop(name, None)
        self._lazy.pop(name, None)

    def names(self) -> list[str]:
        return sorted(set(self._items) | set(self._lazy))

    def __contains__(self, name: str) -> bool:
        return name in self._items or name in self._lazy

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def get(self, name: str) -> T:
        if name not in self._items and name in self._lazy:
            mod, _, attr = self._lazy[name].partition(":")
            module = importlib.import_module(mod)
            if name not in self._items:  # the module did not register the name itself on import
                self._items[name] = getattr(module, attr)
        if name not in self._items:
            raise RegistryError(f"unknown {self.what} {name!r}; registered: {', '.join(self.names())}")
        return self._items[name]

    def items(self) -> list[tuple[str, T]]:
        return [(n, self.get(n)) for n in self.names()]


def registered(registry: Registry, name: str) -> Callable:
    """Decorator form: ``@registered(DETECTORS, "os")``."""
    return registry.register(name)
