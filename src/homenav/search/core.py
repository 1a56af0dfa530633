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

Tracing. With ``trace`` the kernel also sets, in two preallocated padded masks, every node it
expands and every cell its successor generator touches (for JPS: each cell a jump scan passes,
including the blocked cell it stops at); untraced searches only test the flag.

Speed. The kernel is one function: only scalar helpers are inlined, because a numba helper that
takes arrays (inlined or called) makes the loop take and drop array references (NRT
incref/decref calls), which cost several times the search itself.

Complexity: O(E log V) for the neighbour searches (E <= 8V); JPS expands only jump points but
scans up to O(V) cells per query. Memory: 40 bytes per cell of workspace (g, heap keys float64;
parent, stamp, heap slots int32), plus 16 for the JPS jump table and 8 for an adaptive factor per
(alpha, window) used: about 17 MB at 512 x 512 with both.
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
_DRT = tuple(d[0] for d in DIRS)
_DCT = tuple(d[1] for d in DIRS)

UNREACHABLE = "goal unreachable from start"


# ------------------------------------------------------------------------------ kernel helpers
# Only scalar helpers are inlined: passing arrays into a numba helper (inlined or called) makes the
# kernel take and drop array references (NRT incref/decref calls) inside the hot loop, which cost
# more than the search itself. Every array access is therefore written out in ``_search``.
@numba.njit(cache=True, inline="always")
def _key_less(fa, ga, na, fb, gb, nb):
    """The open list's order: least f, then greatest g, then least node id (= (row, col))."""
    if fa != fb:
        return fa < fb
    if ga != gb:
        return ga > gb
    return na < nb


@numba.njit(cache=True, inline="always")
def _h(dr, dc, hmode):
    """The base heuristic for a (row, col) offset: 0, Octile or Euclidean (the adaptive one is Octile)."""
    if hmode == 0:
        return 0.0
    if dr < 0:
        dr = -dr
    if dc < 0:
        dc = -dc
    if hmode == 2:
        return math.sqrt(dr * dr + dc * dc)
    if dr > dc:
        return dr + (SQRT2 - 1.0) * dc
    return dc + (SQRT2 - 1.0) * dr


@numba.njit(cache=True, inline="always")
def _goal_on_ray(ar, ac, dr, dc, gr, gc):
    """Steps from (ar, ac) to the goal along the straight ray (dr, dc), or 0 if it is not on it."""
    if dr == 0:
        if ar == gr:
            return (gc - ac) * dc
        return 0
    if ac == gc:
        return (gr - ar) * dr
    return 0


@numba.njit(cache=True)
def _mark_ray(mask, a, step, count):
    for i in range(1, count + 1):
        mask[a + i * step] = 1


@numba.njit(cache=True)
def _sign(x):
    if x > 0:
        return 1
    if x < 0:
        return -1
    return 0


# ------------------------------------------------------------------------- jumps
#: Straight-jump table slot of a direction: N 0, E 1, S 2, W 3 (``table[4 * cell + slot]``).
_SLOT_N, _SLOT_E, _SLOT_S, _SLOT_W = 0, 1, 2, 3


@numba.njit(cache=True)
def _build_jump_table(free, rows, cols, width, cc):
    """Per cell and straight direction, where an online straight scan from that cell stops.

    ``table[4 * a + slot] = +k``: the scan from ``a`` stops at the forced jump point ``a + k*d``;
    ``-k``: it runs into a blocked cell at ``a + k*d``. The goal is handled at query time. This is
    JPS+-style preprocessing (Harabor & Grastien 2014), O(rows x cols) once per map; it replaces
    the per-query scan by one lookup while counting the cells the scan would have touched. The four
    directions of a cell are adjacent, so a diagonal scan reads both of its sub-jumps from one
    cache line.
    """
    table = np.zeros(4 * (rows + 2) * width, dtype=np.int32)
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
                    table[4 * a + di] = -1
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
                    table[4 * a + di] = 1
                else:
                    v = table[4 * b + di]
                    table[4 * a + di] = v + 1 if v > 0 else v - 1
    return table


