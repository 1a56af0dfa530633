"""Small checks shared by the perception modules: poses, random generators, config fields.

Every perception config is a frozen dataclass whose numeric fields are range-checked in
``__post_init__`` with :func:`check_field` (the error names the field, the value and the range).
"""

from __future__ import annotations

import math

import numpy as np

from homenav.errors import InvalidParameterError, check_finite, shorten

__all__ = ["as_generator", "as_pose", "check_count", "check_field", "check_probability"]


def check_field(owner: str, name: str, value: float, lo: float, hi: float, lo_open: bool = False,
                hi_open: bool = False) -> float:
    """``value`` as float if finite and within ``[lo, hi]`` (ends open on request), else an error
    naming ``owner.name``, the value and the range.

    Examples
    --------
    >>> check_field("LidarConfig", "fov_deg", 360, 0.0, 360.0, lo_open=True)
    360.0
    >>> check_field("LidarConfig", "fov_deg", 400, 0.0, 360.0, lo_open=True)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: LidarConfig.fov_deg must be in (0, 360], got 400
    """
    field = f"{owner}.{name}"
    v = check_finite(field, value)
    below = v <= lo if lo_open else v < lo
    above = v >= hi if hi_open else v > hi
    if below or above:
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise InvalidParameterError(f"{field} must be in {left}{lo:g}, {hi:g}{right}, got {shorten(value)}")
    return v


def check_probability(owner: str, name: str, value: float) -> float:
    """``value`` if it is a probability in [0, 1] (:func:`check_field`)."""
    return check_field(owner, name, value, 0.0, 1.0)


def check_count(owner: str, name: str, value: object, lo: int, hi: int) -> int:
    """``value`` as int if it is an integer (not a bool) in ``[lo, hi]``, else an error naming it.

    >>> check_count("LidarConfig", "n_beams", 360, 1, 4096)
    360
    >>> check_count("LidarConfig", "n_beams", 2.5, 1, 4096)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: LidarConfig.n_beams must be an integer in [1, 4096], got 2.5
    """
    ok = isinstance(value, int | np.integer) and not isinstance(value, bool) and lo <= int(value) <= hi
    if not ok:
        raise InvalidParameterError(
            f"{owner}.{name} must be an integer in [{lo}, {hi}], got {shorten(value)}")
    return int(value)  # type: ignore[call-overload]


def as_pose(pose: object, what: str = "pose") -> tuple[float, float, float]:
    """``pose`` as a finite ``(x_m, y_m, theta_rad)`` tuple of floats, else an error naming ``what``.

    >>> as_pose([1, 2, 0.5])
    (1.0, 2.0, 0.5)
    >>> as_pose((0.0, float("nan"), 0.0), "true_pose")
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: true_pose must be finite (x_m, y_m, theta_rad), got (0.0, nan, 0.0)
    """
    try:
        x, y, th = (float(v) for v in pose)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{what} must be (x_m, y_m, theta_rad), got {shorten(pose)}") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
        raise InvalidParameterError(f"{what} must be finite (x_m, y_m, theta_rad), got {shorten(pose)}")
    return x, y, th


def as_generator(rng: object) -> np.random.Generator:
    """A ``numpy.random.Generator``: ``rng`` itself, or a new one seeded with the integer ``rng``.

    >>> a, b = as_generator(7), as_generator(7)
    >>> bool(a.random() == b.random())
    True
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, int | np.integer) and not isinstance(rng, bool) and int(rng) >= 0:
        return np.random.default_rng(int(rng))  # type: ignore[call-overload]
    raise InvalidParameterError(f"rng must be a numpy.random.Generator or a seed >= 0, got {shorten(rng)}")
