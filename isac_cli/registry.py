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
        """Register ``obj`` under ``name``; without ``obj``, a decorator. A name registered by
        another module is an error naming both (two plug-ins must not shadow each other)."""
        if obj is not None:
            self._put(name, obj)
            return obj

        def deco(o: T) -> T:
            self._put(name, o)
            return o

        return deco

    def _put(self, name: str, obj: T) -> None:
        old = self._items.get(name)
        if old is not None and old is not obj and old != obj and _origin(old) != _origin(obj):
            raise RegistryError(f"{self.what} {name!r} registered twice ({_origin(old)}, {_origin(obj)})")
        self._items[name] = obj

    def register_lazy(self, name: str, target: str) -> None:
        """Register ``"package.module:attribute"``, imported on first use (a module that
        registers ``name`` itself when imported needs no attribute)."""
        self._lazy[name] = target

    def owner(self, name: str) -> str | None:
        """The module a lazy name is imported from (None if registered directly or unknown)."""
        target = self._lazy.get(name)
        return target.partition(":")[0] if target else None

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


def _origin(obj) -> str:
    """Where an object's code was defined (a re-import of the same module replaces it); plain
    values (a macro family) have no origin of their own and must be equal to be re-registered."""
    fn = getattr(obj, "compute", None) or getattr(obj, "draw", None) or getattr(obj, "rule", None)
    if fn is None:
        fn = obj if callable(obj) else None
    if fn is None:
        return repr(obj)
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', '?')}"


def registered(registry: Registry, name: str) -> Callable:
    """Decorator form: ``@registered(DETECTORS, "os")``."""
    return registry.register(name)