# ------------------------------------------------------------------------ search
@numba.njit(cache=True)
def _search(free, table, hmul, width, start, goal, jps, hmode, weight, cc, reopen, g, parent, stamp, hf, hg,
            hn, hpos, succ, succ_g, gen, counts, trace, exp_mask, touch_mask):
    """Best-first search from ``start`` to ``goal`` (padded flat indices). True if the goal was reached.

    g, parent, stamp: per node; hf, hg, hn: the heap's keys and node per slot; hpos: a node's slot.
    succ / succ_g (length 8): one expansion's successors and their g, generated first and then
    relaxed in order. hmul: the adaptive heuristic's per-cell factor 1 + alpha (1 - rho) (hmode 3).
    counts receives (expanded, generated, touched). With ``trace`` the expanded nodes and the
    touched cells are set to 1 in exp_mask / touch_mask (padded flat); otherwise those are unused.
    """
    open_s = 2 * gen
    closed_s = open_s + 1
    gr = goal // width
    gc = goal - gr * width
    sr = start // width
    expanded = 0
    generated = 1
    touched = 0
    g[start] = 0.0
    parent[start] = -1
    stamp[start] = open_s
    h0 = _h(sr - gr, start - sr * width - gc, hmode)
    if hmode == 3:
        h0 = h0 * hmul[start]
    hf[0] = weight * h0
    hg[0] = 0.0
    hn[0] = start
    hpos[start] = 0
    size = 1
    found = False
    while size > 0:
        n = hn[0]
        # ---- pop the root: sift the last slot down from the top
        size -= 1
        fv = hf[size]
        gv = hg[size]
        nv = hn[size]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and _key_less(hf[c + 1], hg[c + 1], hn[c + 1], hf[c], hg[c], hn[c]):
                c += 1
            if _key_less(hf[c], hg[c], hn[c], fv, gv, nv):
                hf[i] = hf[c]
                hg[i] = hg[c]
                q = hn[c]
                hn[i] = q
                hpos[q] = i
                i = c
            else:
                break
        if size > 0:
            hf[i] = fv
            hg[i] = gv
            hn[i] = nv
            hpos[nv] = i
        if n == goal:
            found = True
            break
        stamp[n] = closed_s
        expanded += 1
        if trace:
            exp_mask[n] = 1
        gn = g[n]
        nr = n // width
        nc = n - nr * width
        ns = 0  # successors of n found below
        if jps == 0:
            # ---- the 8 neighbours, in DIRS order
            for k in range(8):
                dr = _DRT[k]
                dc = _DCT[k]
                m = n + dr * width + dc
                touched += 1
                if trace:
                    touch_mask[m] = 1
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
                    succ_g[ns] = gn + SQRT2
                else:
                    succ_g[ns] = gn + 1.0
                succ[ns] = m
                ns += 1
        else:
            # ---- JPS: the pruned directions of n (natural + forced), each jumped at once
            p = parent[n]
            if p == -1:
                pdr = 0
                pdc = 0
                ndirs = 8
            else:
                pr = p // width
                pdr = _sign(nr - pr)
                pdc = _sign(nc - (p - pr * width))
                ndirs = 3 if (pdr != 0 and pdc != 0) else 1
                if cc:
                    ndirs += 2  # candidate forced directions, checked below
                else:
                    ndirs += 0 if (pdr != 0 and pdc != 0) else 4
            for k in range(ndirs):
                # the k-th candidate direction (dr, dc); skipped when it is not a successor direction
                if p == -1:
                    dr = _DRT[k]
                    dc = _DCT[k]
                elif pdr == 0 or pdc == 0:
                    # straight arrival: forward, then per side (perpendicular u): [side,] forward-side
                    if k == 0:
                        dr = pdr
                        dc = pdc
                    else:
                        side = (k - 1) // 2 if not cc else k - 1
                        ur = pdc if side == 0 else -pdc
                        uc = pdr if side == 0 else -pdr
                        u = ur * width + uc
                        d = pdr * width + pdc
                        if cc:
                            forced = free[n + u] == 0 and free[n + u + d] != 0
                        else:
                            forced = free[n - d + u] == 0 and free[n + u] != 0
                        if not forced:
                            continue
                        if not cc and (k - 1) % 2 == 0:
                            dr = ur
                            dc = uc
                        else:
                            dr = pdr + ur
                            dc = pdc + uc
                else:
                    # diagonal arrival: vertical, horizontal, diagonal [, the two cc forced diagonals]
                    if k == 0:
                        dr = pdr
                        dc = 0
                    elif k == 1:
                        dr = 0
                        dc = pdc
                    elif k == 2:
                        dr = pdr
                        dc = pdc
                    elif k == 3:
                        if not (free[n - pdc] == 0 and free[n - pdc + pdr * width] != 0):
                            continue
                        dr = pdr
                        dc = -pdc
                    else:
                        if not (free[n - pdr * width] == 0 and free[n - pdr * width + pdc] != 0):
                            continue
                        dr = -pdr
                        dc = pdc
                m = -1
                if dr == 0 or dc == 0:
                    # straight jump: one table lookup (plus the goal, if it lies on the ray first)
                    slot = _SLOT_N if dr == -1 else _SLOT_S if dr == 1 else _SLOT_E if dc == 1 else _SLOT_W
                    step = dr * width + dc
                    t = table[4 * n + slot]
                    kk = t if t > 0 else -t
                    j = _goal_on_ray(nr, nc, dr, dc, gr, gc)
                    if 0 < j <= kk:
                        kk = j
                        m = n + j * step
                    elif t > 0:
                        m = n + t * step
                    touched += kk
                    if trace:
                        _mark_ray(touch_mask, n, step, kk)
                else:
                    # diagonal jump: step until the step is illegal, or b is the goal / forced, or
                    # one of b's two straight sub-jumps (vertical first) finds a jump point
                    vr = dr * width
                    sv = _SLOT_N if dr == -1 else _SLOT_S
                    sh = _SLOT_E if dc == 1 else _SLOT_W
                    a = n
                    ar = nr
                    ac = nc
                    while True:
                        b = a + vr + dc
                        ar += dr
                        ac += dc
                        touched += 1
                        if trace:
                            touch_mask[b] = 1
                        if free[b] == 0:
                            break
                        o1 = free[a + vr]
                        o2 = free[a + dc]
                        if cc:
                            if o1 == 0 and o2 == 0:
                                break
                        elif o1 == 0 or o2 == 0:
                            break
                        if ar == gr and ac == gc:
                            m = b
                            break
                        if cc and ((free[b - dc] == 0 and free[b - dc + vr] != 0)
                                   or (free[b - vr] == 0 and free[b - vr + dc] != 0)):
                            m = b
                            break
                        t = table[4 * b + sv]
                        kk = t if t > 0 else -t
                        j = _goal_on_ray(ar, ac, dr, 0, gr, gc)
                        hit = t > 0
                        if 0 < j <= kk:
                            kk = j
                            hit = True
                        touched += kk
                        if trace:
                            _mark_ray(touch_mask, b, vr, kk)
                        if hit:
                            m = b
                            break
                        t = table[4 * b + sh]
                        kk = t if t > 0 else -t
                        j = _goal_on_ray(ar, ac, 0, dc, gr, gc)
                        hit = t > 0
                        if 0 < j <= kk:
                            kk = j
                            hit = True
                        touched += kk
                        if trace:
                            _mark_ray(touch_mask, b, dc, kk)
                        if hit:
                            m = b
                            break
                        a = b
                if m == -1:
                    continue
                mr = m // width
                mc = m - mr * width
                ar = mr - nr if mr > nr else nr - mr
                ac = mc - nc if mc > nc else nc - mc
                mn = min(ar, ac)
                succ[ns] = m
                succ_g[ns] = gn + (mn * SQRT2 + (max(ar, ac) - mn))
                ns += 1
        # ---- relax the successors: a node's g (and parent) changes only on a strict improvement
        for k in range(ns):
            m = succ[k]
            ng = succ_g[k]
            s = stamp[m]
            if s == open_s:
                if not ng < g[m]:
                    continue
                i = hpos[m]  # decrease-key
            elif s == closed_s and (not reopen or not ng < g[m]):
                continue
            else:
                stamp[m] = open_s
                i = size
                size += 1
                generated += 1
            g[m] = ng
            parent[m] = n
            mr = m // width
            hv = _h(mr - gr, m - mr * width - gc, hmode)
            if hmode == 3:
                hv = hv * hmul[m]
            fv = ng + weight * hv
            while i > 0:
                q = (i - 1) >> 1
                if _key_less(fv, ng, m, hf[q], hg[q], hn[q]):
                    hf[i] = hf[q]
                    hg[i] = hg[q]
                    nq = hn[q]
                    hn[i] = nq
                    hpos[nq] = i
                    i = q
                else:
                    break
            hf[i] = fv
            hg[i] = ng
            hn[i] = m
            hpos[m] = i
    counts[0] = expanded
    counts[1] = generated
    counts[2] = touched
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
        n = self.n
        self.g = np.empty(n, dtype=np.float64)
        self.parent = np.empty(n, dtype=np.int32)
        self.stamp = np.zeros(n, dtype=np.int32)  # generation stamps: 2 gen open, 2 gen + 1 closed
        self.hpos = np.empty(n, dtype=np.int32)
        # the heap holds each node at most once, so n slots suffice; its keys are stored inline
        self.hf = np.empty(n, dtype=np.float64)
        self.hg = np.empty(n, dtype=np.float64)
        self.hn = np.empty(n, dtype=np.int32)
        self.succ = np.empty(8, dtype=np.int64)
        self.succ_g = np.empty(8, dtype=np.float64)
        self.counts = np.zeros(3, dtype=np.int64)
        self.rows, self.cols = rows, cols
        self._tables: dict = {}
        self.gen = 0
        self._grid_density = grid.density
        self._hmul: dict = {}

    def next_gen(self) -> int:
        self.gen += 1
        if self.gen > self._GEN_LIMIT:
            self.stamp[:] = 0
            self.gen = 1
        return self.gen

    def jump_table(self, corner_cutting: bool) -> np.ndarray:
        """The straight-jump table for this map and diagonal rule (built once, cached)."""
        key = bool(corner_cutting)
        if key not in self._tables:
            self._tables[key] = _build_jump_table(self.free, self.rows, self.cols, self.width, key)
        return self._tables[key]

    def h_factor(self, alpha: float, window: int, outside: str) -> np.ndarray:
        """Padded, flat ``1 + alpha * (1 - rho)`` per cell for the adaptive heuristic (cached per map).

        Evaluated by numpy with the same operations, in the same order, as the plain-Python
        reference's ``octile * (1 + alpha * (1 - rho))``, so the kernel's f values are bit-identical.
        """
        key = (float(alpha), int(window), outside)
        if key not in self._hmul:
            rho = self._grid_density(window, outside)
            padded = np.ones((rho.shape[0] + 2, rho.shape[1] + 2), dtype=np.float64)
            padded[1:-1, 1:-1] = 1.0 + key[0] * (1.0 - rho)
            self._hmul[key] = padded.ravel()
        return self._hmul[key]

    def unpad(self, flat: np.ndarray) -> np.ndarray:
        """A padded flat uint8 mask as a bool ``(rows, cols)`` array."""
        return flat.reshape(self.rows + 2, self.width)[1:-1, 1:-1].astype(bool)


