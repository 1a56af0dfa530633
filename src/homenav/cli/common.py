"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

from homenav.errors import shorten


def parse_pair(text: str, kind: Callable[[str], Any] = float) -> tuple:
    """``"X,Y"`` -> ``(X, Y)`` of ``kind``; an ``argparse`` error otherwise (floats must be finite).

    >>> parse_pair("1.5,-2")
    (1.5, -2.0)
    >>> parse_pair("1,inf")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected two finite numbers X,Y, got '1,inf'
    """
    parts = text.split(",")
    name = getattr(kind, "__name__", "number")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected X,Y, got {shorten(text)}")
    try:
        pair = kind(parts[0]), kind(parts[1])
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"expected two {name} values X,Y, got {shorten(text)}") from None
    if kind is float and not all(math.isfinite(v) for v in pair):
        raise argparse.ArgumentTypeError(f"expected two finite numbers X,Y, got {shorten(text)}")
    return pair


def int_pair(text: str) -> tuple[int, int]:
    """``"X,Y"`` -> two ints."""
    return parse_pair(text, int)


def float_pair(text: str) -> tuple[float, float]:
    """``"X,Y"`` -> two finite floats."""
    return parse_pair(text, float)
