"""One registry helper for every piece chosen by name (planners, waypoint strategies, weight
policies, DWA critics): it lists the valid names on a typo and the valid parameters on a bad one.

>>> reg = Registry("greeting")
>>> reg.register("hello", lambda who="world": f"hello {who}")
>>> reg.make("hello", who="robot")
'hello robot'
>>> reg.make("hullo")
Traceback (most recent call last):
...
homenav.errors.InvalidParameterError: unknown greeting 'hullo'; valid greeting names: hello
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from homenav.errors import InvalidParameterError, unknown_name


class Registry:
    """Named factories of one kind (``kind`` is used in error messages)."""

    def __init__(self, kind: str):
        self.kind = kind
        self._factories: dict[str, Callable[..., Any]] = {}

    def register(self, name: str, factory: Callable[..., Any]) -> None:
        """Register ``factory`` (a class or function taking keyword parameters) as ``name``."""
        if name in self._factories:
            raise ValueError(f"{self.kind} '{name}' is registered twice")
        self._factories[name] = factory

    @property
    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order."""
        return tuple(self._factories)

    def factory(self, name: str) -> Callable[..., Any]:
        if name not in self._factories:
            raise unknown_name(self.kind, name, self._factories)
        return self._factories[name]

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