_NO_HMUL = np.zeros(1, dtype=np.float64)
_NO_TABLE = np.zeros(4, dtype=np.int32)
_NO_MASK = np.zeros(1, dtype=np.uint8)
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
           corner_cutting: bool = False, reopen: bool = False, trace: bool = False):
    """Run the shared kernel on ``grid`` from ``start`` to ``goal`` (``(row, col)`` cells).

    Parameters are assumed validated by the planner objects. Raises QueryError for a start or goal
    outside the map or blocked; an unreachable goal gives ``found=False`` with ``reason`` set.
    Returns a PlanResult; with ``trace=True``, ``(PlanResult, expanded_mask, touched_mask)`` with
    bool masks of ``grid.shape`` (the same search: equal result, counts and path).
    """
    sr, sc = grid.check_free(start, "start")
    tr, tc = grid.check_free(goal, "goal")
    warmup()
    ws = workspace(grid)
    hmul = ws.h_factor(alpha, window, density_outside) if hmode == H_ADAPTIVE else _NO_HMUL
    w = ws.width
    s = (sr + 1) * w + sc + 1
    t = (tr + 1) * w + tc + 1
    table = ws.jump_table(corner_cutting) if succ == SUCC_JPS else _NO_TABLE
    if trace:
        exp_mask = np.zeros(ws.n, dtype=np.uint8)
        touch_mask = np.zeros(ws.n, dtype=np.uint8)
    else:
        exp_mask = touch_mask = _NO_MASK
    gen = ws.next_gen()
    # thread CPU time beside wall time: time other processes take from this core is not counted
    c0 = time.thread_time()
    t0 = time.perf_counter()
    found = _search(ws.free, table, hmul, w, s, t, succ, hmode, float(weight), bool(corner_cutting),
                    bool(reopen), ws.g, ws.parent, ws.stamp, ws.hf, ws.hg, ws.hn, ws.hpos, ws.succ, ws.succ_g,
                    gen, ws.counts, bool(trace), exp_mask, touch_mask)
    if found:
        chain, path, ndiag, nstraight = _extract(ws.parent, t, w)
        if succ != SUCC_JPS:
            chain = turning_points(path)
    elapsed = time.perf_counter() - t0
    cpu = time.thread_time() - c0
    expanded, generated, touched = (int(x) for x in ws.counts)
    if not found:
        empty = np.zeros((0, 2), dtype=np.int64)
        res = PlanResult(name, False, empty, empty.copy(), math.inf, math.inf, expanded, generated, touched,
                         elapsed, UNREACHABLE, cpu_time_s=cpu)
    else:
        cost = ndiag * SQRT2 + nstraight
        res = PlanResult(name, True, path, chain, cost, cost * grid.resolution_m, expanded, generated,
                         touched, elapsed, cpu_time_s=cpu)
    if trace:
        return res, ws.unpad(exp_mask), ws.unpad(touch_mask)
    return res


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
