"""The one best-first search core every global planner runs on (numba kernel + per-map workspace).

What it computes: a best-first (A*-family) search on an 8-connected occupancy grid, straight step
cost 1, diagonal sqrt 2, f = g + weight * h. Planners differ only in

* the successor generator: ``SUCC_NEIGHBOURS`` (the 8 neighbours) or ``SUCC_JPS`` (jump point
  search: straight and diagonal jumps with the forced-neighbour rules of the chosen diagonal rule);
* the heuristic: ``H_ZERO`` (Dijkstra), ``H_OCTILE``, ``H_EUCLIDEAN`` or ``H_ADAPTIVE``
  (h_oct * (1 + alpha * (1 - rho(n))), SPEC section 2), times ``weight``;
* whether a closed node whose g improves is reopened (``reopen``).

Diagonal rule. ``corner_cutting=False`` (default, the Moving AI / GPPC rule): a diagonal step
needs both orthogonal cells it passes to be free. ``corner_cutting=True``: a diagonal step may pass
one blocked orthogonal cell, never squeeze between two (python-pathfinding's
``if_at_most_one_obstacle``).

JPS rules (Harabor & Grastien 2011, "Online graph pruning for pathfinding on grid maps"; the
no-corner-cutting variant of Harabor & Grastien 2014, "Improving jump point search", as in
warthog's ``online_jump_point_locator``). Without corner cutting a straight jump stops at cell b
(entered from a) when a side cell of a is blocked and the same side of b is free (then the side
and the forward-side diagonal are forced successors); a diagonal step is legal only when both
orthogonal cells are free, and a diagonal jump stops where either of its two straight sub-jumps
finds a jump point. With corner cutting the classic 2011 rules apply (forced neighbours ahead of a
blocked side cell). Segments between consecutive jump points are purely straight or purely
diagonal.

Tie-breaking (so the plain-Python reference reproduces expansions exactly): the open list pops the
least (f, -g, node id) - lowest f, then highest g, then lowest (row, col). A node's parent only
changes on a strict improvement of g; successors are generated in the fixed direction order
``DIRS``.

Workspace. Per map, the search keeps padded arrays (a one-cell blocked border removes bounds
checks) for g, f, parent, a generation stamp, and an indexed binary heap with decrease-key. A query
bumps the generation instead of clearing the arrays, so repeated queries on one map cost no
O(rows x cols) reset; the workspace is cached on the GridMap (not thread-safe: one query at a time
per map).

Complexity: O(E log V) for the neighbour searches (E <= 8V); JPS expands only jump points but
scans up to O(V) cells per query. Memory: 40 bytes per cell of workspace, plus 16 for the JPS
jump table (15 MB at 512 x 512).
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from homenav.maps.grid import GridMap
from homenav.search.result import PlanResult

SQRT2 = math.sqrt(2.0)

SUCC_NEIGHBOURS = 0
SUCC_JPS = 1

H_ZERO = 0
H_OCTILE = 1
H_EUCLIDEAN = 2
H_ADAPTIVE = 3

#: The fixed successor order (row step, col step): N, E, S, W, NE, SE, SW, NW.
DIRS = ((-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1))
_DR = np.array([d[0] for d in DIRS], dtype=np.int64)
_DC = np.array([d[1] for d in DIRS], dtype=np.int64)

UNREACHABLE = "goal unreachable from start"


# --------------------------------------------------------------------------- heap
# The heap stores its keys inline (hf, hg, hn: f, g, node per slot) so comparisons never chase
# node arrays; hpos[node] is the node's slot, for decrease-key.
@numba.njit(cache=True, inline="always")
def _key_less(fa, ga, na, fb, gb, nb):
    if fa != fb:
        return fa < fb
    if ga != gb:
        return ga > gb
    return na < nb


@numba.njit(cache=True, inline="always")
def _sift_up(hf, hg, hn, hpos, i, fv, gv, nv):
    while i > 0:
        p = (i - 1) >> 1
        if _key_less(fv, gv, nv, hf[p], hg[p], hn[p]):
            hf[i] = hf[p]
            hg[i] = hg[p]
            q = hn[p]
            hn[i] = q
            hpos[q] = i
            i = p
        else:
            break
    hf[i] = fv
    hg[i] = gv
    hn[i] = nv
    hpos[nv] = i


@numba.njit(cache=True, inline="always")
def _pop(hf, hg, hn, hpos, size):
    """Remove the root of a heap of ``size`` slots (the caller decrements size)."""
    last = size - 1
    fv = hf[last]
    gv = hg[last]
    nv = hn[last]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= last:
            break
        r = c + 1
        if r < last and _key_less(hf[r], hg[r], hn[r], hf[c], hg[c], hn[c]):
            c = r
        if _key_less(hf[c], hg[c], hn[c], fv, gv, nv):
            hf[i] = hf[c]
            hg[i] = hg[c]
            q = hn[c]
            hn[i] = q
            hpos[q] = i
            i = c
        else:
            break
    if last > 0:
        hf[i] = fv
        hg[i] = gv
        hn[i] = nv
        hpos[nv] = i


@numba.njit(cache=True)
def _sign(x):
    if x > 0:
        return 1
    if x < 0:
        return -1
    return 0


# ---------------------------------------------------------------------- heuristic
@numba.njit(cache=True, inline="always")
def _heuristic(node, r, c, gr, gc, hmode, alpha, dens):
    if hmode == 0:
        return 0.0
    dr = abs(r - gr)
    dc = abs(c - gc)
    if hmode == 2:
        return math.sqrt(dr * dr + dc * dc)
    mx = max(dr, dc)
    mn = min(dr, dc)
    h = mx + (SQRT2 - 1.0) * mn
    if hmode == 3:
        h = h * (1.0 + alpha * (1.0 - dens[node]))
    return h


# ------------------------------------------------------------------------- jumps
@numba.njit(cache=True)
def _dir_index(dr, dc):
    """Index into the straight-jump table: N 0, E 1, S 2, W 3."""
    if dr == -1:
        return 0
    if dc == 1:
        return 1
    if dr == 1:
        return 2
    return 3


@numba.njit(cache=True)
def _build_jump_table(free, rows, cols, width, cc):
    """Per cell and straight direction, where an online straight scan from that cell stops.

    ``table[d, a] = +k``: the scan from ``a`` stops at the forced jump point ``a + k*d``;
    ``-k``: it runs into a blocked cell at ``a + k*d``. The goal is handled at query time. This is
    JPS+-style preprocessing (Harabor & Grastien 2014), O(rows x cols) once per map; it replaces
    the per-query scan by one lookup while counting the cells the scan would have touched.
    """
    table = np.zeros((4, (rows + 2) * width), dtype=np.int32)
    for di in range(4):
        if di == 0:
            dr, dc = -1, 0
        elif di == 1:
            dr, dc = 0, 1
        elif di == 2:
            dr, dc = 1, 0
        else:
            dr, dc = 0, -1
        d = dr * width + dc
        u = dc * width + dr
        for i in range(rows):
            r = i + 1 if dr <= 0 else rows - i
            for j in range(cols):
                c = j + 1 if dc <= 0 else cols - j
                a = r * width + c
                if free[a] == 0:
                    continue
                b = a + d
                if free[b] == 0:
                    table[di, a] = -1
                    continue
                if cc:
                    forced = (free[b + u] == 0 and free[b + u + d] != 0) or (
                        free[b - u] == 0 and free[b - u + d] != 0
                    )
                else:
                    forced = (free[a + u] == 0 and free[b + u] != 0) or (
                        free[a - u] == 0 and free[b - u] != 0
                    )
                if forced:
                    table[di, a] = 1
                else:
                    v = table[di, b]
                    table[di, a] = v + 1 if v > 0 else v - 1
    return table


@numba.njit(cache=True)
def _jump_straight(table, width, a, ar, ac, dr, dc, gr, gc, counter):
    """First jump point from ``a`` = (ar, ac) going straight (dr, dc), or -1. Counts scanned cells."""
    k = table[_dir_index(dr, dc), a]
    kk = k if k > 0 else -k
    # the goal on the ray before the stop is found by the scan first
    j = 0
    if dr == 0:
        if ar == gr:
            j = (gc - ac) * dc
    elif ac == gc:
        j = (gr - ar) * dr
    if 0 < j <= kk:
        counter[0] += j
        return a + j * (dr * width + dc)
    counter[0] += kk
    if k > 0:
        return a + k * (dr * width + dc)
    return -1


@numba.njit(cache=True)
def _jump_diagonal(free, table, width, a, ar, ac, dr, dc, gr, gc, cc, counter):
    """First jump point from ``a`` = (ar, ac) going diagonally (dr, dc), or -1. Counts scanned cells."""
    vr = dr * width  # the row part of the step
    while True:
        b = a + vr + dc
        ar += dr
        ac += dc
        counter[0] += 1
        if free[b] == 0:
            return -1
        o1 = free[a + vr]
        o2 = free[a + dc]
        if cc:
            if o1 == 0 and o2 == 0:
                return -1
        elif o1 == 0 or o2 == 0:
            return -1
        if ar == gr and ac == gc:
            return b
        if cc:
            # a blocked cell beside b (behind in col / row) with a free cell ahead of it: forced
            if free[b - dc] == 0 and free[b - dc + vr] != 0:
                return b
            if free[b - vr] == 0 and free[b - vr + dc] != 0:
                return b
        if _jump_straight(table, width, b, ar, ac, dr, 0, gr, gc, counter) != -1:
            return b
        if _jump_straight(table, width, b, ar, ac, 0, dc, gr, gc, counter) != -1:
            return b
        a = b


# ------------------------------------------------------------------------ search
@numba.njit(cache=True, inline="always")
def _relax(m, mr, mc, n, ng, gr, gc, hmode, weight, alpha, dens, reopen, g, parent, stamp, hf, hg, hn, hpos,
           size, open_s, closed_s):
    """Offer g = ng to node m via n. Returns the new heap size; the caller counts pushes."""
    s = stamp[m]
    if s == open_s:
        if ng < g[m]:
            g[m] = ng
            parent[m] = n
            fv = ng + weight * _heuristic(m, mr, mc, gr, gc, hmode, alpha, dens)
            _sift_up(hf, hg, hn, hpos, hpos[m], fv, ng, m)
        return size
    if s == closed_s:
        if not reopen or not ng < g[m]:
            return size
    g[m] = ng
    parent[m] = n
    stamp[m] = open_s
    fv = ng + weight * _heuristic(m, mr, mc, gr, gc, hmode, alpha, dens)
    _sift_up(hf, hg, hn, hpos, size, fv, ng, m)
    return size + 1


@numba.njit(cache=True)
def _search(free, table, width, dens, start, goal, jps, hmode, weight, alpha, cc, reopen, fws, iws, gen,
            counts):
    """Best-first search from ``start`` to ``goal`` (padded indices). True if the goal was reached.

    fws rows: g, heap f, heap g; iws rows: parent, stamp, heap node, heap slot of a node.
    counts receives (expanded, generated, touched).
    """
    g = fws[0]
    hf = fws[1]
    hg = fws[2]
    parent = iws[0]
    stamp = iws[1]
    hn = iws[2]
    hpos = iws[3]
    open_s = 2 * gen
    closed_s = open_s + 1
    gr = goal // width
    gc = goal - gr * width
    counter = np.zeros(1, dtype=np.int64)
    dirr = np.empty(8, dtype=np.int64)
    dirc = np.empty(8, dtype=np.int64)
    expanded = 0
    generated = 1
    g[start] = 0.0
    parent[start] = -1
    stamp[start] = open_s
    hf[0] = weight * _heuristic(start, start // width, start % width, gr, gc, hmode, alpha, dens)
    hg[0] = 0.0
    hn[0] = start
    hpos[start] = 0
    size = 1
    touched = 0
    found = False
    while size > 0:
        n = hn[0]
        _pop(hf, hg, hn, hpos, size)
        size -= 1
        if n == goal:
            found = True
            break
        stamp[n] = closed_s
        expanded += 1
        gn = g[n]
        nr = n // width
        nc = n - nr * width
        if jps == 0:
            for k in range(8):
                dr = _DR[k]
                dc = _DC[k]
                m = n + dr * width + dc
                mr = nr + dr
                mc = nc + dc
                touched += 1
                if free[m] == 0:
                    continue
                if dr != 0 and dc != 0:
                    o1 = free[n + dr * width]
                    o2 = free[n + dc]
                    if cc:
                        if o1 == 0 and o2 == 0:
                            continue
                    elif o1 == 0 or o2 == 0:
                        continue
                    ng = gn + SQRT2
                else:
                    ng = gn + 1.0
                ns = _relax(m, mr, mc, n, ng, gr, gc, hmode, weight, alpha, dens, reopen, g, parent, stamp,
                            hf, hg, hn, hpos, size, open_s, closed_s)
                generated += ns - size
                size = ns
            continue
        # --- JPS: which directions to jump from n
        nd = 0
        p = parent[n]
        if p == -1:
            for k in range(8):
                dirr[nd] = _DR[k]
                dirc[nd] = _DC[k]
                nd += 1
        else:
            pr = p // width
            nr = n // width
            dr = _sign(nr - pr)
            dc = _sign((n - nr * width) - (p - pr * width))
            if dr == 0 or dc == 0:
                dirr[0] = dr
                dirc[0] = dc
                nd = 1
                d = dr * width + dc
                ur = dc  # perpendicular (ur, uc) and its opposite
                uc = dr
                for side in range(2):
                    if side == 1:
                        ur = -ur
                        uc = -uc
                    u = ur * width + uc
                    if cc:
                        forced = free[n + u] == 0 and free[n + u + d] != 0
                    else:
                        forced = free[n - d + u] == 0 and free[n + u] != 0
                    if forced:
                        if not cc:
                            dirr[nd] = ur
                            dirc[nd] = uc
                            nd += 1
                        dirr[nd] = dr + ur
                        dirc[nd] = dc + uc
                        nd += 1
            else:
                dirr[0] = dr
                dirc[0] = 0
                dirr[1] = 0
                dirc[1] = dc
                dirr[2] = dr
                dirc[2] = dc
                nd = 3
                if cc:
                    vr = dr * width
                    if free[n - dc] == 0 and free[n - dc + vr] != 0:
                        dirr[nd] = dr
                        dirc[nd] = -dc
                        nd += 1
                    if free[n - vr] == 0 and free[n - vr + dc] != 0:
                        dirr[nd] = -dr
                        dirc[nd] = dc
                        nd += 1
        for k in range(nd):
            dr = dirr[k]
            dc = dirc[k]
            if dr == 0 or dc == 0:
                m = _jump_straight(table, width, n, nr, nc, dr, dc, gr, gc, counter)
            else:
                m = _jump_diagonal(free, table, width, n, nr, nc, dr, dc, gr, gc, cc, counter)
            if m == -1:
                continue
            mr = m // width
            mc = m - mr * width
            ar = abs(mr - nr)
            ac = abs(mc - nc)
            mn = min(ar, ac)
            ng = gn + (mn * SQRT2 + (max(ar, ac) - mn))
            ns = _relax(m, mr, mc, n, ng, gr, gc, hmode, weight, alpha, dens, reopen, g, parent, stamp,
                        hf, hg, hn, hpos, size, open_s, closed_s)
            generated += ns - size
            size = ns
    counts[0] = expanded
    counts[1] = generated
    counts[2] = counter[0] + touched
    return found


@numba.njit(cache=True)
def _extract(parent, goal, width):
    """(jump chain (m, 2), full cell path (k, 2), n_diagonal, n_straight) in unpadded (row, col)."""
    m = 0
    n = goal
    while n != -1:
        m += 1
        n = parent[n]
    chain = np.empty((m, 2), dtype=np.int64)
    n = goal
    i = m - 1
    while n != -1:
        r = n // width
        chain[i, 0] = r - 1
        chain[i, 1] = n - r * width - 1
        n = parent[n]
        i -= 1
    steps = 0
    for i in range(1, m):
        steps += max(abs(chain[i, 0] - chain[i - 1, 0]), abs(chain[i, 1] - chain[i - 1, 1]))
    path = np.empty((steps + 1, 2), dtype=np.int64)
    path[0, 0] = chain[0, 0]
    path[0, 1] = chain[0, 1]
    k = 1
    ndiag = 0
    nstraight = 0
    for i in range(1, m):
        dr = chain[i, 0] - chain[i - 1, 0]
        dc = chain[i, 1] - chain[i - 1, 1]
        sr = _sign(dr)
        sc = _sign(dc)
        ar = abs(dr)
        ac = abs(dc)
        nd = min(ar, ac)
        r = chain[i - 1, 0]
        c = chain[i - 1, 1]
        for _ in range(nd):
            r += sr
            c += sc
            path[k, 0] = r
            path[k, 1] = c
            k += 1
        ns = max(ar, ac) - nd
        if ar > ac:
            tr, tc = sr, 0
        else:
            tr, tc = 0, sc
        for _ in range(ns):
            r += tr
            c += tc
            path[k, 0] = r
            path[k, 1] = c
            k += 1
        ndiag += nd
        nstraight += ns
    return chain, path, ndiag, nstraight


@numba.njit(cache=True)
def turning_points(path):
    """Start, every cell where the move direction changes, and goal, of an 8-neighbour path."""
    k = path.shape[0]
    if k <= 2:
        return path.copy()
    keep = np.zeros(k, dtype=np.bool_)
    keep[0] = True
    keep[k - 1] = True
    for i in range(1, k - 1):
        if (path[i, 0] - path[i - 1, 0] != path[i + 1, 0] - path[i, 0]) or (
            path[i, 1] - path[i - 1, 1] != path[i + 1, 1] - path[i, 1]
        ):
            keep[i] = True
    return path[keep]


# --------------------------------------------------------------------- workspace
class Workspace:
    """Per-map search state, reused across queries (see the module docstring)."""

    _GEN_LIMIT = (2**31 - 4) // 2

    def __init__(self, grid: GridMap):
        rows, cols = grid.shape
        self.width = cols + 2
        self.n = (rows + 2) * self.width
        free = np.zeros((rows + 2, cols + 2), dtype=np.uint8)
        free[1:-1, 1:-1] = ~grid.occupied
        self.free = free.ravel()
        self.fws = np.empty((3, self.n), dtype=np.float64)
        self.iws = np.empty((4, self.n), dtype=np.int32)
        self.iws[1] = 0  # generation stamps
        self.counts = np.zeros(3, dtype=np.int64)
        self.rows, self.cols = rows, cols
        self._tables: dict = {}
        self.gen = 0
        self._grid_density = grid.density
        self._dens: dict = {}

    def next_gen(self) -> int:
        self.gen += 1
        if self.gen > self._GEN_LIMIT:
            self.iws[1] = 0
            self.gen = 1
        return self.gen

    def jump_table(self, corner_cutting: bool) -> np.ndarray:
        """The straight-jump table for this map and diagonal rule (built once, cached)."""
        key = bool(corner_cutting)
        if key not in self._tables:
            self._tables[key] = _build_jump_table(self.free, self.rows, self.cols, self.width, key)
        return self._tables[key]

    def density(self, window: int, outside: str) -> np.ndarray:
        """The padded, flattened density array for the adaptive heuristic (cached per map)."""
        key = (window, outside)
        if key not in self._dens:
            rho = self._grid_density(window, outside)
            padded = np.ones((rho.shape[0] + 2, rho.shape[1] + 2), dtype=np.float64)
            padded[1:-1, 1:-1] = rho
            self._dens[key] = padded.ravel()
        return self._dens[key]


_NO_DENSITY = np.zeros(1, dtype=np.float64)
_NO_TABLE = np.zeros((4, 1), dtype=np.int32)
_CACHE_KEY = "homenav.search.workspace"


def workspace(grid: GridMap) -> Workspace:
    """The grid's search workspace, built on first use and cached in ``grid._cache``."""
    ws = grid._cache.get(_CACHE_KEY)
    if ws is None:
        ws = Workspace(grid)
        grid._cache[_CACHE_KEY] = ws
    return ws


