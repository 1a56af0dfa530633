"""Independent oracles for the planner and map tests: scipy shortest paths, a plain heapq
Dijkstra with its path, reachability, path legality, and a hypothesis strategy of random queries."""

from __future__ import annotations

import heapq
import math

import numpy as np
from hypothesis import strategies as st
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

SQRT2 = math.sqrt(2.0)


def grid_graph(occ: np.ndarray, corner_cutting: bool = False):
    """The 8-connected grid as a scipy sparse matrix (nodes r * cols + c)."""
    rows, cols = occ.shape
    free = ~occ
    src, dst, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1), (-1, 1), (-1, 0), (0, -1), (-1, -1)):
        for r in range(rows):
            for c in range(cols):
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols) or not free[r, c] or not free[r2, c2]:
                    continue
                if dr and dc:
                    o1, o2 = free[r + dr, c], free[r, c + dc]
                    if not ((o1 or o2) if corner_cutting else (o1 and o2)):
                        continue
                src.append(r * cols + c)
                dst.append(r2 * cols + c2)
                w.append(SQRT2 if dr and dc else 1.0)
    n = rows * cols
    return coo_matrix((w, (src, dst)), shape=(n, n)).tocsr()


def oracle_cost(occ: np.ndarray, start, goal, corner_cutting: bool = False) -> float:
    """Shortest-path cost by scipy's Dijkstra (inf if unreachable)."""
    cols = occ.shape[1]
    d = dijkstra(grid_graph(occ, corner_cutting), indices=start[0] * cols + start[1])
    return float(d[goal[0] * cols + goal[1]])


def reachable(occ: np.ndarray, start, goal) -> bool:
    """Whether goal is reachable: under both diagonal rules that is 4-connectivity of free cells
    (a legal diagonal step always has a free orthogonal cell to go round by)."""
    lab, _ = ndimage.label(~occ)
    return lab[tuple(start)] == lab[tuple(goal)] != 0


def check_path(occ: np.ndarray, result, start, goal, corner_cutting: bool = False) -> None:
    """Assert the result's path is legal and its cost is the sum of its step costs."""
    path = np.asarray(result.path)
    assert path.ndim == 2 and path.shape[1] == 2
    assert tuple(path[0]) == tuple(start) and tuple(path[-1]) == tuple(goal)
    rows, cols = occ.shape
    assert np.all((path[:, 0] >= 0) & (path[:, 0] < rows) & (path[:, 1] >= 0) & (path[:, 1] < cols))
    assert not occ[path[:, 0], path[:, 1]].any(), "path crosses an occupied cell"
    cost = 0.0
    for a, b in zip(path[:-1], path[1:], strict=True):
        dr, dc = int(b[0] - a[0]), int(b[1] - a[1])
        assert max(abs(dr), abs(dc)) == 1, f"illegal step {tuple(a)} -> {tuple(b)}"
        if dr and dc:
            o1, o2 = not occ[a[0] + dr, a[1]], not occ[a[0], a[1] + dc]
            assert (o1 or o2) if corner_cutting else (o1 and o2), f"corner cut at {tuple(a)} -> {tuple(b)}"
            cost += SQRT2
        else:
            cost += 1.0
    assert math.isclose(cost, result.cost_cells, rel_tol=1e-12, abs_tol=1e-9)
    jp = np.asarray(result.jump_points)
    assert tuple(jp[0]) == tuple(start) and tuple(jp[-1]) == tuple(goal)
    on_path = {tuple(p) for p in path}
    assert all(tuple(p) in on_path for p in jp)


def heap_shortest_path(occ: np.ndarray, start, goal):
    """Plain heapq Dijkstra (no corner cutting): ``(cost, path cells)``, ``(inf, [])`` if unreachable."""
    rows, cols = occ.shape
    dist, prev, pq = {start: 0.0}, {}, [(0.0, start)]
    while pq:
        d, u = heapq.heappop(pq)
        if u == goal:
            path = [u]
            while path[-1] != start:
                path.append(prev[path[-1]])
            return d, path[::-1]
        if d > dist[u]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                v = (u[0] + dr, u[1] + dc)
                if (dr, dc) == (0, 0) or not (0 <= v[0] < rows and 0 <= v[1] < cols) or occ[v]:
                    continue
                if dr and dc and (occ[u[0] + dr, u[1]] or occ[u[0], u[1] + dc]):
                    continue
                nd = d + (SQRT2 if dr and dc else 1.0)
                if nd < dist.get(v, math.inf):
                    dist[v], prev[v] = nd, u
                    heapq.heappush(pq, (nd, v))
    return math.inf, []


@st.composite
def queries(draw, max_side: int = 30):
    """A random grid (obstacle density 0-0.45) with a free start and goal: ``(occ, start, goal)``."""
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(1, max_side))
    density = draw(st.floats(0.0, 0.45))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    occ = rng.random((rows, cols)) < density
    free = np.argwhere(~occ)
    if len(free) == 0:
        occ[0, 0] = False
        free = np.argwhere(~occ)
    i = draw(st.integers(0, len(free) - 1))
    j = draw(st.integers(0, len(free) - 1))
    return occ, tuple(int(v) for v in free[i]), tuple(int(v) for v in free[j])
