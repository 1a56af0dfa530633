"""Optional dependencies: import one, or fail with the extra that installs it."""

from __future__ import annotations

import importlib
from types import ModuleType

from homenav.errors import HomenavError


class MissingExtraError(HomenavError, ImportError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtraError` naming ``pip install 'homenav[extra]'``.

    Parameters
    ----------
    module : str
        The module to import (e.g. ``"gymnasium"``).
    extra : str
        The homenav extra that installs it (e.g. ``"gym"``).
    what : str
        What needs it, for the message.

    Returns
    -------
    module

    Raises
    ------
    MissingExtraError
        The module cannot be imported.

    Examples
    --------
    >>> require("math", "none", "arithmetic").sqrt(4.0)
    2.0
    >>> require("no_such_module_here", "gym", "the environment")
    Traceback (most recent call last):
    ...
    homenav.extras.MissingExtraError: the environment needs no_such_module_here: pip install 'homenav[gym]'
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        if exc.name is not None and module.split(".")[0] != exc.name.split(".")[0]:
            raise
        raise MissingExtraError(f"{what} needs {module}: pip install 'homenav[{extra}]'") from None
