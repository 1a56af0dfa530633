"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse


def parse_pair(text: str, kind=float) -> tuple:
    """``"X,Y"`` -> ``(X, Y)`` of ``kind``; an ``argparse`` error otherwise."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected X,Y, got {text!r}")
    try:
        return kind(parts[0]), kind(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two {kind.__name__} values X,Y, got {text!r}") from None


def int_pair(text: str) -> tuple[int, int]:
    return parse_pair(text, int)


def float_pair(text: str) -> tuple[float, float]:
    return parse_pair(text, float)
