"""Cost-to-go field: the shortest 8-connected distance from every cell to one goal cell.

This is the NF1 navigation function of Latombe (1991) with octile step costs, as the Global Dynamic
Window Approach (Brock & Khatib 1999) and Nav2's NavFn use it: a function with no local minimum
other than the goal on the free space, so a local planner that descends it cannot be trapped in a
dead end the way one steering at a straight-line target can. homenav uses it to measure progress
toward the goal (stall detection, the progress critic) along the map rather than through walls.

Moves follow the planners' rule (SPEC section 2): straight step 1, diagonal sqrt(2) cells, no
corner cutting (a diagonal step needs both orthogonal neighbours free). An optional per-cell
``penalty >= 0`` multiplies the cost of entering a cell by ``1 + penalty`` (a costmap's graded
inflation turned into distance: paths of least cost keep to the middle of doorways).

Method: Dijkstra's algorithm from the goal over the whole grid, a binary heap with lazy deletion;
O(N log N) for N free cells, one pass. Values are metres (cells x resolution); ``inf`` where the
goal cannot be reached. :func:`cost_to_go_reference` is the plain-Python (heapq) version the tests
compare against.

Reference: J.-C. Latombe, *Robot Motion Planning*, Kluwer 1991, ch. 7 (NF1); O. Brock and
O. Khatib, "High-speed navigation using the global dynamic window approach", ICRA 1999.
"""

from __future__ import annotations

import heapq
import math

import numba
import numpy as np

from homenav.errors import InvalidParameterError
from homenav.maps.grid import GridMap

_SQRT2 = math.sqrt(2.0)
NEIGHBOUR_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
NEIGHBOUR_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@numba.njit(cache=True)
def _heap_push(keys, vals, n, key, val):
    i = n
    keys[i] = key
    vals[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= keys[i]:
            break
        keys[p], keys[i] = keys[i], keys[p]
        vals[p], vals[i] = vals[i], vals[p]
        i = p
    return n + 1


@numba.njit(cache=True)
def _heap_pop(keys, vals, n):
    key = keys[0]
    val = vals[0]
    n -= 1
    keys[0] = keys[n]
    vals[0] = vals[n]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        b = a + 1
        c = a if b >= n or keys[a] <= keys[b] else b
        if keys[i] <= keys[c]:
            break
        keys[c], keys[i] = keys[i], keys[c]
        vals[c], vals[i] = vals[i], vals[c]
        i = c
    return key, val, n


@numba.njit(cache=True)
def _cost_to_go_kernel(occ, gr, gc, penalty, use_penalty, dr, dc):
    rows, cols = occ.shape
    dist = np.full(rows * cols, np.inf)
    # Lazy deletion pushes at most once per relaxation: 8 per cell bounds the heap.
    cap = 8 * rows * cols + 1
    keys = np.empty(cap)
    vals = np.empty(cap, dtype=np.int64)
    g = gr * cols + gc
    dist[g] = 0.0
    n = _heap_push(keys, vals, 0, 0.0, g)
    sqrt2 = math.sqrt(2.0)
    while n > 0:
        d, u, n = _heap_pop(keys, vals, n)
        if d > dist[u]:
            continue
        r = u // cols
        c = u - r * cols
        for k in range(8):
            rr = r + dr[k]
            cc = c + dc[k]
            if rr < 0 or cc < 0 or rr >= rows or cc >= cols or occ[rr, cc]:
                continue
            step = 1.0
            if k >= 4:
                # no corner cutting: both orthogonal cells passed must be free
                if occ[r, cc] or occ[rr, c]:
                    continue
                step = sqrt2
            # Searching from the goal, the robot's move is (rr, cc) -> (r, c): it enters (r, c).
            if use_penalty:
                step *= 1.0 + penalty[r, c]
            nd = d + step
            v = rr * cols + cc
            if nd < dist[v]:
                dist[v] = nd
                n = _heap_push(keys, vals, n, nd, v)
    return dist.reshape(rows, cols)


def _check(grid: GridMap, goal_cell, penalty) -> tuple[tuple[int, int], np.ndarray | None]:
    if not isinstance(grid, GridMap):
        raise InvalidParameterError(f"cost_to_go needs a GridMap, got {type(grid).__name__}")
    goal = grid.check_free(goal_cell, "goal")
    if penalty is None:
        return goal, None
    p = np.asarray(penalty, dtype=np.float64)
    if p.shape != grid.shape:
        raise InvalidParameterError(f"penalty has shape {p.shape}, the grid {grid.shape}")
    if not np.all(np.isfinite(p)) or (p < 0).any():
        raise InvalidParameterError("penalty must be finite and >= 0 everywhere")
    return goal, np.ascontiguousarray(p)


def cost_to_go(grid: GridMap, goal_cell, penalty=None) -> np.ndarray:
    """Shortest-path distance in metres from every cell to ``goal_cell`` (``inf`` if unreachable).

    Parameters
    ----------
    grid : GridMap
        The grid to move on (occupied cells are never entered).
    goal_cell : (int, int)
        The goal ``(row, col)``; must be free.
    penalty : array of float, optional
        Per-cell extra cost factor ``>= 0``, shape ``grid.shape``: entering cell ``c`` costs its
        step length times ``1 + penalty[c]``.

    Returns
    -------
    numpy.ndarray
        ``(rows, cols)`` float64; 0 at the goal, ``inf`` on occupied and unreachable cells.

    Raises
    ------
    homenav.errors.QueryError
        The goal lies outside the map or in an obstacle.
    homenav.errors.InvalidParameterError
        ``penalty`` has the wrong shape or a negative / non-finite entry.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> g = GridMap(np.zeros((3, 4), dtype=bool), resolution_m=0.5)
    >>> round(float(cost_to_go(g, (0, 0))[2, 3]), 9)  # two diagonal steps and one straight, in metres
    1.914213562
    """
    goal, p = _check(grid, goal_cell, penalty)
    use = p is not None
    pen = p if use else np.zeros((1, 1))
    d = _cost_to_go_kernel(grid.occupied, goal[0], goal[1], pen, use, NEIGHBOUR_DR, NEIGHBOUR_DC)
    return d * grid.resolution_m


def cost_to_go_reference(grid: GridMap, goal_cell, penalty=None) -> np.ndarray:
    """Plain-Python :func:`cost_to_go` (heapq Dijkstra), for the tests."""
    goal, p = _check(grid, goal_cell, penalty)
    occ = grid.occupied
    rows, cols = occ.shape
    dist = np.full((rows, cols), np.inf)
    dist[goal] = 0.0
    heap = [(0.0, goal)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for k in range(8):
            rr, cc = r + int(NEIGHBOUR_DR[k]), c + int(NEIGHBOUR_DC[k])
            if not (0 <= rr < rows and 0 <= cc < cols) or occ[rr, cc]:
                continue
            step = 1.0
            if k >= 4:
                if occ[r, cc] or occ[rr, c]:
                    continue
                step = _SQRT2
            if p is not None:
                step *= 1.0 + p[r, c]
            nd = d + step
            if nd < dist[rr, cc]:
                dist[rr, cc] = nd
                heapq.heappush(heap, (nd, (rr, cc)))
    return dist * grid.resolution_m
