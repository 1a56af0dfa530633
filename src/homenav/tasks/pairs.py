"""Seeded start/goal pairs for navigation benchmarks, and the pairs file that makes runs comparable.

A pair is drawn among the cell centres that are free on the *planning grid* (the map inflated by
the robot radius, as navigation plans) and lie in its largest connected region, so every pair is
connected as planned. Cell centres exactly one robot radius from a wall are included on purpose:
a robot may be put there, and on 0.1 m grids 5-18 % of the free planning cells sit at that
distance. Start and goal are at least ``min_separation_m`` apart (straight line).

Pairs file (CSV, one header line, ``#`` comment lines allowed)::

    map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed
    home,0.5,0.5,7.5,7.1,0

``map`` is the map spec the pair belongs to (a built-in name, a file path as given to
``homenav evaluate --map``, or ``layout:SEED`` for a generated layout); metres are world
coordinates. ``seed`` (an optional column: every row has one or none does) is the episode's seed,
which places its moving obstacles: ``homenav evaluate`` writes it, so any row of its
``pairs.csv`` run alone replays exactly that episode (without the column an episode's seed is
``--seed`` plus the row's index, which changes when rows are taken out). Numbers are written with
``repr`` so a pair read back is bit-identical.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from homenav.errors import InvalidParameterError, MapFormatError, QueryError, cut, shorten
from homenav.maps.grid import GridMap

PAIRS_HEADER = ("map", "start_x_m", "start_y_m", "goal_x_m", "goal_y_m")
#: the header of a pairs file whose rows carry their episode's seed
PAIRS_HEADER_SEEDED = (*PAIRS_HEADER, "seed")


@dataclass(frozen=True)
class NavPair:
    """One navigation query: a map spec, a start and goal in world metres, and optionally the seed
    of its episode (``None``: the suite's seed plus the pair's index)."""

    map: str
    start_xy_m: tuple[float, float]
    goal_xy_m: tuple[float, float]
    seed: int | None = None

    def __post_init__(self) -> None:
        from homenav.limits import check_int, check_value

        for key in ("start_xy_m", "goal_xy_m"):
            x, y = getattr(self, key)
            table = "start" if key == "start_xy_m" else "goal"
            object.__setattr__(self, key, (check_value(table, x, f"pair {key}"),
                                           check_value(table, y, f"pair {key}")))
        if self.seed is not None:
            object.__setattr__(self, "seed", check_int("seed", self.seed, "pair seed"))

    @property
    def distance_m(self) -> float:
        """Straight-line distance from start to goal."""
        return math.hypot(self.goal_xy_m[0] - self.start_xy_m[0], self.goal_xy_m[1] - self.start_xy_m[1])


def connected_free_cells(grid: GridMap, inflation_m: float) -> np.ndarray:
    """``(n, 2)`` cells free on ``grid.inflated(inflation_m)`` in its largest connected region."""
    from homenav.tasks.layouts import largest_free_component

    plan = grid.inflated(inflation_m)
    return np.argwhere(largest_free_component(plan.occupied))


def sample_pairs(grid: GridMap, n: int, seed: int, inflation_m: float, map_spec: str = "",
                 min_separation_m: float = 1.0) -> list[NavPair]:
    """``n`` seeded pairs of connected free planning cells (their centres), ``min_separation_m`` apart.

    Parameters
    ----------
    grid : GridMap
        The raw map.
    n : int
        Number of pairs, >= 1.
    seed : int
        Seed of the draw (with the same grid the same seed gives the same pairs).
    inflation_m : float
        The planning inflation (the robot radius).
    map_spec : str
        Stored in each pair's ``map`` field.
    min_separation_m : float
        Smallest straight-line start-goal distance; shrunk to what the region allows when it is
        smaller than that (a tiny map).

    Returns
    -------
    list of NavPair

    Raises
    ------
    homenav.errors.InvalidParameterError
        ``n`` is not a positive integer or ``seed`` not a non-negative one.
    homenav.errors.QueryError
        The map has no two connected free planning cells.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> g = GridMap(np.zeros((20, 20), dtype=bool), resolution_m=0.1)
    >>> pairs = sample_pairs(g, 3, seed=0, inflation_m=0.15)
    >>> len(pairs), all(p.distance_m >= 1.0 for p in pairs)
    (3, True)
    """
    n = _positive_int("number of pairs", n)
    seed = _non_negative_int("seed", seed)
    cells = connected_free_cells(grid, inflation_m)
    if len(cells) < 2:
        raise QueryError(
            f"map '{map_spec or grid.name}' has no two connected free cells for a robot of radius "
            f"{inflation_m:g} m"
        )
    xy = grid.cell_to_world(cells)
    span = float(np.hypot(*(xy.max(0) - xy.min(0))))
    sep = min(float(min_separation_m), 0.5 * span)
    rng = np.random.default_rng(seed)
    out: list[NavPair] = []
    while len(out) < n:
        i, j = (int(v) for v in rng.integers(0, len(cells), size=2))
        if i == j or math.hypot(*(xy[i] - xy[j])) < sep:
            continue
        out.append(NavPair(map_spec, (float(xy[i, 0]), float(xy[i, 1])), (float(xy[j, 0]), float(xy[j, 1]))))
    return out


def format_pairs(pairs: list[NavPair]) -> str:
    """The pairs file text of ``pairs`` (with the ``seed`` column when the pairs have seeds).

    Raises
    ------
    homenav.errors.InvalidParameterError
        Some pairs have a seed and others not (a file has the column for every row or none).
    """
    seeded = {p.seed is not None for p in pairs}
    if len(seeded) > 1:
        raise InvalidParameterError("pairs to write: some have a seed and some not")
    with_seed = seeded == {True}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(PAIRS_HEADER_SEEDED if with_seed else PAIRS_HEADER)
    for p in pairs:
        row = [p.map, *(repr(v) for v in (*p.start_xy_m, *p.goal_xy_m))]
        w.writerow([*row, str(p.seed)] if with_seed else row)
    return buf.getvalue()


def read_pairs(path: str | os.PathLike) -> list[NavPair]:
    """The pairs of a pairs file; a malformed line raises a :class:`MapFormatError` naming it."""
    return [p for _, p in read_pairs_with_lines(path)]


def read_pairs_with_lines(path: str | os.PathLike) -> list[tuple[int, NavPair]]:
    """The ``(line number, pair)`` of every pair of a pairs file (see :func:`read_pairs`).

    The file is read as every homenav input is (:func:`homenav.fileio.read_input`): a regular file
    (not a folder, FIFO or device) of at most ``HOMENAV_MAX_TEXT_BYTES`` bytes, UTF-8, with at most
    :data:`homenav.limits.MAX_PAIRS_ROWS` pairs of 5 or 6 fields, each field at most
    :data:`homenav.limits.MAX_PAIRS_FIELD_CHARS` characters and every number within its range
    (:data:`homenav.limits.RANGES`).

    Raises
    ------
    homenav.errors.MapFormatError
        The file is missing, not a regular file, too large, not UTF-8, has no header, or a line has
        the wrong number of fields, a value that is not a finite number within its range or a seed
        that is not an integer in [0, 2**64 - 1].
    """
    from homenav.fileio import read_input
    from homenav.limits import MAX_PAIRS_FIELD_CHARS, MAX_PAIRS_ROWS, RANGES, max_text_bytes

    path = Path(path)
    data = read_input(path, max_text_bytes(), "HOMENAV_MAX_TEXT_BYTES", what="pairs file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise MapFormatError(path, f"not a text file ({e.reason} at byte {e.start})") from None
    coords = RANGES["pairs file: start_x_m, start_y_m, goal_x_m, goal_y_m"]
    seeds = RANGES["pairs file: seed"]
    out: list[tuple[int, NavPair]] = []
    header_seen = False
    header: tuple[str, ...] = PAIRS_HEADER
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if len(line) > (len(PAIRS_HEADER_SEEDED) + 1) * MAX_PAIRS_FIELD_CHARS:
            raise MapFormatError(path, f"a line of {len(line)} characters is too long for a pair",
                                 line=lineno)
        try:
            fields = next(csv.reader([line]))
        except csv.Error as exc:
            raise MapFormatError(path, f"malformed CSV: {cut(exc)}", line=lineno) from None
        fields = [f.strip() for f in fields]
        if not header_seen:
            if tuple(fields) not in (PAIRS_HEADER, PAIRS_HEADER_SEEDED):
                raise MapFormatError(path, f"expected the header {','.join(PAIRS_HEADER)}[,seed]",
                                     line=lineno)
            header = tuple(fields)
            header_seen = True
            continue
        if len(fields) != len(header):
            raise MapFormatError(path, f"expected {len(header)} fields, got {len(fields)}", line=lineno)
        if len(out) >= MAX_PAIRS_ROWS:
            raise MapFormatError(path, f"more than {MAX_PAIRS_ROWS} pairs", line=lineno)
        if not fields[0]:
            raise MapFormatError(path, "empty map field", line=lineno)
        if len(fields[0]) > MAX_PAIRS_FIELD_CHARS or "\0" in fields[0]:
            raise MapFormatError(path, f"map {shorten(fields[0])} is not a map name or path", line=lineno)
        seed = None
        if len(header) == len(PAIRS_HEADER_SEEDED):
            f = fields.pop()
            if not (f.isascii() and f.isdigit()) or len(f) > 20 or seeds.verdict(int(f))[1]:
                raise MapFormatError(path, f"seed {shorten(f)} is not an integer in {seeds.text()}",
                                     line=lineno)
            seed = int(f)
        vals = []
        for name, f in zip(PAIRS_HEADER[1:], fields[1:], strict=True):
            try:
                v = float(f) if len(f) <= 100 else math.nan
            except ValueError:
                raise MapFormatError(path, f"{name} {shorten(f)} is not a number", line=lineno) from None
            if not math.isfinite(v):
                raise MapFormatError(path, f"{name} {shorten(f)} is not finite", line=lineno)
            v, complaint = coords.verdict(v)
            if complaint:
                raise MapFormatError(path, f"{name} {complaint}", line=lineno)
            vals.append(v)
        out.append((lineno, NavPair(fields[0], (vals[0], vals[1]), (vals[2], vals[3]), seed)))
    if not header_seen:
        raise MapFormatError(path, "empty pairs file (no header)")
    if not out:
        raise MapFormatError(path, "no pairs in the file")
    return out


def check_pair_on_map(pair: NavPair, grid: GridMap, where: str) -> None:
    """A :class:`QueryError` naming ``where`` (file and line) if an end lies outside ``grid`` or in a wall."""
    for what, xy in (("start", pair.start_xy_m), ("goal", pair.goal_xy_m)):
        r, c = (int(v) for v in grid.world_to_cell(xy))
        if not grid.in_bounds((r, c)):
            raise QueryError(f"{where}: {what} ({xy[0]:g}, {xy[1]:g}) m is outside map '{pair.map}'")
        if grid.occupied[r, c]:
            raise QueryError(f"{where}: {what} ({xy[0]:g}, {xy[1]:g}) m is in a wall of map '{pair.map}'")


def _positive_int(name: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
        raise InvalidParameterError(f"{name} must be an integer >= 1, got {v!r}")
    return int(v)


def _non_negative_int(name: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
        raise InvalidParameterError(f"{name} must be an integer >= 0, got {v!r}")
    return int(v)
