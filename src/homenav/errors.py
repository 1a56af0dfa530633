"""The errors homenav raises for user mistakes.

Every error a user can cause (a bad file, a bad parameter, a start in a wall) is a
:class:`HomenavError` whose message names what is wrong and where. The CLI prints such errors
as one line and exits with status 2; anything else is a bug.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


class HomenavError(Exception):
    """Base class of every error caused by input to homenav."""


class InvalidParameterError(HomenavError, ValueError):
    """A parameter is NaN, out of range, of the wrong kind, or an unknown name."""


class MapFormatError(HomenavError, ValueError):
    """A map, scenario or image file is malformed. The message names the file and line or key."""

    def __init__(self, path: object, message: str, line: int | None = None, key: str | None = None):
        where = str(path)
        if line is not None:
            where += f", line {line}"
        if key is not None:
            where += f", key '{key}'"
        super().__init__(f"{where}: {message}")
        self.path = path
        self.line = line
        self.key = key


class QueryError(HomenavError, ValueError):
    """A start or goal lies outside the map or in an obstacle."""


class ScenarioError(HomenavError, ValueError):
    """A scenario (file or object) is inconsistent: bad key, obstacle in a wall, and so on."""


class OutputExistsError(HomenavError):
    """An output folder already holds results and ``force`` was not given."""


class OutputError(HomenavError, OSError):
    """An output cannot be written: its folder is a file, read-only, full, or its name too long."""


class OutputInUseError(OutputExistsError):
    """Another homenav run is writing the same output folder (it holds the folder's lock)."""


class SlowConfigWarning(UserWarning):
    """A legal configuration whose control steps are expected to run slower than real time (the
    work of a step: :mod:`homenav.sim.work`; the command line prints it as one ``homenav: warning:``
    line)."""


def shorten(value: object, limit: int = 60) -> str:
    """``repr(value)`` cut to about ``limit`` characters, for echoing input in a one-line message.

    >>> shorten("x" * 100, 10)
    "'xxxxxx...(102 characters)"
    >>> shorten([1, 2])
    '[1, 2]'
    """
    try:
        text = repr(value)
    except RecursionError:  # a self-referencing structure too deep for repr
        return f"<{type(value).__name__} nested too deeply to show>"
    if len(text) <= limit:
        return text
    return f"{text[: max(limit - 3, 1)]}...({len(text)} characters)"


def cut(text: object, limit: int = 200) -> str:
    """``str(text)`` on one line, cut to ``limit`` characters (for a message quoting another).

    >>> cut("a\\nb " * 100, 12)
    'a b a b a...'
    """
    one = " ".join(str(text).split())
    return one if len(one) <= limit else one[: max(limit - 3, 1)] + "..."


def os_reason(exc: OSError) -> str:
    """The one-line reason of an OSError (``'File name too long'``), without the file name.

    >>> os_reason(PermissionError(13, "Permission denied", "/x"))
    'Permission denied'
    """
    return exc.strerror or str(exc) or type(exc).__name__


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> InvalidParameterError:
    """The error for an unknown planner/strategy/policy name; it lists the valid ones."""
    text = str(name)
    shown = text if len(text) <= 60 else f"{text[:57]}..."
    return InvalidParameterError(f"unknown {kind} '{shown}'; valid {kind} names: {', '.join(sorted(valid))}")


def check_finite(name: str, value: float) -> float:
    """``value`` as float, or an :class:`InvalidParameterError` if it is NaN/inf/not a number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be a number, got {shorten(value)}") from None
    except OverflowError:  # an int beyond a double
        raise InvalidParameterError(f"{name} must be finite, got {shorten(value)}") from None
    if not math.isfinite(v):
        raise InvalidParameterError(f"{name} must be finite, got {shorten(value)}")
    return v


def check_positive(name: str, value: float) -> float:
    """``value`` if finite and > 0, else an :class:`InvalidParameterError`."""
    v = check_finite(name, value)
    if v <= 0:
        raise InvalidParameterError(f"{name} must be > 0, got {shorten(value)}")
    return v


def check_non_negative(name: str, value: float) -> float:
    """``value`` if finite and >= 0, else an :class:`InvalidParameterError`."""
    v = check_finite(name, value)
    if v < 0:
        raise InvalidParameterError(f"{name} must be >= 0, got {shorten(value)}")
    return v


def check_range(name: str, value: float, lo: float, hi: float) -> float:
    """``value`` if finite and in [lo, hi], else an :class:`InvalidParameterError`."""
    v = check_finite(name, value)
    if not lo <= v <= hi:
        raise InvalidParameterError(f"{name} must be in [{lo:g}, {hi:g}], got {shorten(value)}")
    return v
