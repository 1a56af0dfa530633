"""One registry helper for every piece chosen by name (planners, waypoint strategies, weight
policies, DWA critics): it lists the valid names on a typo and the valid parameters on a bad one.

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

import importlib
import inspect
from collections.abc import Callable, Iterator
from typing import Any

from homenav.errors import InvalidParameterError, unknown_name


class Registry:
    """Named factories of one kind (``kind`` is used in error messages)."""

    def __init__(self, kind: str):
        self.kind = kind
        self._factories: dict[str, Callable[..., Any] | str] = {}

    def register(self, name: str, factory: Callable[..., Any] | str) -> None:
        """Register ``factory`` (a class or function taking keyword parameters) as ``name``.

        ``factory`` may be ``"package.module:attribute"``: imported on first use, so that listing
        the names (and building the others) does not import its module.
        """
        if name in self._factories:
            raise ValueError(f"{self.kind} '{name}' is registered twice")
        if isinstance(factory, str) and ":" not in factory:
            raise ValueError(f"a lazy {self.kind} factory is 'module:attribute', got {factory!r}")
        self._factories[name] = factory

    @property
    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order."""
        return tuple(self._factories)

    def __contains__(self, name: object) -> bool:
        return name in self._factories

    def __iter__(self) -> Iterator[str]:
        return iter(self._factories)

    def __len__(self) -> int:
        return len(self._factories)

    def factory(self, name: str) -> Callable[..., Any]:
        """The factory registered as ``name`` (imported now if it was registered lazily)."""
        if name not in self._factories:
            raise unknown_name(self.kind, name, self._factories)
        f = self._factories[name]
        if isinstance(f, str):
            module, _, attr = f.partition(":")
            f = getattr(importlib.import_module(module), attr)
            self._factories[name] = f
        return f

    def make(self, name: str, **params: Any) -> Any:
        """Build ``name`` with ``params``; an unknown name or parameter raises, listing the valid ones."""
        f = self.factory(name)
        sig = inspect.signature(f)
        takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values())
        if not takes_any:
            valid = [p for p in sig.parameters if p != "self"]
            bad = [k for k in params if k not in valid]
            if bad:
                raise InvalidParameterError(
                    f"{self.kind} '{name}' has no parameter {', '.join(map(repr, bad))}; "
                    f"valid: {', '.join(valid) or '(none)'}")
        return f(**params)