_warm = False


def warmup() -> None:
    """Compile (or load from the on-disk cache) every kernel once, outside any timing."""
    global _warm
    if _warm:
        return
    _warm = True
    occ = np.zeros((4, 4), dtype=bool)
    occ[1, 1] = True
    grid = GridMap(occ, 1.0)
    for succ in (SUCC_NEIGHBOURS, SUCC_JPS):
        search(grid, (0, 0), (3, 3), name="warmup", succ=succ, hmode=H_ADAPTIVE, window=3)


def search(grid: GridMap, start, goal, *, name: str, succ: int, hmode: int, weight: float = 1.0,
           alpha: float = 0.0, window: int = 5, density_outside: str = "occupied",
           corner_cutting: bool = False, reopen: bool = False) -> PlanResult:
    """Run the shared kernel on ``grid`` from ``start`` to ``goal`` (``(row, col)`` cells).

    Parameters are assumed validated by the planner objects. Raises QueryError for a start or goal
    outside the map or blocked; an unreachable goal gives ``found=False`` with ``reason`` set.
    """
    sr, sc = grid.check_free(start, "start")
    tr, tc = grid.check_free(goal, "goal")
    warmup()
    ws = workspace(grid)
    dens = ws.density(window, density_outside) if hmode == H_ADAPTIVE else _NO_DENSITY
    w = ws.width
    s = (sr + 1) * w + sc + 1
    t = (tr + 1) * w + tc + 1
    table = ws.jump_table(corner_cutting) if succ == SUCC_JPS else _NO_TABLE
    gen = ws.next_gen()
    t0 = time.perf_counter()
    found = _search(ws.free, table, w, dens, s, t, succ, hmode, float(weight), float(alpha),
                    bool(corner_cutting), bool(reopen), ws.fws, ws.iws, gen, ws.counts)
    if found:
        chain, path, ndiag, nstraight = _extract(ws.iws[0], t, w)
        if succ != SUCC_JPS:
            chain = turning_points(path)
    elapsed = time.perf_counter() - t0
    expanded, generated, touched = (int(x) for x in ws.counts)
    if not found:
        empty = np.zeros((0, 2), dtype=np.int64)
        return PlanResult(name, False, empty, empty.copy(), math.inf, math.inf, expanded, generated, touched,
                          elapsed, UNREACHABLE)
    cost = ndiag * SQRT2 + nstraight
    return PlanResult(name, True, path, chain, cost, cost * grid.resolution_m, expanded, generated, touched,
                      elapsed)


# -------------------------------------------------------------------- validation
ALPHA_MAX = SQRT2 - 1.0


def check_alpha(alpha) -> float:
    """alpha in [0, sqrt 2 - 1] (SPEC section 2), else InvalidParameterError."""
    from homenav.errors import check_range

    return check_range("alpha", alpha, 0.0, ALPHA_MAX)


def check_weight(weight) -> float:
    """weight finite and >= 1, else InvalidParameterError."""
    from homenav.errors import InvalidParameterError, check_finite

    w = check_finite("weight", weight)
    if w < 1.0:
        raise InvalidParameterError(f"weight must be >= 1, got {weight!r}")
    return w


def check_flag(name: str, value) -> bool:
    from homenav.errors import InvalidParameterError

    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameterError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_outside(value) -> str:
    from homenav.errors import InvalidParameterError

    if value not in ("occupied", "ignore"):
        raise InvalidParameterError(f"density_outside must be 'occupied' or 'ignore', got {value!r}")
    return value
