"""Argument helpers shared by the subcommands: parsing pairs, checking bounded numbers."""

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


def bounded_int(lo: int, hi: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer in ``[lo, hi]`` (no upper bound if ``hi`` is None).

    >>> bounded_int(0)("3")
    3
    >>> bounded_int(0, 10)("11")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be an integer in [0, 10], got '11'
    """
    span = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer {span}, got {shorten(text)}") from None
        if v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be an integer {span}, got {shorten(text)}")
        return v

    parse.__name__ = "integer"
    return parse


def bounded_float(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
    """An argparse ``type``: a finite float in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``).

    >>> bounded_float(0, 60, lo_open=True)("5")
    5.0
    >>> bounded_float(0, 60, lo_open=True)("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a number in (0, 60], got 'nan'
    """
    span = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number in {span}, got {shorten(text)}") from None
        if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
            raise argparse.ArgumentTypeError(f"must be a number in {span}, got {shorten(text)}")
        return v

    parse.__name__ = "number"
    return parse
