"""One registry helper for every piece chosen by name (planners, waypoint strategies, weight
policies, DWA critics, trajectory generators, selectors): it lists the valid names on a typo and
the valid parameters on a bad one.

A registry made with ``discover="some.package"`` imports every module of that package the first
time its names are needed, so a module that registers itself (``@REG.register_class``) is found
without any other file naming it: adding a DWA critic is one new module in
:mod:`homenav.local.critics` (docs/architecture.md shows one).

>>> reg = Registry("greeting")
>>> reg.register("hello", lambda who="world": f"hello {who}")
>>> reg.make("hello", who="robot")
'hello robot'
>>> reg.names, "hello" in reg
(('hello',), True)
>>> reg.make("hullo")
Traceback (most recent call last):
...
homenav.errors.InvalidParameterError: unknown greeting 'hullo'; valid greeting names: hello
"""

from __future__ import annotations

import functools
import importlib
import inspect
from collections.abc import Callable, Iterator
from typing import Any, Generic, TypeVar

from homenav.errors import InvalidParameterError, unknown_name

#: what the factories of one registry build (e.g. ``Registry[Planner]``)
T = TypeVar("T")


class Registry(Generic[T]):
    """Named factories of one kind (``kind`` is used in error messages), each building a ``T``."""

    def __init__(self, kind: str, discover: str | None = None):
        self.kind = kind
        self._factories: dict[str, Callable[..., T] | str] = {}
        self._discover = discover

    def _discovered(self) -> dict[str, Callable[..., T] | str]:
        """The factories, after importing every module of the ``discover`` package once."""
        if self._discover is not None:
            package, self._discover = self._discover, None
            import pkgutil

            pkg = importlib.import_module(package)
            for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
                if not info.name.startswith("_"):
                    importlib.import_module(f"{package}.{info.name}")
        return self._factories

    def register(self, name: str, factory: Callable[..., T] | str) -> None:
        """Register ``factory`` (a class or function taking keyword parameters) as ``name``.

        ``factory`` may be ``"package.module:attribute"``: imported on first use, so that listing
        the names (and building the others) does not import its module.
        """
        if name in self._factories:
            raise ValueError(f"{self.kind} '{name}' is registered twice")
        if isinstance(factory, str) and ":" not in factory:
            raise ValueError(f"a lazy {self.kind} factory is 'module:attribute', got {factory!r}")
        self._factories[name] = factory

    def register_class(self, cls: type) -> type:
        """Class decorator: register ``cls`` under its ``name`` attribute; returns ``cls``."""
        self.register(cls.name, cls)  # type: ignore[attr-defined]
        return cls

    @property
    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order (discovered modules in name order)."""
        return tuple(self._discovered())

    def __contains__(self, name: object) -> bool:
        return name in self._discovered()

    def __iter__(self) -> Iterator[str]:
        return iter(self._discovered())

    def __len__(self) -> int:
        return len(self._discovered())

    def factory(self, name: str) -> Callable[..., T]:
        """The factory registered as ``name`` (imported now if it was registered lazily)."""
        factories = self._discovered()
        if name not in factories:
            raise unknown_name(self.kind, name, factories)
        f = factories[name]
        if isinstance(f, str):
            module, _, attr = f.partition(":")
            # a lazy factory: registered as a string, so its type is the registry's promise
            f = getattr(importlib.import_module(module), attr)
            self._factories[name] = f
        return f

    def parameters(self, name: str) -> tuple[str, ...] | None:
        """The keyword parameters the factory ``name`` takes (None: any, it takes ``**kwargs``)."""
        return _parameters(self.factory(name))

    def make(self, name: str, **params: Any) -> T:
        """Build ``name`` with ``params``; an unknown name or parameter raises, listing the valid ones."""
        f = self.factory(name)
        valid = _parameters(f)
        if valid is not None:
            bad = [k for k in params if k not in valid]
            if bad:
                raise InvalidParameterError(
                    f"{self.kind} '{name}' has no parameter {', '.join(map(repr, bad))}; "
                    f"valid: {', '.join(valid) or '(none)'}")
        return f(**params)


@functools.cache
def _parameters(factory: Callable) -> tuple[str, ...] | None:
    """The keyword parameters of ``factory`` (None: ``**kwargs``), computed once per factory:
    ``inspect.signature`` of a class without its own ``__init__`` parses a text signature and
    creates a class each time, which leaves a reference cycle behind per call."""
    sig = inspect.signature(factory)
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()):
        return None
    return tuple(p for p in sig.parameters if p != "self")
