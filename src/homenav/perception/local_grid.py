"""A rolling local obstacle grid, as Nav2's obstacle layer: marking and ray-trace clearing.

What it computes: a square window of the static map's own cells (same resolution and alignment,
so merging is cell-exact) centred on the robot's cell and moved with it in whole cells (cells that
stay inside keep their state, cells that enter start unknown, cells that leave are forgotten, as a
rolling costmap does). Each scan, seen from the robot's (estimated) pose, updates it:

* **marking** -- a return within ``obstacle_range_m`` marks its *end cell*: the cell of the
  reading's point, or the next cell along the beam if the point lies within the face tolerance
  ``face_tolerance_m + face_tolerance_fraction * range`` of the boundary where the beam leaves its
  cell and nearer to that boundary than to the one where it entered. (An obstacle's surface lies
  on a cell face here and a noisy reading falls on either side of it: the short readings must not
  mark the free cell in front of the face, and a reading just past a face, whose beam would leave
  the cell through a corner soon after, must not be pushed into the free cell beside it.) A
  return is *not* marked if it lies within ``static_tolerance_m + static_tolerance_fraction *
  range`` of a static obstacle of the map (the map explains it, the merge adds the wall anyway,
  and a noisy reading short of a wall must not grow it), or if the caller excludes it (returns it
  attributes to tracked movers, so people are not burnt into the map);
* **clearing** -- every beam clears the cells it enters before its end cell (an Amanatides-Woo
  traversal of the window: the cells whose squares the beam crosses, in order), those it enters
  more than the face tolerance short of its reading (a reading may lie that far past the face it
  hit: the cell it overshot through is not free), at most up to ``raytrace_range_m``. A beam with
  no return clears up to ``raytrace_range_m`` only if ``clear_no_return`` (as Nav2's
  ``inf_is_valid``: nothing within the sensor's range), and then only cells no return ended in
  this scan (the vote below counts its passes as none), so that a dropout does not clear a box.
  So a mover's trail is cleared as soon as beams pass through where it was.

The rule per cell and scan (clamped log-odds, the occupancy-grid update of Thrun et al. section
9.2 with OctoMap's clamping; the scan's beams vote): a cell the scan touched whose returns end in
it no more often than returning beams pass through it loses ``miss_log_odds``; one they end in
more often gains ``hit_log_odds`` if a markable return ends there, and otherwise keeps its value
(a return beyond ``obstacle_range_m``, one the map explains or one the caller excludes is evidence
against clearing, not for marking); the result is clamped to ``[min_log_odds, max_log_odds]``.
(No beam passes through a truly occupied cell, bar a reading long by more than the tolerance; the
cell in front of a face is passed by the face's other beams, so the vote keeps its few short
readings from marking it.) A cell is believed occupied while its log-odds exceed
``occupied_above``; new cells start at 0 (unknown). With the defaults (0.85, 0.4, [-2, 2], 1.0)
two marking scans in a row mark an unknown cell (a single spurious return never does); a cell
marked for a while clears after 3 scans through it; a cell seen free for a while needs 4 marking
scans in a row. A box that stays is marked by every scan and stays marked; the marks of a mover
that left clear within a few scans.

Limits: where the range sigma approaches the cell size (LDS-01 beyond about 2 m on a 5 cm grid) a
face's cells and the cells in front of it are told apart by the vote only: a cell next to a face,
or just beyond a corner cell a reading overshot, is marked now and then (the defaults keep the
face marked rather than keep its neighbours free). Without ``clear_no_return``, where nothing lies
within the sensor's range behind a mover its trail is not cleared (no beam returns through it).

:meth:`LocalGrid.merged` is the static map with the local marks added (never removing a static
wall): what the planner and the costmap critic read.

Complexity: O(cells crossed) per beam (at most the window's half-diagonal), O(touched cells) for
the update; moving the window is O(window). The compiled kernel :func:`_update_kernel` has the
plain-Python reference :func:`update_window_reference` beside it; the tests check they agree.

References: E. Marder-Eppstein et al., "The Office Marathon", ICRA 2010 (costmap_2d's obstacle
layer: marking and clearing); S. Macenski et al., "The Marathon 2", IROS 2020 (Nav2); A. Amanatides
and A. Woo, "A fast voxel traversal algorithm for ray tracing", Eurographics 1987; S. Thrun,
W. Burgard, D. Fox, *Probabilistic Robotics*, MIT Press 2005, section 9.2; A. Hornung et al.,
"OctoMap", Autonomous Robots 34(3), 2013 (clamping thresholds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from homenav.errors import InvalidParameterError, shorten
from homenav.maps.distance import static_clearance_many
from homenav.maps.grid import GridMap
from homenav.perception._common import as_pose, check_field
from homenav.perception.lidar import Scan

__all__ = ["LocalGrid", "LocalGridConfig", "update_window_reference"]


@dataclass(frozen=True)
class LocalGridConfig:
    """Parameters of the rolling local grid (metres; log-odds in nats).

    Attributes
    ----------
    size_m : float
        Edge of the square window, in [0.5, 50]; rounded to an odd number of cells (at least 3)
        so that the robot's cell is the centre.
    obstacle_range_m : float
        Returns up to this range mark, in (0, 100] (Nav2's ``obstacle_max_range``, default 2.5).
    raytrace_range_m : float
        Beams clear up to this range, in (0, 100] (Nav2's ``raytrace_max_range``, default 3.0).
    clear_no_return : bool
        Whether a beam with no return clears up to ``raytrace_range_m``.
    face_tolerance_m, face_tolerance_fraction : float
        The band ``face_tolerance_m + face_tolerance_fraction * range`` around a reading where the
        face it hit may lie (about two range sigmas): a reading this close to the boundary where
        its beam leaves its cell (and nearer to it than to the entry boundary) ends in the next
        cell, and its beam clears only the cells it enters this far short of the reading. In
        [0, 0.5] each. Wider keeps a noisy face marked, narrower keeps the cell in front of it
        unmarked: with a range sigma near the cell size not both (the defaults keep the face).
    static_tolerance_m, static_tolerance_fraction : float
        A return within ``static_tolerance_m + static_tolerance_fraction * range`` of a static
        obstacle is the map's and does not mark; in [0, 1] and [0, 0.5] (the fraction: about three
        times the sensor's proportional range sigma). Both 0 marks every return.
    hit_log_odds, miss_log_odds : float
        Added when a scan marks a cell / subtracted when it only clears it, each in (0, 10].
    min_log_odds, max_log_odds : float
        The clamp, in [-20, 0) and (0, 20].
    occupied_above : float
        A cell is occupied while its log-odds exceed this, in [min_log_odds, max_log_odds); the
        default 1.0 takes two marking scans from unknown.

    Examples
    --------
    >>> LocalGridConfig().size_m
    6.0
    >>> LocalGridConfig(miss_log_odds=0.0)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: LocalGridConfig.miss_log_odds must be in (0, 10], got 0.0
    """

    size_m: float = 6.0
    obstacle_range_m: float = 2.5
    raytrace_range_m: float = 3.0
    clear_no_return: bool = False
    face_tolerance_m: float = 0.05
    face_tolerance_fraction: float = 0.02
    static_tolerance_m: float = 0.05
    static_tolerance_fraction: float = 0.05
    hit_log_odds: float = 0.85
    miss_log_odds: float = 0.4
    min_log_odds: float = -2.0
    max_log_odds: float = 2.0
    occupied_above: float = 1.0

    def __post_init__(self) -> None:
        own = "LocalGridConfig"
        spec = {
            "size_m": (0.5, 50.0, False, False),
            "obstacle_range_m": (0.0, 100.0, True, False),
            "raytrace_range_m": (0.0, 100.0, True, False),
            "face_tolerance_m": (0.0, 0.5, False, False),
            "face_tolerance_fraction": (0.0, 0.5, False, False),
            "static_tolerance_m": (0.0, 1.0, False, False),
            "static_tolerance_fraction": (0.0, 0.5, False, False),
            "hit_log_odds": (0.0, 10.0, True, False),
            "miss_log_odds": (0.0, 10.0, True, False),
            "min_log_odds": (-20.0, 0.0, False, True),
            "max_log_odds": (0.0, 20.0, True, False),
        }
        for name, (lo, hi, lo_open, hi_open) in spec.items():
            value = check_field(own, name, getattr(self, name), lo, hi, lo_open, hi_open)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "occupied_above", check_field(
            own, "occupied_above", self.occupied_above, self.min_log_odds, self.max_log_odds, hi_open=True))
        if not isinstance(self.clear_no_return, bool):
            raise InvalidParameterError(
                f"{own}.clear_no_return must be a bool, got {shorten(self.clear_no_return)}")


@numba.njit(cache=True, inline="always")
def _end_cell(x, y, dx, dy, r, ox, oy, res, tol):  # pragma: no cover - compiled
    """The cell ``(cx, cy)`` (column, row from the bottom) a reading at range ``r`` ends in: the
    reading's own cell, or the next one along the beam if the reading lies within ``tol`` of the
    boundary where the beam leaves its cell and nearer to it than to the one where it entered."""
    px = x + r * dx
    py = y + r * dy
    cx = int(math.floor((px - ox) / res))
    cy = int(math.floor((py - oy) / res))
    exit_x = np.inf
    entry_x = np.inf
    if dx > 0.0:
        exit_x = ((cx + 1) * res + ox - px) / dx
        entry_x = (px - (cx * res + ox)) / dx
    elif dx < 0.0:
        exit_x = (cx * res + ox - px) / dx
        entry_x = (px - ((cx + 1) * res + ox)) / dx
    exit_y = np.inf
    entry_y = np.inf
    if dy > 0.0:
        exit_y = ((cy + 1) * res + oy - py) / dy
        entry_y = (py - (cy * res + oy)) / dy
    elif dy < 0.0:
        exit_y = (cy * res + oy - py) / dy
        entry_y = (py - ((cy + 1) * res + oy)) / dy
    t_exit = min(exit_x, exit_y)
    if t_exit < tol and t_exit < min(entry_x, entry_y):
        if exit_x < exit_y:
            cx += 1 if dx > 0.0 else -1
        else:
            cy += 1 if dy > 0.0 else -1
    return cx, cy


@numba.njit(cache=True)
def _update_kernel(logodds, ends, flags, passes, touched, r0, c0, rows, res, ox, oy, x, y, dxs, dys, ranges,
                   limit_r, mark, tol, hit, miss, lo, hi):  # pragma: no cover - compiled
    """One scan's marks and clears on the window ``logodds`` (see :func:`update_window_reference`)."""
    n_r, n_c = logodds.shape
    fx = (x - ox) / res
    fy = (y - oy) / res
    n_touched = 0
    for k in range(dxs.shape[0]):
        dx = dxs[k]
        dy = dys[k]
        ecx = -(1 << 62)
        ecy = -(1 << 62)
        if ranges[k] < np.inf:
            ecx, ecy = _end_cell(x, y, dx, dy, ranges[k], ox, oy, res, tol[k])
            i = rows - 1 - ecy - r0
            j = ecx - c0
            if 0 <= i < n_r and 0 <= j < n_c:
                if flags[i, j] == 0:
                    touched[n_touched] = i * n_c + j
                    n_touched += 1
                ends[i, j] += 1
                flags[i, j] |= 3 if mark[k] else 1
        if not limit_r[k] > 0.0:
            continue
        returned = ranges[k] < np.inf
        cx = int(math.floor(fx))
        cy = int(math.floor(fy))
        if dx > 0.0:
            step_x = 1
            t_x = ((cx + 1) - fx) * res / dx
            dt_x = res / dx
        elif dx < 0.0:
            step_x = -1
            t_x = (cx - fx) * res / dx
            dt_x = -res / dx
        else:
            step_x = 0
            t_x = np.inf
            dt_x = np.inf
        if dy > 0.0:
            step_y = 1
            t_y = ((cy + 1) - fy) * res / dy
            dt_y = res / dy
        elif dy < 0.0:
            step_y = -1
            t_y = (cy - fy) * res / dy
            dt_y = -res / dy
        else:
            step_y = 0
            t_y = np.inf
            dt_y = np.inf
        while True:
            if cx == ecx and cy == ecy:
                break
            i = rows - 1 - cy - r0
            j = cx - c0
            if not (0 <= i < n_r and 0 <= j < n_c):
                break
            if flags[i, j] == 0:
                touched[n_touched] = i * n_c + j
                n_touched += 1
                flags[i, j] = 1
            if returned:
                passes[i, j] += 1
            if t_x < t_y:
                if t_x >= limit_r[k]:
                    break
                cx += step_x
                t_x += dt_x
            else:
                if t_y >= limit_r[k]:
                    break
                cy += step_y
                t_y += dt_y
    for m in range(n_touched):
        i = touched[m] // n_c
        j = touched[m] % n_c
        if ends[i, j] <= passes[i, j]:
            logodds[i, j] = max(logodds[i, j] - miss, lo)
        elif flags[i, j] & 2:
            logodds[i, j] = min(logodds[i, j] + hit, hi)
        ends[i, j] = 0
        flags[i, j] = 0
        passes[i, j] = 0


def _end_cell_reference(x: float, y: float, dx: float, dy: float, r: float, ox: float, oy: float, res: float,
                        tol: float) -> tuple[int, int]:
    px, py = x + r * dx, y + r * dy
    cx, cy = math.floor((px - ox) / res), math.floor((py - oy) / res)

    def along(d: float, p: float, c: int, o: float) -> tuple[float, float]:
        # distances along the beam from the reading to the cell's boundaries ahead and behind it
        if d > 0:
            return ((c + 1) * res + o - p) / d, (p - (c * res + o)) / d
        if d < 0:
            return (c * res + o - p) / d, (p - ((c + 1) * res + o)) / d
        return math.inf, math.inf

    exit_x, entry_x = along(dx, px, cx, ox)
    exit_y, entry_y = along(dy, py, cy, oy)
    t_exit = min(exit_x, exit_y)
    if t_exit < tol and t_exit < min(entry_x, entry_y):
        if exit_x < exit_y:
            cx += 1 if dx > 0 else -1
        else:
            cy += 1 if dy > 0 else -1
    return cx, cy


def update_window_reference(logodds: np.ndarray, r0: int, c0: int, rows: int, res: float, ox: float,
                            oy: float, x: float, y: float, dxs, dys, ranges, limit_r, mark, tol,
                            hit: float, miss: float, lo: float, hi: float) -> None:
    """Plain-Python reference of the compiled window update (same arguments, ``logodds`` in place).

    Per beam ``k`` with unit direction ``(dxs[k], dys[k])`` from ``(x, y)`` and reading
    ``ranges[k]`` (``inf``: none): its *end cell* is the map cell of the reading's point, or the
    next cell along the beam if the point lies within ``tol`` of the boundary where the beam leaves
    its cell and nearer to that boundary than to the one where the beam entered (the face the
    reading fell short of). The end cell counts an end, and is marked if ``mark[k]``. Walking the
    cells the beam enters, in order, from the robot's cell: stop at the end cell, on leaving the
    window, or before entering a cell at a beam parameter ``>= limit_r[k]``; every other cell walked
    counts a pass if the beam returned (else it is only touched).
    Window cell ``(i, j)`` is map cell ``(r0 + i, c0 + j)``; map rows count from the top
    (``rows`` of them), so a point's row is ``rows - 1 - floor((y - oy) / res)``. Then each cell
    touched with no more ends than passes moves by ``-miss``; one with more ends than passes moves
    by ``+hit`` if marked, else keeps its value; all clamped to ``[lo, hi]``.

    Examples
    --------
    >>> L = np.zeros((3, 5))
    >>> update_window_reference(L, 0, 0, 3, 1.0, 0.0, 0.0, 0.5, 1.5, [1.0], [0.0], [3.0], [2.9], [True],
    ...                         [0.1], 0.85, 0.4, -2.0, 2.0)
    >>> L.tolist()          # a beam east along the middle row: three cells cleared, the fourth hit
    [[0.0, 0.0, 0.0, 0.0, 0.0], [-0.4, -0.4, -0.4, 0.85, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0]]
    """
    n_r, n_c = logodds.shape
    fx = (x - ox) / res
    fy = (y - oy) / res
    ends: dict[tuple[int, int], int] = {}
    marked: set[tuple[int, int]] = set()
    passes: dict[tuple[int, int], int] = {}  # by beams that returned
    voids: set[tuple[int, int]] = set()  # walked by beams that did not

    def window(cx: int, cy: int) -> tuple[int, int] | None:
        i, j = rows - 1 - cy - r0, cx - c0
        return (i, j) if 0 <= i < n_r and 0 <= j < n_c else None

    for k in range(len(dxs)):
        dx, dy = float(dxs[k]), float(dys[k])
        end = None
        if math.isfinite(ranges[k]):
            end = _end_cell_reference(x, y, dx, dy, float(ranges[k]), ox, oy, res, float(tol[k]))
            cell = window(*end)
            if cell is not None:
                ends[cell] = ends.get(cell, 0) + 1
                if mark[k]:
                    marked.add(cell)
        if not limit_r[k] > 0.0:
            continue
        cx, cy = math.floor(fx), math.floor(fy)
        # the beam parameter (metres) where it crosses the next column / row boundary, and per cell
        sx = 1 if dx > 0 else (-1 if dx < 0 else 0)
        sy = 1 if dy > 0 else (-1 if dy < 0 else 0)
        t_x = ((cx + 1 - fx) if sx > 0 else (cx - fx)) * res / dx if sx else math.inf
        t_y = ((cy + 1 - fy) if sy > 0 else (cy - fy)) * res / dy if sy else math.inf
        dt_x = (res / dx if sx > 0 else -res / dx) if sx else math.inf
        dt_y = (res / dy if sy > 0 else -res / dy) if sy else math.inf
        while (cx, cy) != end:
            cell = window(cx, cy)
            if cell is None:
                break
            if end is not None:
                passes[cell] = passes.get(cell, 0) + 1
            else:
                voids.add(cell)
            if t_x < t_y:
                if t_x >= limit_r[k]:
                    break
                cx, t_x = cx + sx, t_x + dt_x
            else:
                if t_y >= limit_r[k]:
                    break
                cy, t_y = cy + sy, t_y + dt_y
    for cell in set(ends) | set(passes) | voids:
        if ends.get(cell, 0) <= passes.get(cell, 0):
            logodds[cell] = max(logodds[cell] - miss, lo)
        elif cell in marked:
            logodds[cell] = min(logodds[cell] + hit, hi)


class LocalGrid:
    """The rolling obstacle window over ``static_grid``'s cells (module docstring).

    Parameters
    ----------
    static_grid : GridMap
        The map: the window's cells are its cells; its obstacles explain returns near them.
    config : LocalGridConfig, optional
    reference : bool
        Run the plain-Python reference instead of the compiled kernel (for the tests).

    Examples
    --------
    >>> from homenav.perception.lidar import Lidar
    >>> occ = np.zeros((30, 30), dtype=bool); occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    >>> static = GridMap(occ, 0.1)
    >>> world = static.with_occupied(occ | (np.arange(30)[:, None] // 2 == 7) & (np.arange(30) // 2 == 10))
    >>> local = LocalGrid(static, LocalGridConfig(size_m=2.1))
    >>> scan = Lidar("ideal", rng=0).scan(world, (1.5, 1.5, 0.0))
    >>> local.update(scan, (1.5, 1.5, 0.0))
    >>> len(local.observed_occupied())              # one scan is not enough to mark a cell
    0
    >>> local.update(scan, (1.5, 1.5, 0.0))
    >>> local.observed_occupied().tolist()          # the unmapped 2 x 2 box's face seen twice
    [[14, 20], [15, 20]]
    >>> bool(local.merged().occupied[14, 20]), bool(static.occupied[14, 20])
    (True, False)
    """

    def __init__(self, static_grid: GridMap, config: LocalGridConfig | None = None, reference: bool = False):
        if not isinstance(static_grid, GridMap):
            raise InvalidParameterError(f"static_grid must be a GridMap, got {shorten(static_grid)}")
        self.grid = static_grid
        self.config = LocalGridConfig() if config is None else config
        if not isinstance(self.config, LocalGridConfig):
            raise InvalidParameterError(f"config must be a LocalGridConfig, got {shorten(config)}")
        self.reference = bool(reference)
        n = max(3, int(round(self.config.size_m / static_grid.resolution_m)))
        n += 1 - n % 2
        self._logodds = np.zeros((n, n))
        self._ends = np.zeros((n, n), dtype=np.int32)
        self._flags = np.zeros((n, n), dtype=np.int8)
        self._passes = np.zeros((n, n), dtype=np.int32)
        self._touched = np.zeros(n * n, dtype=np.int64)
        self._origin: tuple[int, int] | None = None

    # ------------------------------------------------------------------ state
    @property
    def shape(self) -> tuple[int, int]:
        """The window's ``(rows, cols)`` in cells (odd, square)."""
        return self._logodds.shape  # type: ignore[return-value]

    @property
    def window_origin_cell(self) -> tuple[int, int] | None:
        """The map cell ``(row, col)`` of the window's cell ``(0, 0)``; None before the first update."""
        return self._origin

    @property
    def log_odds(self) -> np.ndarray:
        """A copy of the window's log-odds (window cell ``(i, j)`` is map cell origin + ``(i, j)``)."""
        return self._logodds.copy()

    def reset(self) -> None:
        """Forget every observation."""
        self._logodds[:] = 0.0
        self._origin = None

    def window_occupied(self) -> np.ndarray:
        """``(rows, cols)`` bool: the window's cells believed occupied now."""
        return self._logodds > self.config.occupied_above

    def observed_occupied(self) -> np.ndarray:
        """The map cells ``(k, 2)`` (row, col; int64, row-major order) believed occupied now.

        Only cells inside the map: a mark beyond the map edge is kept in the window but not listed.
        """
        if self._origin is None:
            return np.zeros((0, 2), dtype=np.int64)
        cells = np.argwhere(self.window_occupied()) + np.array(self._origin)
        rows, cols = self.grid.shape
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < rows) & (cells[:, 1] >= 0) & (cells[:, 1] < cols)
        return cells[inside].astype(np.int64)

    def merged(self, static_grid: GridMap | None = None) -> GridMap:
        """The static map with the local marks added (every static obstacle kept).

        Parameters
        ----------
        static_grid : GridMap, optional
            A grid on the same cells as the one this window was built on (shape, resolution,
            origin); by default that grid itself.

        Returns
        -------
        GridMap
            A new grid (its name, the static one's with ``+local``).

        Raises
        ------
        homenav.errors.InvalidParameterError
            A grid on other cells.
        """
        g = self.grid if static_grid is None else static_grid
        same = isinstance(g, GridMap) and g.shape == self.grid.shape and \
            g.resolution_m == self.grid.resolution_m and g.origin_xy_m == self.grid.origin_xy_m
        if not same:
            raise InvalidParameterError(
                "merged() needs a grid on the local grid's cells (same shape, resolution and origin)")
        occ = g.occupied.copy()
        cells = self.observed_occupied()
        occ[cells[:, 0], cells[:, 1]] = True
        return g.with_occupied(occ, name=f"{g.name}+local" if g.name else "local")

    # ----------------------------------------------------------------- update
    def _recentre(self, x: float, y: float) -> None:
        rc = self.grid.world_to_cell((x, y))
        h = self.shape[0] // 2
        new = (int(rc[0]) - h, int(rc[1]) - h)
        if self._origin is None:
            self._origin = new
            return
        di, dj = new[0] - self._origin[0], new[1] - self._origin[1]
        if di == 0 and dj == 0:
            return
        n = self.shape[0]
        old = self._logodds
        fresh = np.zeros_like(old)
        if abs(di) < n and abs(dj) < n:
            fresh[max(0, -di):n - max(0, di), max(0, -dj):n - max(0, dj)] = \
                old[max(0, di):n - max(0, -di), max(0, dj):n - max(0, -dj)]
        self._logodds = fresh
        self._origin = new

    def update(self, scan: Scan, pose, exclude=None) -> None:
        """Mark and clear from one scan seen from ``pose``.

        Parameters
        ----------
        scan : Scan
            The readings (``+inf`` for no return).
        pose : (x_m, y_m, theta_rad)
            The sensor's pose the robot believes (its estimate); the window recentres on it.
        exclude : array-like of bool, optional
            Returns not to mark (still clearing up to them): one flag per valid return, in the
            order of :meth:`Scan.points_xy_m`, or one per beam.

        Raises
        ------
        homenav.errors.InvalidParameterError
            A non-finite pose, or an ``exclude`` of another length.
        """
        if not isinstance(scan, Scan):
            raise InvalidParameterError(f"scan must be a Scan, got {shorten(scan)}")
        x, y, th = as_pose(pose)
        c = self.config
        r = scan.ranges_m
        valid = np.isfinite(r)
        markable = valid & (r <= c.obstacle_range_m)
        if exclude is not None:
            ex = np.asarray(exclude, dtype=bool).reshape(-1)
            if len(ex) == len(r):
                markable &= ~ex
            elif len(ex) == int(valid.sum()):
                per_beam = np.zeros(len(r), dtype=bool)
                per_beam[valid] = ex
                markable &= ~per_beam
            else:
                raise InvalidParameterError(
                    f"exclude must have one flag per valid return ({int(valid.sum())}) or per beam "
                    f"({len(r)}), got {len(ex)}")
        a = scan.angles_rad + th
        dxs = np.cos(a)
        dys = np.sin(a)
        if (c.static_tolerance_m > 0.0 or c.static_tolerance_fraction > 0.0) and markable.any():
            idx = np.flatnonzero(markable)
            pts = np.stack([x + r[idx] * dxs[idx], y + r[idx] * dys[idx]], axis=1)
            tolerance = c.static_tolerance_m + c.static_tolerance_fraction * r[idx]
            markable[idx[static_clearance_many(self.grid, pts) <= tolerance]] = False
        no_return = c.raytrace_range_m if c.clear_no_return else 0.0
        tol = c.face_tolerance_m + c.face_tolerance_fraction * np.where(valid, r, 0.0)
        limit_r = np.where(valid, np.minimum(r - tol, c.raytrace_range_m), no_return)
        self._recentre(x, y)
        assert self._origin is not None
        r0, c0 = self._origin
        ox, oy = self.grid.origin_xy_m
        args = (r0, c0, self.grid.rows, self.grid.resolution_m, ox, oy, x, y, dxs, dys, r, limit_r, markable,
                tol, c.hit_log_odds, c.miss_log_odds, c.min_log_odds, c.max_log_odds)
        if self.reference:
            update_window_reference(self._logodds, *args)
        else:
            _update_kernel(self._logodds, self._ends, self._flags, self._passes, self._touched, *args)
