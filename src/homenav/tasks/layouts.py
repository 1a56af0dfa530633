"""Seeded home layouts, and seeded queries and obstacle paths on any map (the "beyond one map" runs).

:func:`generate_home` draws a home floor plan on a grid: an outer wall, a corridor across the
house (``corridor_width_cells``, default 3-4 cells), the two sides split recursively into rooms
(binary space partition) by 1-cell walls, every wall given a doorway (``door_width_cells``, default
3-4 cells, i.e. 0.6-0.8 m at 0.2 m), every room touching the corridor given a door onto it, and
furniture rectangles along walls and in the middle of rooms. Default 40 x 40 cells at 0.2 m (an
8 m x 8 m home, like the paper's map); size (at least :data:`MIN_LAYOUT_CELLS` a side) and
resolution are parameters. The amount of furniture is either a count per room
(``furniture_per_room``, the default) or a *clutter level* (``clutter``): the fraction of the map's
cells that furniture covers, placed until it is reached (0 = empty rooms; up to 10 % at 40 x 40
was reached for every seed we tried, higher levels may fall short where more furniture would split
the free space -- :func:`home_layout` reports the fraction reached). Why 3 cells at least:
navigation plans on the map inflated by the robot radius (0.15 m = a 3 x 3 dilation at 0.2 m), which
closes a 2-cell doorway and leaves one cell of a 3-cell one.

Guarantee, on the raw grid and on the planning grid ``grid.inflated(inflation_m)`` alike: the free
space is one connected region under the planners' move rule (8-connected without corner cutting;
the same reachability as 4-connectivity, since a legal diagonal step can always be replaced by its
two orthogonal steps). Later walls avoid the cells in front of doorways; furniture that would split
either grid is not placed; a split that remains gets an extra doorway wide enough for the inflated
grid; pockets that still remain unreachable are filled. So any two free cells of the planning grid
form a reachable navigation query, and any two free cells of the raw grid a reachable search query.

:func:`choose_queries` draws seeded start/goal pairs from cells free on the planning grid, with room
for the robot, far apart; :func:`crossing_obstacle_paths` lays moving-obstacle segments across a
global path, their ends clear of the walls and, optionally, of the robot's start and goal.

Cost: O(rows x cols) per connectivity check (scipy.ndimage.label / binary_dilation); a 40 x 40
layout takes a few ms.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy import ndimage

from homenav.errors import InvalidParameterError, QueryError
from homenav.maps.distance import points_segment_distance
from homenav.maps.grid import GridMap

_FOUR = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


def free_components(occupied: np.ndarray) -> tuple[np.ndarray, int]:
    """Labels (0 = occupied) of the free space's components under the planners' move rule."""
    return ndimage.label(~np.asarray(occupied, dtype=bool), structure=_FOUR)


def largest_free_component(occupied: np.ndarray) -> np.ndarray:
    """Bool mask of the largest connected free region (all False if nothing is free)."""
    labels, n = free_components(occupied)
    if n == 0:
        return np.zeros(np.shape(occupied), dtype=bool)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(np.argmax(sizes))


def is_connected(occupied: np.ndarray) -> bool:
    """True if the free cells form exactly one connected region."""
    return free_components(occupied)[1] == 1


def planning_free(occupied: np.ndarray, resolution_m: float, inflation_m: float) -> np.ndarray:
    """Free cells of the planning grid: ``occupied`` inflated by ``inflation_m`` (GridMap.inflated)."""
    if inflation_m <= 0:
        return ~np.asarray(occupied, dtype=bool)
    return ~GridMap(np.asarray(occupied, dtype=bool), resolution_m).inflated(inflation_m).occupied


def _footprint_cells(resolution_m: float, inflation_m: float) -> int:
    """Half-width in cells of the inflation footprint (1 for 0.15 m at 0.2 m: a 3 x 3 dilation)."""
    if inflation_m <= 0:
        return 0
    p = 2 * int(np.ceil(inflation_m / resolution_m)) + 4
    occ = np.zeros((2 * p + 1, 2 * p + 1), dtype=bool)
    occ[p, p] = True
    column = GridMap(occ, resolution_m).inflated(inflation_m).occupied[:, p]
    m = 0
    while column[p + m + 1]:  # the run through the centre (the map edge's inflation is far away)
        m += 1
    return m


def _check_range(name: str, v) -> tuple[int, int]:
    try:
        lo, hi = (int(x) for x in v)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be a (min, max) pair of cell counts, got {v!r}") from None
    if lo < 1 or hi < lo:
        raise InvalidParameterError(f"{name} must satisfy 1 <= min <= max, got {v!r}")
    return lo, hi


#: the smallest side, in cells, the generator draws a home on (outer wall, corridor, two rooms)
MIN_LAYOUT_CELLS = 12


@dataclass(frozen=True)
class HomeLayout:
    """A generated home and what its furniture covers.

    Attributes:
        grid: the floor plan.
        furniture_cells: cells blocked by furniture (and by pockets furniture cut off).
        clutter_fraction: ``furniture_cells / (rows * cols)``.
        clutter_target: the requested clutter level (None: ``furniture_per_room`` was used).
    """

    grid: GridMap
    furniture_cells: int
    clutter_fraction: float
    clutter_target: float | None


def check_clutter(clutter) -> float:
    """``clutter`` as a float in [0, 1), or an :class:`InvalidParameterError` naming the limit."""
    try:
        c = float(clutter)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"clutter level must be a number in [0, 1), got {clutter!r}") from None
    if not (np.isfinite(c) and 0.0 <= c < 1.0):
        raise InvalidParameterError(
            f"clutter level must lie in [0, 1) (a fraction of the map's cells), got {clutter!r}")
    return c


def generate_home(
    seed: int,
    rows: int = 40,
    cols: int = 40,
    resolution_m: float = 0.2,
    max_room_cells: int = 16,
    min_room_cells: int = 5,
    furniture_per_room: tuple[int, int] = (1, 3),
    name: str | None = None,
    door_width_cells: tuple[int, int] = (3, 4),
    corridor_width_cells: tuple[int, int] = (3, 4),
    inflation_m: float = 0.15,
    clutter: float | None = None,
) -> GridMap:
    """A seeded home floor plan (see the module docstring); same seed, same map.

    ``door_width_cells`` / ``corridor_width_cells``: inclusive (min, max) widths drawn per doorway /
    for the corridor. ``inflation_m``: the planning inflation (robot radius) under which the free
    space must stay connected too (0: the raw grid only). ``clutter``: the fraction of the map's
    cells to cover with furniture, in [0, 1) (None: ``furniture_per_room`` pieces per room, the
    layouts of earlier versions, unchanged). :func:`home_layout` gives the same map with the
    fraction reached.
    """
    return home_layout(seed, rows, cols, resolution_m, max_room_cells, min_room_cells, furniture_per_room,
                       name, door_width_cells, corridor_width_cells, inflation_m, clutter).grid


def home_layout(
    seed: int,
    rows: int = 40,
    cols: int = 40,
    resolution_m: float = 0.2,
    max_room_cells: int = 16,
    min_room_cells: int = 5,
    furniture_per_room: tuple[int, int] = (1, 3),
    name: str | None = None,
    door_width_cells: tuple[int, int] = (3, 4),
    corridor_width_cells: tuple[int, int] = (3, 4),
    inflation_m: float = 0.15,
    clutter: float | None = None,
) -> HomeLayout:
    """:func:`generate_home` with what the furniture covers (a :class:`HomeLayout`).

    Raises
    ------
    InvalidParameterError
        A side below :data:`MIN_LAYOUT_CELLS`, a clutter level outside [0, 1), bad room or width
        ranges, a negative inflation.
    """
    if rows < MIN_LAYOUT_CELLS or cols < MIN_LAYOUT_CELLS:
        raise InvalidParameterError(f"a home layout needs at least {MIN_LAYOUT_CELLS} x {MIN_LAYOUT_CELLS} "
                                    f"cells, got {rows} x {cols}")
    if clutter is not None:
        clutter = check_clutter(clutter)
    if min_room_cells < 3 or max_room_cells < 2 * min_room_cells + 1:
        raise InvalidParameterError(
            f"need min_room_cells >= 3 and max_room_cells >= 2*min_room_cells+1, got "
            f"{min_room_cells}, {max_room_cells}"
        )
    d_lo, d_hi = _check_range("door_width_cells", door_width_cells)
    c_lo, c_hi = _check_range("corridor_width_cells", corridor_width_cells)
    if inflation_m < 0 or not np.isfinite(inflation_m):
        raise InvalidParameterError(f"inflation_m must be >= 0, got {inflation_m!r}")
    m = _footprint_cells(resolution_m, inflation_m)
    rng = np.random.default_rng(seed)
    occ = np.zeros((rows, cols), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    # cells kept free of later walls and furniture: doorways and the cells in front of them, as wide
    # as the inflation footprint, so a doorway stays open on the planning grid
    doors = np.zeros_like(occ)

    def open_door(cells: list[tuple[int, int]], normal: tuple[int, int]) -> None:
        lateral = (normal[1], normal[0])
        for r, c in cells:
            occ[r, c] = False
            for s in range(-(m + 1), m + 2):
                for j in range(-m, m + 1):
                    rr, cc = r + s * normal[0] + j * lateral[0], c + s * normal[1] + j * lateral[1]
                    if 0 <= rr < rows and 0 <= cc < cols:
                        doors[rr, cc] = True

    def door_width(span: int) -> int:
        return min(span - 1, int(rng.integers(d_lo, d_hi + 1)))

    def wall_with_door(horizontal: bool, line: int, lo: int, hi: int) -> None:
        """Wall on row/col ``line`` spanning [lo, hi), with one doorway."""
        if horizontal:
            occ[line, lo:hi] = True
        else:
            occ[lo:hi, line] = True
        span = hi - lo
        width = door_width(span)
        if width < 1:
            return
        start = lo + int(rng.integers(0, span - width + 1))
        cells = [(line, k) if horizontal else (k, line) for k in range(start, start + width)]
        open_door(cells, (1, 0) if horizontal else (0, 1))

    def pick_line(horizontal: bool, lo_line: int, hi_line: int, lo: int, hi: int) -> int:
        """A wall line in [lo_line, hi_line) whose cells avoid every doorway's front, if one exists."""
        cands = np.arange(lo_line, hi_line)
        rng.shuffle(cands)
        for line in cands:
            cells = doors[line, lo:hi] if horizontal else doors[lo:hi, line]
            if not cells.any():
                return int(line)
        return int(cands[0])

    # corridor across the house, away from the outer wall
    horizontal = bool(rng.integers(0, 2))
    extent = rows if horizontal else cols
    cw = int(rng.integers(c_lo, c_hi + 1))
    lo_ok, hi_ok = min_room_cells + 1, extent - 1 - min_room_cells - cw - 1
    corridor = hi_ok >= lo_ok and extent >= 2 * min_room_cells + cw + 4
    regions: list[tuple[int, int, int, int]] = []  # interior boxes (r0, r1, c0, c1), half-open
    corridor_walls: tuple[int, ...]  # the corridor's two wall lines, none without a corridor
    if corridor:
        w1 = int(rng.integers(lo_ok, hi_ok + 1))  # first corridor wall line
        w2 = w1 + cw + 1
        if horizontal:
            occ[w1, 1:-1] = occ[w2, 1:-1] = True
            regions = [(1, w1, 1, cols - 1), (w2 + 1, rows - 1, 1, cols - 1)]
        else:
            occ[1:-1, w1] = occ[1:-1, w2] = True
            regions = [(1, rows - 1, 1, w1), (1, rows - 1, w2 + 1, cols - 1)]
        corridor_walls = (w1, w2)
    else:
        regions = [(1, rows - 1, 1, cols - 1)]
        corridor_walls = ()

    rooms: list[tuple[int, int, int, int]] = []

    def split(box: tuple[int, int, int, int]) -> None:
        r0, r1, c0, c1 = box
        h, w = r1 - r0, c1 - c0
        if max(h, w) <= max_room_cells or (h < 2 * min_room_cells + 1 and w < 2 * min_room_cells + 1):
            rooms.append(box)
            return
        cut_rows = h >= w if h >= 2 * min_room_cells + 1 else False
        if not cut_rows and w < 2 * min_room_cells + 1:
            cut_rows = True
        if cut_rows:
            line = pick_line(True, r0 + min_room_cells, r1 - min_room_cells, c0, c1)
            wall_with_door(True, line, c0, c1)
            split((r0, line, c0, c1))
            split((line + 1, r1, c0, c1))
        else:
            line = pick_line(False, c0 + min_room_cells, c1 - min_room_cells, r0, r1)
            wall_with_door(False, line, r0, r1)
            split((r0, r1, c0, line))
            split((r0, r1, line + 1, c1))

    for box in regions:
        split(box)
    split = None  # type: ignore[assignment]  # it calls itself through its closure: a cycle until released

    # a door from every room onto the corridor wall it touches
    for r0, r1, c0, c1 in rooms:
        for wl in corridor_walls:
            if horizontal and wl in (r0 - 1, r1):
                width = door_width(c1 - c0 + 1)
                s = c0 + int(rng.integers(0, c1 - c0 - width + 1))
                open_door([(wl, k) for k in range(s, s + width)], (1, 0))
            elif not horizontal and wl in (c0 - 1, c1):
                width = door_width(r1 - r0 + 1)
                s = r0 + int(rng.integers(0, r1 - r0 - width + 1))
                open_door([(k, wl) for k in range(s, s + width)], (0, 1))

    def connected(o: np.ndarray) -> bool:
        return is_connected(o) and free_components(~planning_free(o, resolution_m, inflation_m))[1] == 1

    _connect(occ, rng, m, lambda o: planning_free(o, resolution_m, inflation_m))
    occ = _settle(occ, resolution_m, inflation_m)

    # furniture: rectangles against a wall or free-standing, never on doorways, never splitting
    before_furniture = int(occ.sum())

    def draw_block(r0: int, r1: int, c0: int, c1: int, limit: int | None = None):
        fh = int(rng.integers(1, max(2, min(5, (r1 - r0) // 2)) + 1))
        fw = int(rng.integers(1, max(2, min(6, (c1 - c0) // 2)) + 1))
        if fh >= r1 - r0 - 1 or fw >= c1 - c0 - 1:
            return None
        if limit is not None and fh * fw > limit:  # shrink to what the clutter level has left
            fw = max(1, min(fw, limit // fh))
            fh = max(1, min(fh, limit // fw))
        rr = int(rng.integers(r0, r1 - fh + 1))
        cc = int(rng.integers(c0, c1 - fw + 1))
        if rng.random() < 0.6:  # push against a wall, as furniture usually stands
            if rng.random() < 0.5:
                rr = r0 if rng.random() < 0.5 else r1 - fh
            else:
                cc = c0 if rng.random() < 0.5 else c1 - fw
        return slice(rr, rr + fh), slice(cc, cc + fw)

    if clutter is None:
        lo_n, hi_n = furniture_per_room
        for r0, r1, c0, c1 in rooms:
            for _ in range(int(rng.integers(lo_n, hi_n + 1))):
                for _attempt in range(8):
                    block = draw_block(r0, r1, c0, c1)
                    if block is None or doors[block].any() or occ[block].all():
                        continue
                    trial = occ.copy()
                    trial[block] = True
                    if connected(trial):
                        occ = trial
                        break
    else:
        target = int(round(clutter * rows * cols))
        areas = np.array([(r1 - r0) * (c1 - c0) for r0, r1, c0, c1 in rooms], dtype=float)
        weights = areas / areas.sum()
        placed = 0
        for _attempt in range(max(400, 60 * len(rooms))):
            if placed >= target:
                break
            r0, r1, c0, c1 = rooms[int(rng.choice(len(rooms), p=weights))]
            block = draw_block(r0, r1, c0, c1, target - placed)
            if block is None or doors[block].any() or occ[block].all():
                continue
            trial = occ.copy()
            trial[block] = True
            if connected(trial):
                placed += int(trial.sum() - occ.sum())
                occ = trial

    occ = _settle(occ, resolution_m, inflation_m)
    furniture = int(occ.sum()) - before_furniture
    return HomeLayout(GridMap(occ, resolution_m, (0.0, 0.0), name or f"layout-{seed}"), furniture,
                      furniture / float(rows * cols), clutter)


def _settle(occ: np.ndarray, resolution_m: float, inflation_m: float) -> np.ndarray:
    """Fill what is unreachable: raw free cells outside the region holding the planning grid's largest
    component, and planning-free cells outside that component; repeated until nothing changes (filling
    a cell inflates its neighbours, which can cut off more)."""
    occ = occ.copy()
    for _ in range(100):
        plan_free = planning_free(occ, resolution_m, inflation_m)
        main_plan = largest_free_component(~plan_free)
        labels, _n = free_components(occ)
        keep_label = labels[main_plan][0] if main_plan.any() else (
            np.argmax(np.bincount(labels.ravel())[1:]) + 1 if labels.max() > 0 else 0)
        fill = (~occ & (labels != keep_label)) | (plan_free & ~main_plan)
        if not fill.any():
            return occ
        occ |= fill
    return occ  # pragma: no cover - occupancy only grows, so this converges long before


def _connect(occ: np.ndarray, rng: np.random.Generator, m: int, plan_free_fn) -> None:
    """Open extra doorways (2m + 1 cells wide, m the inflation footprint's half-width) in 1-cell walls
    until the planning grid's free space is one region (in place); leftovers are filled by the caller."""
    rows, cols = occ.shape
    k = m + 1
    for _ in range(64):
        labels, n = free_components(~plan_free_fn(occ))
        if n <= 1:
            return
        main = labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1
        other = (labels > 0) & ~main
        cands = []
        for dr, dc in ((1, 0), (0, 1)):
            # wall cell w with main at w - k*d and another component at w + k*d (or the reverse)
            before_main = np.zeros_like(occ)
            after_other = np.zeros_like(occ)
            before_other = np.zeros_like(occ)
            after_main = np.zeros_like(occ)
            sr, sc = k * dr, k * dc
            before_main[sr:, sc:] = main[: rows - sr, : cols - sc]
            before_other[sr:, sc:] = other[: rows - sr, : cols - sc]
            after_main[: rows - sr, : cols - sc] = main[sr:, sc:]
            after_other[: rows - sr, : cols - sc] = other[sr:, sc:]
            hit = occ & ((before_main & after_other) | (before_other & after_main))
            lat = (dc, dr)
            for r, c in np.argwhere(hit):
                cells = [(r + j * lat[0], c + j * lat[1]) for j in range(-m, m + 1)]
                if all(1 <= rr < rows - 1 and 1 <= cc < cols - 1 for rr, cc in cells):
                    cands.append(cells)
        if not cands:
            return
        for r, c in cands[int(rng.integers(0, len(cands)))]:
            occ[r, c] = False


def query_cells(grid: GridMap, clearance_m: float = 0.2, inflation_m: float = 0.15) -> np.ndarray:
    """Cells of the largest free region of the planning grid ``grid.inflated(inflation_m)`` whose
    centre is at least ``clearance_m`` from any obstacle (``inflation_m = 0``: the raw grid)."""
    region = largest_free_component(~planning_free(grid.occupied, grid.resolution_m, inflation_m))
    ok = region & (grid.distance_field_m() >= clearance_m)
    return np.argwhere(ok)


def choose_queries(
    grid: GridMap,
    n: int,
    seed: int,
    clearance_m: float = 0.2,
    min_separation_m: float | None = None,
    inflation_m: float = 0.15,
) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """``n`` seeded start/goal cell pairs, reachable from each other, at least ``min_separation_m`` apart.

    Both cells are free on the planning grid ``grid.inflated(inflation_m)`` (the robot's radius:
    navigation plans there) and in its largest region, so the pair is reachable as planned; pass
    ``inflation_m=0`` for queries of a search on the raw grid. The default separation is 40 % of the
    candidate cells' bounding-box diagonal, so the queries cross the map rather than a room.
    """
    cells = query_cells(grid, clearance_m, inflation_m)
    if len(cells) < 2:
        raise QueryError(
            f"map '{grid.name}' has fewer than two free cells with {clearance_m} m clearance on the "
            f"grid inflated by {inflation_m} m"
        )
    if min_separation_m is None:
        span = (cells.max(0) - cells.min(0)).astype(float)
        min_separation_m = 0.4 * float(np.hypot(*span)) * grid.resolution_m
    rng = np.random.default_rng(seed)
    out: list[tuple[tuple[int, int], tuple[int, int]]] = []
    min_sep_cells = min_separation_m / grid.resolution_m
    for _ in range(n):
        for attempt in range(200):
            i, j = rng.integers(0, len(cells), size=2)
            d = float(np.hypot(*(cells[i] - cells[j]).astype(float)))
            if i != j and (d >= min_sep_cells or attempt == 199):
                out.append(((int(cells[i][0]), int(cells[i][1])), (int(cells[j][0]), int(cells[j][1]))))
                break
    return out


def crossing_obstacle_paths(
    grid: GridMap,
    path_xy_m: np.ndarray,
    count: int = 2,
    clearance_m: float = 0.22,
    half_length_m: tuple[float, float] = (0.3, 1.6),
    distance_fn=None,
    avoid_xy_m=(),
    avoid_m: float = 0.0,
    band_m: float = 0.35,
    max_shared_path_m: float = 1.0,
    modes: tuple[str, ...] = ("transversal", "perpendicular", "along"),
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """``count`` moving-obstacle segments (start, end in metres), each crossing the global path.

    Obstacle ``k`` crosses the path near fraction ``(k+1)/(count+1)`` of its length, on the
    perpendicular to the path there, extended each way up to ``half_length_m[1]`` while the segment
    stays in free space and its endpoints keep ``clearance_m`` from the walls (the
    obstacle's radius plus a margin). Where the free space
    across is narrower than ``2 * half_length_m[0]``, the crossing point slides along the path (within
    its middle 70 %) to the nearest wider place; failing that, the segment runs along the path.
    ``distance_fn(xy) -> metres`` measures the distance to the nearest wall; the default is a
    conservative bound from the distance field (cell-centre distance minus a cell diagonal).
    Every segment keeps ``avoid_m`` from each point of ``avoid_xy_m`` (pass the robot's start and
    goal with obstacle radius + robot radius + a margin: an obstacle must not start on the robot,
    nor sweep over the place it starts from or must stop at).
    Each segment keeps ``2 * band_m`` from the segments laid before it. Crossings are preferred
    *transversal*: at most ``max_shared_path_m`` of the path lies within
    ``band_m`` (obstacle + robot radius) of the segment, so the robot meets the obstacle at one
    crossing it can time, not along a stretch where the obstacle shuttles on its track (a corridor
    junction swept lengthwise). Failing that anywhere in the search range, any perpendicular
    crossing, then one along the path.
    ``modes`` lists the placements tried, in order; ``("transversal",)`` gives crossings only (a
    mover walking back and forth along the path -- which a perpendicular placed at a corner of the
    path can be -- in a corridor too narrow for two bodies is a blockade nothing gets past).
    Deterministic: depends only on map and path.
    """
    p = np.asarray(path_xy_m, dtype=float)
    if len(p) < 2:
        return []
    seg = np.diff(p, axis=0)
    seglen = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seglen)])
    total = cum[-1]
    if total <= 0:
        return []
    if distance_fn is None:
        dist = grid.distance_field_m()
        slack = grid.resolution_m * np.sqrt(2.0)

        def distance_fn(xy):
            r, c = grid.world_to_cell(xy)
            return float(dist[r, c]) - slack if grid.in_bounds((r, c)) else -1.0

    step = grid.resolution_m / 4
    avoid = [np.asarray(q, dtype=float) for q in avoid_xy_m]
    dense_step = 0.05
    ts = np.arange(0.0, total, dense_step)
    idx = np.clip(np.searchsorted(cum, ts, side="right") - 1, 0, len(seg) - 1)
    frac = np.where(seglen[idx] > 0, (ts - cum[idx]) / np.where(seglen[idx] > 0, seglen[idx], 1.0), 0.0)
    dense = p[idx] + frac[:, None] * seg[idx]

    def shared_path_m(a: np.ndarray, b: np.ndarray) -> float:
        return float((points_segment_distance(dense, a, b) < band_m).sum()) * dense_step

    def clear(xy) -> bool:
        return distance_fn(xy) >= clearance_m

    def passable(xy) -> bool:
        # between its endpoints an obstacle only has to stay in free space: in a narrow corridor the
        # planned path hugs a wall, and a person crossing there brushes past it
        return distance_fn(xy) > 0.0

    def crossing(s: float, mode: str):
        along = mode == "along"
        i = int(min(max(np.searchsorted(cum, s, side="right") - 1, 0), len(seg) - 1))
        t = (s - cum[i]) / seglen[i] if seglen[i] > 0 else 0.0
        centre = p[i] + t * seg[i]
        if not passable(centre):
            return None
        u = seg[i] / seglen[i] if seglen[i] > 0 else np.array([1.0, 0.0])
        for axis in (np.array([-u[1], u[0]]), u) if along else (np.array([-u[1], u[0]]),):
            reach = []
            for sign in (1.0, -1.0):
                d = 0.0
                while d + step <= half_length_m[1] and passable(centre + sign * (d + step) * axis):
                    d += step
                while d > 0 and not clear(centre + sign * d * axis):  # endpoints keep the full clearance
                    d -= step
                reach.append(d if clear(centre + sign * d * axis) else -1.0)
            if min(reach) >= half_length_m[0] / 2 and sum(reach) >= 2 * half_length_m[0]:
                a, b = centre + reach[0] * axis, centre - reach[1] * axis
                if mode == "transversal" and shared_path_m(a, b) > max_shared_path_m:
                    continue
                if any(_segments_apart_m(a, b, a0, b0) < 2 * band_m for a0, b0 in out):
                    continue  # two obstacles on one track would act as one
                if all(points_segment_distance(q, a, b)[0] >= avoid_m for q in avoid):
                    return a, b
        return None

    out: list = []
    for k in range(count):
        s0 = total * (k + 1) / (count + 1)
        found = None
        # first a transversal crossing near s0, then any perpendicular one; failing that (a narrow
        # corridor all along) accept one running along the path there, head-on
        for mode in modes:
            found = _search(crossing, s0, total, mode)
            if found is not None:
                break
        if found is not None:
            out.append((np.asarray(found[0], dtype=float), np.asarray(found[1], dtype=float)))
    return [((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in out]


def _segments_apart_m(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """Distance between segments ab and cd, sampled finely enough for obstacle spacing (2 cm)."""
    n = int(max(np.hypot(*(b - a)), np.hypot(*(d - c))) / 0.02) + 2
    t = np.linspace(0.0, 1.0, n)[:, None]
    one = points_segment_distance(a + t * (b - a), c, d).min()
    return float(min(one, points_segment_distance(c + t * (d - c), a, b).min()))


def _search(crossing, s0: float, total: float, mode: str):
    for j in range(0, 400):
        for sign in (1,) if j == 0 else (1, -1):
            s = s0 + sign * j * total / 400
            if 0.15 * total < s < 0.85 * total:  # not on top of the robot's start or the goal
                found = crossing(s, mode)
                if found is not None:
                    return found
    return None


def coarsen(grid: GridMap, resolution_m: float, crop: bool = True) -> GridMap:
    """``grid`` at a coarser ``resolution_m`` (an integer multiple): a coarse cell is occupied if any
    fine cell in it is (conservative, so a coarse path is free at the fine scale too).

    ``crop`` trims the all-occupied margin (unknown space around a ROS map) to a one-cell wall.
    The world frame is kept: the result's origin is the world position of its lower-left corner.
    """
    factor = resolution_m / grid.resolution_m
    k = int(round(factor))
    if k < 1 or abs(factor - k) > 1e-6:
        raise InvalidParameterError(
            f"cannot coarsen {grid.resolution_m:g} m cells to {resolution_m:g} m (not an integer multiple)"
        )
    occ = grid.occupied
    r0, c0 = 0, 0
    if crop and (~occ).any():
        free = np.argwhere(~occ)
        r0, c0 = (free.min(0) - k).clip(0)
        r1, c1 = np.minimum(free.max(0) + k + 1, occ.shape)
        occ = occ[r0:r1, c0:c1]
    R, C = -(-occ.shape[0] // k) * k, -(-occ.shape[1] // k) * k
    # pad at the top (low row index) so the bottom edge, the origin, stays aligned
    pad_top, pad_right = R - occ.shape[0], C - occ.shape[1]
    padded = np.pad(occ, ((pad_top, 0), (0, pad_right)), constant_values=True)
    # any() over two axes of a 4-D array is a 2-D array (numpy's stubs also allow a scalar bool)
    out = cast(np.ndarray, padded.reshape(R // k, k, C // k, k).any(axis=(1, 3)))
    rows_below = grid.rows - (r0 + occ.shape[0])
    ox = grid.origin_xy_m[0] + c0 * grid.resolution_m
    oy = grid.origin_xy_m[1] + rows_below * grid.resolution_m
    if k == 1 and not crop:
        return grid
    return GridMap(out, resolution_m, (ox, oy), grid.name)
