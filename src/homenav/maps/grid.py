"""The occupancy grid every layer works on, and the one place where cells meet metres.

Conventions (used everywhere in homenav):

* a cell is ``(row, col)``; row 0 is the top row of the map as drawn (the first line of a
  Moving AI ``.map``, the first row of a ROS image);
* the world is ``(x, y)`` metres, x to the right, y up (as in ROS);
* ``origin_xy_m`` is the world position of the grid's lower-left corner (ROS ``origin``);
* cell ``(r, c)`` covers ``x in [ox + c*res, ox + (c+1)*res)`` and
  ``y in [oy + (rows-1-r)*res, oy + (rows-r)*res)``; its centre is the world point of the cell.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from homenav.errors import InvalidParameterError, QueryError, check_non_negative, check_positive, shorten
from homenav.limits import DEFAULT_MAX_CELLS, max_cells

#: The default of the largest grid homenav reads from a file (cells); the limit in force is
#: :func:`homenav.limits.max_cells` (environment variable ``HOMENAV_MAX_CELLS``).
MAX_CELLS = DEFAULT_MAX_CELLS

__all__ = ["MAX_CELLS", "GridMap", "check_map_size", "max_cells", "validate_window"]


def check_map_size(
    rows: int, cols: int, where: object, what: str = "map size", width_first: bool = False,
    pixels: bool = False,
) -> None:
    """Refuse a declared ``rows`` x ``cols`` above :func:`~homenav.limits.max_cells`, before allocating.

    Parameters
    ----------
    rows, cols : int
        The declared size (any size: Python integers do not overflow).
    where : object
        The file (or flag) that declared it, named in the error.
    what : str
        What is being sized (``"map size"``, ``"image size"``, ...).
    width_first : bool
        Say the size as width x height (images) instead of rows x columns.
    pixels : bool
        Check an image to be decoded against :func:`~homenav.limits.max_pixels` instead.

    Raises
    ------
    MapFormatError
        If ``rows * cols`` exceeds the limit (the message names the variable that raises it).

    Examples
    --------
    >>> check_map_size(2000, 2000, "a.map")
    >>> check_map_size(3000, 3000, "a.map")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    homenav.errors.MapFormatError: a.map: map size 3000 x 3000 exceeds the limit of 4000000 cells ...
    """
    from homenav.errors import MapFormatError
    from homenav.limits import max_pixels

    if pixels:
        limit, unit, env = max_pixels(), "pixels", "HOMENAV_MAX_PIXELS"
    else:
        limit, unit, env = max_cells(), "cells", "HOMENAV_MAX_CELLS"
    if rows * cols > limit:
        a, b = (cols, rows) if width_first else (rows, cols)
        raise MapFormatError(
            where,
            f"{what} {a} x {b} exceeds the limit of {limit} {unit} ({rows * cols} {unit}; "
            f"set {env} to raise it)",
        )


def validate_window(window: int) -> int:
    """``window`` as int if it is an odd positive integer (at most ``2**31 - 1``: a box wider than the
    map is clipped to it, so no larger window means anything), else an :class:`InvalidParameterError`."""
    is_int = isinstance(window, (int, np.integer)) and not isinstance(window, bool)
    if not is_int or window <= 0 or window % 2 == 0:
        raise InvalidParameterError(f"density window must be an odd positive integer, got {shorten(window)}")
    if window > 2**31 - 1:
        raise InvalidParameterError(f"density window must be at most 2147483647, got {window}")
    return int(window)


@dataclass(frozen=True, eq=False)
class GridMap:
    """A static occupancy grid.

    Attributes:
        occupied: bool array ``(rows, cols)``, True where a cell is blocked. Stored read-only.
        resolution_m: edge length of one cell in metres.
        origin_xy_m: world ``(x, y)`` in metres of the grid's lower-left corner.
        name: a label for reports and figures.
        unknown: optional bool array of the same shape, True where the map's source did not know
            the cell (a ROS map's unknown pixels). It only records the source's third class:
            planning and every other layer use ``occupied`` alone, which already holds the reader's
            choice for those cells (``unknown="occupied"`` or ``"free"``). ``None`` (the default)
            means every cell is known; an all-False mask is stored as ``None``. Stored read-only.
            A cell's class is unknown if ``unknown`` says so, else occupied or free.

    Derived grids (:meth:`with_occupied`, :meth:`inflated`) keep a cell unknown only where they
    leave its occupancy as it was: a cell the derivation blocks or frees has been decided.
    """

    occupied: np.ndarray
    resolution_m: float = 0.2
    origin_xy_m: tuple[float, float] = (0.0, 0.0)
    name: str = ""
    unknown: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise InvalidParameterError(f"occupancy must be a non-empty 2-D array, got shape {occ.shape}")
        occ = np.ascontiguousarray(occ, dtype=bool).copy()
        occ.setflags(write=False)
        object.__setattr__(self, "occupied", occ)
        object.__setattr__(self, "resolution_m", check_positive("resolution_m", self.resolution_m))
        ox, oy = (float(v) for v in self.origin_xy_m)
        if not (np.isfinite(ox) and np.isfinite(oy)):
            raise InvalidParameterError(f"origin_xy_m must be finite, got {self.origin_xy_m!r}")
        object.__setattr__(self, "origin_xy_m", (ox, oy))
        if self.unknown is not None:
            unk = np.asarray(self.unknown)
            if unk.shape != occ.shape:
                raise InvalidParameterError(
                    f"unknown mask must have the occupancy's shape {occ.shape}, got {unk.shape}"
                )
            if unk.dtype != bool:
                raise InvalidParameterError(f"unknown mask must be a bool array, got dtype {unk.dtype}")
            stored: np.ndarray | None = None  # an all-False mask is stored as None
            if unk.any():
                stored = np.ascontiguousarray(unk).copy()
                stored.setflags(write=False)
            object.__setattr__(self, "unknown", stored)

    def __getstate__(self) -> dict:
        # the derived arrays travel with the map; the search workspaces (keyed by a thread's
        # identity, an int) do not: they belong to one thread of this process
        state = dict(self.__dict__)
        state["_cache"] = {k: v for k, v in self._cache.items() if not isinstance(k, int)}
        return state

    def __setstate__(self, state: dict) -> None:
        # pickle restores arrays writeable: make them read-only again, as __post_init__ does
        # (a pickle written before the ``unknown`` field existed has no such key: all known)
        state = dict(state)
        state.setdefault("unknown", None)
        state.setdefault("_cache", {})
        for key in ("occupied", "unknown"):
            a = state.get(key)
            if isinstance(a, np.ndarray):
                a.setflags(write=False)
        self.__dict__.update(state)

    @property
    def has_unknown(self) -> bool:
        """Whether some cell is unknown (``unknown`` is not None)."""
        return self.unknown is not None

    def cell_classes(self) -> np.ndarray:
        """Per cell: 0 free, 1 occupied, -1 unknown (int8, a new array).

        >>> g = GridMap(np.array([[True, False, True]]), unknown=np.array([[False, False, True]]))
        >>> g.cell_classes().tolist()
        [[1, 0, -1]]
        """
        out = self.occupied.astype(np.int8)
        if self.unknown is not None:
            out[self.unknown] = -1
        return out

    # ----------------------------------------------------------------- shape
    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape  # type: ignore[return-value]

    @property
    def rows(self) -> int:
        return self.occupied.shape[0]

    @property
    def cols(self) -> int:
        return self.occupied.shape[1]

    @property
    def size_m(self) -> tuple[float, float]:
        """World extent ``(width_m, height_m)``."""
        return self.cols * self.resolution_m, self.rows * self.resolution_m

    def in_bounds(self, cell) -> bool:
        r, c = int(cell[0]), int(cell[1])
        return 0 <= r < self.rows and 0 <= c < self.cols

    def is_free(self, cell) -> bool:
        return self.in_bounds(cell) and not self.occupied[int(cell[0]), int(cell[1])]

    def check_free(self, cell, what: str = "cell") -> tuple[int, int]:
        """``cell`` as an int tuple, or a :class:`QueryError` saying why it cannot be used."""
        try:
            r, c = int(cell[0]), int(cell[1])
        except (TypeError, ValueError, IndexError):
            raise QueryError(f"{what} must be a (row, col) pair of integers, got {cell!r}") from None
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            raise QueryError(
                f"{what} (row {r}, col {c}) is outside the {self.rows} x {self.cols} map{self._label()}"
            )
        if self.occupied[r, c]:
            raise QueryError(f"{what} (row {r}, col {c}) is in an obstacle{self._label()}")
        return r, c

    def _label(self) -> str:
        return f" '{self.name}'" if self.name else ""

    # ------------------------------------------------------- cells <-> metres
    def cell_to_world(self, cells) -> np.ndarray:
        """Centres ``(x, y)`` in metres of cells ``(row, col)``; accepts ``(2,)`` or ``(n, 2)``."""
        rc = np.asarray(cells, dtype=float)
        r, c = rc[..., 0], rc[..., 1]
        x = self.origin_xy_m[0] + (c + 0.5) * self.resolution_m
        y = self.origin_xy_m[1] + (self.rows - r - 0.5) * self.resolution_m
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, xy) -> np.ndarray:
        """Cells ``(row, col)`` (int) containing world points ``(x, y)``; may lie outside the map.

        ROS costmap_2d's ``worldToMap`` exactly: ``mx = floor((x - ox) / res)``,
        ``my = floor((y - oy) / res)``, and since GridMap row 0 is the top,
        ``row = rows - 1 - my``, ``col = mx``. A point on a cell edge belongs to the cell above
        and to the right of it (the cell whose lower-left corner it is), so ``y`` exactly on the
        map's lower edge is in the bottom row. Points beyond about 4.6e18 cells are clipped there
        (still outside the map).

        >>> g = GridMap(np.zeros((4, 3), dtype=bool), 0.5, (-1.0, 2.0))
        >>> g.world_to_cell((-1.0, 2.0)).tolist()       # the lower-left corner: bottom row, col 0
        [3, 0]
        >>> g.world_to_cell([(0.49, 3.0), (0.5, 4.0)]).tolist()
        [[1, 2], [-1, 3]]
        """
        p = np.asarray(xy, dtype=float)
        mx = np.floor((p[..., 0] - self.origin_xy_m[0]) / self.resolution_m)
        my = np.floor((p[..., 1] - self.origin_xy_m[1]) / self.resolution_m)
        cells = np.stack([(self.rows - 1) - my, mx], axis=-1)
        return np.clip(cells, -(2.0**62), 2.0**62).astype(np.int64)

    def world_to_grid_float(self, xy) -> np.ndarray:
        """Continuous grid coordinates ``(row, col)`` of world points: ``col = (x - ox) / res``,
        ``row = rows - (y - oy) / res`` (0 at the top edge). Inside the map, cell ``(r, c)`` spans
        rows ``(r, r + 1]`` and cols ``[c, c + 1)``; on an edge :meth:`world_to_cell` decides."""
        p = np.asarray(xy, dtype=float)
        fc = (p[..., 0] - self.origin_xy_m[0]) / self.resolution_m
        fr = self.rows - (p[..., 1] - self.origin_xy_m[1]) / self.resolution_m
        return np.stack([fr, fc], axis=-1)

    def extent_m(self) -> tuple[float, float, float, float]:
        """``(left, right, bottom, top)`` in metres, for ``imshow(extent=...)`` with origin 'upper'."""
        ox, oy = self.origin_xy_m
        w, h = self.size_m
        return ox, ox + w, oy, oy + h

    # ---------------------------------------------------------- derived maps
    def density(self, window: int = 5, outside: str = "occupied") -> np.ndarray:
        """Local obstacle density rho: share of occupied cells in the ``window`` x ``window`` box.

        ``outside="occupied"`` counts cells beyond the map edge as occupied (the edge is a wall);
        ``outside="ignore"`` divides by the number of in-map cells instead. O(rows x cols) by a
        summed-area table, computed once per (window, outside) and cached. Read-only float64.
        Memory does not depend on ``window``: the boxes are clipped to the map and the cells
        beyond the edge are counted, not padded, so any odd window costs about 40 bytes a cell at peak.
        """
        window = validate_window(window)
        if outside not in ("occupied", "ignore"):
            raise InvalidParameterError(f"outside must be 'occupied' or 'ignore', got {outside!r}")
        key = ("density", window, outside)
        if key not in self._cache:
            counts, inside = _clipped_box_counts(self.occupied, window)
            if outside == "occupied":
                area = window * window
                if area < 2**62:  # exact in int64: the same value as counting a padded border
                    rho = (counts + (area - inside)) / float(area)
                else:
                    rho = (counts + (float(area) - inside)) / float(area)
            else:
                rho = counts / inside
            rho = np.ascontiguousarray(rho, dtype=np.float64)
            rho.setflags(write=False)
            self._cache[key] = rho
        return self._cache[key]

    def density_at(self, xy, window: int = 5) -> float:
        """The local obstacle density rho (:meth:`density`) at the cell holding world point ``xy``;
        1 outside the map (the edge is a wall). The one per-step density lookup of the navigation
        stack (the waypoint strategy and the weight policy read the same value).

        >>> g = GridMap(np.eye(5, dtype=bool), 1.0)
        >>> g.density_at((2.5, 2.5), 3), g.density_at((-1.0, 2.5))
        (0.3333333333333333, 1.0)
        """
        r, c = (int(v) for v in self.world_to_cell(xy))
        if 0 <= r < self.rows and 0 <= c < self.cols:
            rho = self._cache.get(("density", window, "occupied"))  # per step: skip the checks once built
            return float((self.density(window) if rho is None else rho)[r, c])
        return 1.0

    def distance_field_m(self) -> np.ndarray:
        """Euclidean distance in metres from each cell centre to the nearest occupied cell centre.

        0 on occupied cells; ``inf`` everywhere if the map has no obstacle. Cached, read-only.
        """
        if "edt" not in self._cache:
            if not self.occupied.any():
                d = np.full(self.shape, np.inf)
            else:
                from scipy import ndimage  # lazy: planning needs no scipy (about 12 MB of RSS)
                d = ndimage.distance_transform_edt(~self.occupied) * self.resolution_m
            d.setflags(write=False)
            self._cache["edt"] = d
        return self._cache["edt"]

    def nearest_occupied(self) -> np.ndarray:
        """For each cell, ``(row, col)`` of the nearest occupied cell (by centre distance).

        Shape ``(2, rows, cols)`` int; undefined (-1) if the map has no obstacle. Cached.
        """
        if "nearest" not in self._cache:
            if not self.occupied.any():
                idx = np.full((2, *self.shape), -1, dtype=np.int64)
            else:
                from scipy import ndimage  # lazy: planning needs no scipy (about 12 MB of RSS)
                _, idx = ndimage.distance_transform_edt(~self.occupied, return_indices=True)
                idx = idx.astype(np.int64)
            idx.setflags(write=False)
            self._cache["nearest"] = idx
        return self._cache["nearest"]

    def inflated(self, radius_m: float) -> GridMap:
        """The configuration-space grid of a disc robot of ``radius_m``: every cell whose centre lies
        closer than ``radius_m`` to an occupied cell's square (or to the map edge) is occupied.

        A robot centred on a free cell of the result does not overlap an obstacle. Exact: the
        distance from a centre to the square ``(dr, dc)`` cells away is
        ``hypot(max(|dr| - 1/2, 0), max(|dc| - 1/2, 0))`` cells, so this is a binary dilation with
        that footprint. O(cells x footprint); cached per radius.
        """
        radius_m = check_non_negative("inflation radius_m", radius_m)
        if radius_m == 0:
            return self  # not cached: the grid holding itself would be a reference cycle
        key = ("inflated", radius_m)
        if key not in self._cache:
            k = int(np.ceil(radius_m / self.resolution_m + 0.5))
            d = np.maximum(np.abs(np.arange(-k, k + 1)) - 0.5, 0.0)
            foot = np.hypot(d[:, None], d[None, :]) * self.resolution_m < radius_m
            padded = np.pad(self.occupied, k, constant_values=True)
            from scipy import ndimage  # lazy: planning needs no scipy (about 12 MB of RSS)
            occ = ndimage.binary_dilation(padded, structure=foot)[k:-k, k:-k]
            self._cache[key] = self.with_occupied(occ | self.occupied)
        return self._cache[key]

    def with_occupied(self, occupied: np.ndarray, name: str | None = None) -> GridMap:
        """A copy with another occupancy array (same resolution and origin).

        The unknown mask is kept where ``occupied`` equals this grid's occupancy (a cell blocked or
        freed by the change is no longer unknown); another shape drops it.
        """
        unknown = None
        if self.unknown is not None:
            occ = np.asarray(occupied)
            if occ.shape == self.occupied.shape:
                unknown = self.unknown & (occ.astype(bool, copy=False) == self.occupied)
        return GridMap(occupied, self.resolution_m, self.origin_xy_m, self.name if name is None else name,
                       unknown)

    def with_marks(self, cells) -> MarkedGrid:
        """This map with the cells ``cells`` ``(k, 2)`` (row, col) also occupied: what a robot's
        sensors saw that the map does not have (:class:`MarkedGrid`).

        >>> g = GridMap(np.zeros((3, 4), dtype=bool), 1.0)
        >>> m = g.with_marks([(1, 2)])
        >>> int(m.occupied.sum()), m.base is g, m.marks_xy_m.tolist()
        (1, True, [[2.5, 1.5]])
        """
        base = self.base if isinstance(self, MarkedGrid) else self
        assert base is not None  # a MarkedGrid always has its base
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        inside = (c[:, 0] >= 0) & (c[:, 0] < base.rows) & (c[:, 1] >= 0) & (c[:, 1] < base.cols)
        c = c[inside]
        c = c[~base.occupied[c[:, 0], c[:, 1]]] if len(c) else c
        occ = base.occupied.copy()
        occ[c[:, 0], c[:, 1]] = True
        return MarkedGrid(occ, base.resolution_m, base.origin_xy_m, base.name, base.unknown, base=base,
                          marks=c)


@dataclass(frozen=True, eq=False)
class MarkedGrid(GridMap):
    """A map with cells marked occupied that it does not have -- obstacles a robot's sensors saw
    (:meth:`GridMap.with_marks`). Its ``occupied`` is the base's plus the marks, so planning on it
    goes round them; the distance functions (:mod:`homenav.maps.distance`) measure to the base's
    obstacles through the base's (cached) index and to the marks' squares directly, so a new set of
    marks costs no index rebuild.

    Attributes:
        base: the map without the marks.
        marks: ``(k, 2)`` int (row, col) of the marked cells, none of them occupied on ``base``.
    """

    base: GridMap | None = None
    marks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.base, GridMap) or self.base.shape != self.shape:
            raise InvalidParameterError("a MarkedGrid needs its base map, of the same shape")
        m = np.ascontiguousarray(self.marks, dtype=np.int64).reshape(-1, 2)
        m.setflags(write=False)
        object.__setattr__(self, "marks", m)

    @property
    def marks_xy_m(self) -> np.ndarray:
        """``(k, 2)`` the marked cells' centres in world metres."""
        if "marks_xy" not in self._cache:
            xy = np.ascontiguousarray(self.cell_to_world(self.marks).reshape(-1, 2), dtype=np.float64)
            xy.setflags(write=False)
            self._cache["marks_xy"] = xy
        return self._cache["marks_xy"]


def _clipped_box_counts(occupied: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """Per cell: occupied cells and in-map cells of the ``window`` x ``window`` box centred on it
    (int64 arrays). One summed-area table, indexed at the clipped box corners."""
    rows, cols = occupied.shape
    k = min(window // 2, rows + cols)  # a box reaching past the map on all sides stays clipped there
    s = np.zeros((rows + 1, cols + 1), dtype=np.int64)
    np.cumsum(np.cumsum(occupied, axis=0, dtype=np.int64), axis=1, out=s[1:, 1:])
    r = np.arange(rows)
    c = np.arange(cols)
    r0, r1 = np.clip(r - k, 0, rows), np.clip(r + k + 1, 0, rows)
    c0, c1 = np.clip(c - k, 0, cols), np.clip(c + k + 1, 0, cols)
    counts = s[np.ix_(r1, c1)]
    counts -= s[np.ix_(r0, c1)]
    counts -= s[np.ix_(r1, c0)]
    counts += s[np.ix_(r0, c0)]
    inside = (r1 - r0)[:, None] * (c1 - c0)[None, :]
    return counts, inside
