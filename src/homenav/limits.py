"""The documented limits on what a file or a flag can make homenav allocate or run.

Each limit bounds a resource that input controls: a map header can declare any size, a YAML file
can nest or alias itself into an exponential document, ``--reps`` multiplies the job list. Past a
limit homenav refuses with a :class:`~homenav.errors.HomenavError` that names the limit and the
environment variable that raises it; within the limits every reader stays well under 2 GB, and
so does every command on a map at the limit.

* ``HOMENAV_MAX_CELLS`` (default 4,000,000, e.g. 2000 x 2000: 100 m x 100 m at 5 cm): cells of a
  map built from a file, checked on the header before anything is allocated. Planning takes up to
  about 60 bytes a cell and a whole ``navigate`` episode about 240, so at the limit an episode
  stays near 1 GB;
* ``HOMENAV_MAX_PIXELS`` (16,000,000): pixels of an image decoded, checked on its header before
  decoding (a HouseExpo render, 100 px/m, is downsampled to far fewer cells; the largest we have
  is 3746 x 3268). An image read one pixel per cell obeys both limits;
* ``HOMENAV_MAX_DOCUMENT_BYTES`` (65,536): size of a YAML/JSON/TOML file, and the number of values
  its YAML aliases may expand it to;
* ``HOMENAV_MAX_TEXT_BYTES`` (4,194,304): size of a Moving AI ``.scen`` file (about 75,000 queries,
  read in about 2 s; the largest benchmark file we have is 0.7 MB);
* ``HOMENAV_MAX_REPS`` (10,000): ``homenav reproduce --reps``;
* ``HOMENAV_MAX_WORKERS`` (4 per CPU core): ``homenav reproduce --workers``;
* ``HOMENAV_MAX_TIME_LIMIT_S`` (3,600): an episode's time limit in seconds.

The limits are read when they are checked, not at import, so setting the variable in a running
process (or a test) takes effect at once.

>>> import os
>>> os.environ["HOMENAV_MAX_CELLS"] = "100"
>>> max_cells()
100
>>> del os.environ["HOMENAV_MAX_CELLS"]
>>> max_cells() == DEFAULT_MAX_CELLS
True
"""

from __future__ import annotations

import math
import os

from homenav.errors import InvalidParameterError

DEFAULT_MAX_CELLS = 4_000_000
DEFAULT_MAX_PIXELS = 16_000_000
DEFAULT_MAX_DOCUMENT_BYTES = 1 << 16
DEFAULT_MAX_TEXT_BYTES = 4 << 20
DEFAULT_MAX_REPS = 10_000
DEFAULT_WORKERS_PER_CORE = 4
DEFAULT_MAX_TIME_LIMIT_S = 3600.0
#: Nesting depth of a YAML/JSON/TOML document (homenav's own files nest 4 deep).
MAX_DOCUMENT_DEPTH = 64
#: Characters of a number in a YAML/JSON/TOML document (a double needs at most 24).
MAX_NUMBER_CHARS = 100


def _env_number(name: str, default: float, kind=int) -> float:
    text = os.environ.get(name)
    if text is None or not text.strip():
        return default
    try:
        value = kind(text.strip())
    except ValueError:
        raise InvalidParameterError(f"environment variable {name} must be a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise InvalidParameterError(f"environment variable {name} must be a finite number > 0, got {text!r}")
    return value


def max_cells() -> int:
    """Largest map (cells) a reader builds from a file, checked on the header before allocating."""
    return int(_env_number("HOMENAV_MAX_CELLS", DEFAULT_MAX_CELLS))


def max_pixels() -> int:
    """Largest image (pixels) decoded, checked on the header before decoding."""
    return int(_env_number("HOMENAV_MAX_PIXELS", DEFAULT_MAX_PIXELS))


def max_document_bytes() -> int:
    """Largest YAML/JSON/TOML file, and the most values its aliases may expand it to."""
    return int(_env_number("HOMENAV_MAX_DOCUMENT_BYTES", DEFAULT_MAX_DOCUMENT_BYTES))


def max_text_bytes() -> int:
    """Largest line-based text file read whole (a Moving AI ``.scen``)."""
    return int(_env_number("HOMENAV_MAX_TEXT_BYTES", DEFAULT_MAX_TEXT_BYTES))


def max_reps() -> int:
    """Most repetitions per configuration of ``homenav reproduce``."""
    return int(_env_number("HOMENAV_MAX_REPS", DEFAULT_MAX_REPS))


def max_workers() -> int:
    """Most local worker processes: more than a few per core only costs memory (~150 MB each)."""
    return int(_env_number("HOMENAV_MAX_WORKERS", DEFAULT_WORKERS_PER_CORE * (os.cpu_count() or 1)))


def max_time_limit_s() -> float:
    """Longest episode time limit in seconds (an episode preallocates its log)."""
    return float(_env_number("HOMENAV_MAX_TIME_LIMIT_S", DEFAULT_MAX_TIME_LIMIT_S, float))


def over_limit(what: str, value: object, limit: object, env: str) -> InvalidParameterError:
    """The error for ``value`` past a limit; it says which variable raises the limit."""
    return InvalidParameterError(f"{what} {value} exceeds the limit of {limit} (set {env} to raise it)")


def check_seed(name: str, value: object, error: type[Exception] = InvalidParameterError) -> int:
    """``value`` as a seed: a non-negative integer (numpy seeds any size), else ``error`` naming ``name``.

    >>> check_seed("seed", 3)
    3
    >>> check_seed("seed", -1)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: seed must be a non-negative integer, got -1
    """
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise error(f"{name} must be a non-negative integer, got {value!r}")
    return int(value)


def steps_for(time_s: float, dt_s: float) -> int:
    """Control steps of ``dt_s`` in ``time_s`` (at least one): ``ceil(time_s / dt_s)``, a step that
    rounding leaves a hair past a whole number not counted again.

    >>> steps_for(60.0, 0.1), steps_for(0.05, 0.1)
    (600, 1)
    """
    return max(1, int(math.ceil(time_s / dt_s - 1e-9)))
