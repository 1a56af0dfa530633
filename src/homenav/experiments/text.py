"""Text for the reproduction's reports: number formatting and the prose blocks' line joining."""

from __future__ import annotations

import math


def fmt(x: float, digits: int = 3) -> str:
    """``x`` for a table cell: ``digits`` significant places below 1, fewer above, ``–`` for NaN.

    >>> fmt(0.12345), fmt(12.345), fmt(float("nan"))
    ('0.123', '12.35', '–')
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0:
        return "0"
    mag = abs(x)
    if mag >= 1000:
        return f"{x:.0f}"
    if mag >= 1:
        return f"{x:.{max(digits - 1, 2)}f}" if mag < 100 else f"{x:.1f}"
    if mag >= 0.001:
        return f"{x:.{digits}f}"
    return f"{x:.2e}"


def unwrap(text: str) -> list[str]:
    """Lines of ``text``; outside code blocks a line starting with two spaces continues the previous one."""
    out: list[str] = []
    in_code = False
    for line in text.strip("\n").splitlines():
        if line.startswith("```"):
            in_code = not in_code
            out.append(line)
        elif not in_code and line.startswith("  ") and out and out[-1]:
            out[-1] += " " + line.strip()
        else:
            out.append(line)
    return out
